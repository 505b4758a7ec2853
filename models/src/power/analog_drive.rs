//! Analog (power op-amp) drive power, §2.1.2, eqs (2.2)–(2.4).
//!
//! Units: V, A, F, Ω, Hz, W.

use serde::{Deserialize, Serialize};

/// Amplifier of Figure 2.3 as used by the ledger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalogDriveParams {
    /// Supply V_s of the ±V_s rails, V. Default 20 V (§2.1.2: ±20 V).
    pub supply_v: f64,
    /// Quiescent current I_q,op, A. Default 10 µA = 1e-5 A.
    ///
    /// Discrepancy: §2.1.2 says the OP490 needs "approximately 400 µW with 10 nA quiescent
    /// current and ±20 V supply", but (2.4) gives 2·20 V·10 nA = 0.4 µW. The stated 400 µW
    /// (also Tables 5.1/5.2's LQG driving figure) needs 10 µA, which we take as the default.
    pub iq_a: f64,
}

impl Default for AnalogDriveParams {
    fn default() -> Self {
        Self {
            supply_v: 20.0,
            iq_a: 10e-6,
        }
    }
}

impl AnalogDriveParams {
    /// (2.4) P_an ≈ (V_s − (−V_s))·I_q,op = 2·V_s·I_q, W.
    pub fn quiescent_power_w(&self) -> f64 {
        eq2_4_power_w(self.supply_v, self.iq_a)
    }
}

/// (2.4) P_an ≈ 2·V_s·I_q,op, W, for supply `supply_v` (V) and quiescent current `iq_a` (A).
pub fn eq2_4_power_w(supply_v: f64, iq_a: f64) -> f64 {
    2.0 * supply_v * iq_a
}

/// (2.2) low-frequency regime (f_a ≪ 1/(2π·R_iso·C_L)), W:
/// P_an = 2·V_s·(I_q,op + 2·V_o·C_L·f_a), with output amplitude `vo_v` (V), load `cl_f` (F) and
/// command frequency `fa_hz` (Hz).
pub fn eq2_2_power_w(supply_v: f64, iq_a: f64, vo_v: f64, cl_f: f64, fa_hz: f64) -> f64 {
    2.0 * supply_v * (iq_a + 2.0 * vo_v * cl_f * fa_hz)
}

/// (2.3) high-frequency regime (f_a ≫ 1/(2π·R_iso·C_L)), W:
/// P_an = 2·V_s·(I_q,op + V_o/(π·R_iso·C_L)) − V_o²/R_iso. (The "V_o/(π·R_iso·C_L)" term is
/// printed as a current but has units V/s; we evaluate it as printed.)
pub fn eq2_3_power_w(supply_v: f64, iq_a: f64, vo_v: f64, cl_f: f64, r_iso_ohm: f64) -> f64 {
    2.0 * supply_v * (iq_a + vo_v / (std::f64::consts::PI * r_iso_ohm * cl_f))
        - vo_v * vo_v / r_iso_ohm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn op490_case_gives_400_uw() {
        let p = AnalogDriveParams::default();
        let expected = 2.0 * 20.0 * 10e-6;
        assert_eq!(p.quiescent_power_w(), expected);
        assert!((p.quiescent_power_w() - 400e-6).abs() / 400e-6 < 1e-12);
        // The text's "10 nA" read literally is three orders of magnitude lower.
        assert!((eq2_4_power_w(20.0, 10e-9) - 0.4e-6).abs() < 1e-15);
    }

    #[test]
    fn eq2_2_reduces_to_eq2_4_at_dc() {
        assert_eq!(
            eq2_2_power_w(20.0, 10e-6, 20.0, 1e-9, 0.0),
            eq2_4_power_w(20.0, 10e-6)
        );
        // 1 Hz, 20 V, 1 nF adds 2·20·(2·20·1e-9) = 1.6 µW.
        let extra = eq2_2_power_w(20.0, 10e-6, 20.0, 1e-9, 1.0) - eq2_4_power_w(20.0, 10e-6);
        assert!((extra - 1.6e-6).abs() < 1e-15);
    }
}
