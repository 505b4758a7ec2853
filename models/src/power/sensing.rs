//! Capacitive sensing circuit power and noise, §2.3.4 eqs (2.31)–(2.33) with Table 2.1, and the
//! state-of-the-art circuit of §6.1.1.
//!
//! Units: sample period T_s in s, currents A, power W, noise V² (variance) or V/√Hz (density).

use serde::{Deserialize, Serialize};

/// Table 2.1 p1, V (multiplies I_q,op in (2.31)).
pub const P1_V: f64 = 15.0;
/// Table 2.1 p2, W/Hz (multiplies 1/T_s).
pub const P2_W_PER_HZ: f64 = 1.6e-6;
/// Table 2.1 p3, W.
pub const P3_W: f64 = 1.06e-4;
/// Table 2.1 v_n1, V²/Hz (V²_rms per Hz of sample rate).
pub const VN1_V2_PER_HZ: f64 = 9.7e-9;
/// Table 2.1 v_n2, dimensionless (multiplies v_n,op²/T_s).
pub const VN2: f64 = 3.15e3;
/// Default op-amp quiescent current, A: 47.6 µA. Table 2.1 does not give I_q,op; since p1·I_q and
/// p3 are both constants only their sum is identified, and 47.6 µA fits §5's 2400/1600/1100 µW
/// at T_s = 1/2/6.7 ms to +0.8 %, +1.2 %, −3.7 %.
pub const DEFAULT_IQ_A: f64 = 47.6e-6;

/// Which sensing circuit a sample is charged to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingModel {
    /// (2.31) with Table 2.1 and op-amp quiescent current `iq_a` (A).
    Eq2_31 { iq_a: f64 },
    /// §6.1.1: P = 1.6·(1/T_s)^0.65 µW, with 1/T_s in Hz (T_s in s; the text does not state the
    /// unit of T_s, only that the result is in µW).
    StateOfTheArt,
}

impl Default for SensingModel {
    fn default() -> Self {
        Self::Eq2_31 { iq_a: DEFAULT_IQ_A }
    }
}

impl SensingModel {
    /// Sensing circuit power (W) while sampling with period `ts_s` (s).
    pub fn power_w(&self, ts_s: f64) -> f64 {
        match *self {
            Self::Eq2_31 { iq_a } => eq2_31_power_w(iq_a, ts_s),
            Self::StateOfTheArt => state_of_the_art_power_w(ts_s),
        }
    }

    /// Energy (J) of one sample: the circuit runs for one sample period, P(T_s)·T_s.
    pub fn sample_energy_j(&self, ts_s: f64) -> f64 {
        self.power_w(ts_s) * ts_s
    }
}

/// (2.31) P_sen = p1·I_q,op + p2/T_s + p3, W, with Table 2.1 coefficients.
pub fn eq2_31_power_w(iq_a: f64, ts_s: f64) -> f64 {
    P1_V * iq_a + P2_W_PER_HZ / ts_s + P3_W
}

/// §6.1.1 state-of-the-art circuit: 1.6·(1/T_s)^0.65 µW, returned in W (T_s in s).
pub fn state_of_the_art_power_w(ts_s: f64) -> f64 {
    1.6e-6 * (1.0 / ts_s).powf(0.65)
}

/// (2.32) noise variance v_n² = v_n1/T_s + v_n2·v_n,op²/T_s, V², with Table 2.1 coefficients,
/// `vn_op` the op-amp voltage noise density (V/√Hz) and `ts_s` the sample period (s).
/// Units check: V²/Hz·Hz = V² and (V/√Hz)²·Hz = V². The text gives no numeric v_n,op for the
/// chosen op-amp, so it is an explicit argument (see [`eq2_33_vn_op`] for why not the fit).
pub fn eq2_32_noise_v2(vn_op: f64, ts_s: f64) -> f64 {
    (VN1_V2_PER_HZ + VN2 * vn_op * vn_op) / ts_s
}

/// (2.33) as printed: v_n,op = 7.67e27·I^15 − 0.43e27·I^14 + 0.01e27·I^13, I = I_q,op.
///
/// Units problem: the fit is meant to give a noise density falling with I_q (Figure 2.10,
/// roughly tens of nV/√Hz at tens of µA), but no unit of I makes it do so. With I in A,
/// I = 47.6e-6 gives ≈ 6.4e-32; with I in µA, I = 47.6 gives ≈ 1.1e53; in mA, 0.0476 gives
/// ≈ 4.5e7; and it increases with I in all of them. The exponents or the coefficients were
/// probably lost in typesetting. Provided for completeness only; nothing here uses it.
pub fn eq2_33_vn_op(iq: f64) -> f64 {
    7.67e27 * iq.powi(15) - 0.43e27 * iq.powi(14) + 0.01e27 * iq.powi(13)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chapter5_sensing_figures_within_5_percent() {
        let m = SensingModel::default();
        for (ts, uw) in [(1e-3, 2400.0), (2e-3, 1600.0), (6.7e-3, 1100.0)] {
            let p = m.power_w(ts);
            assert_eq!(p, 15.0 * 47.6e-6 + 1.6e-6 / ts + 1.06e-4);
            let rel = (p * 1e6 - uw) / uw;
            assert!(rel.abs() < 0.05, "Ts {ts}: {} µW vs {uw} µW", p * 1e6);
        }
    }

    #[test]
    fn sample_energy_is_power_times_period() {
        let m = SensingModel::default();
        let e = m.sample_energy_j(1e-3);
        assert!((e - 2.42e-6).abs() < 1e-15, "{e}");
    }

    #[test]
    fn state_of_the_art_is_much_lower() {
        let p = state_of_the_art_power_w(1e-3);
        assert!((p - 1.6e-6 * 1000f64.powf(0.65)).abs() < 1e-18);
        assert!(p < 0.1 * eq2_31_power_w(DEFAULT_IQ_A, 1e-3)); // ≈ 143 µW vs 2420 µW
        assert!(SensingModel::StateOfTheArt.power_w(2e-3) < p);
    }

    #[test]
    fn noise_scales_with_sample_rate() {
        let vn_op = 50e-9;
        let n1 = eq2_32_noise_v2(vn_op, 1e-3);
        assert!((n1 - (9.7e-9 + 3.15e3 * 2.5e-15) * 1e3).abs() < 1e-18);
        assert!((eq2_32_noise_v2(vn_op, 2e-3) - n1 / 2.0).abs() < 1e-18);
    }

    #[test]
    fn eq2_33_has_no_sensible_unit() {
        assert!(eq2_33_vn_op(47.6e-6) < 1e-30); // A
        assert!(eq2_33_vn_op(47.6) > 1e50); // µA
        assert!(eq2_33_vn_op(100e-6) > eq2_33_vn_op(10e-6)); // rises with I_q, unlike Fig. 2.10
    }
}
