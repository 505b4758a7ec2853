//! Capacitive actuator power, §2.1.1, eqs (2.1a) and (2.1b).
//!
//! Units: capacitance F, voltage V, time s, energy J, power W.

use serde::{Deserialize, Serialize};

/// How much actuator energy one switch (one level change) of the switching drive costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorSwitchingModel {
    /// ½·C·V² per switch, every edge (off→on and on→off), so C·V² per on/off cycle.
    /// This is the bookkeeping that reproduces Tables 5.1/5.2 (500 switches per iteration at
    /// 5 iterations/s, 1 nF, 20 V → 500 µW). Physically: a step of ΔV through a resistor
    /// dissipates ½·C·ΔV² whatever the resistance.
    #[default]
    HalfCv2PerSwitch,
    /// (2.1b) read literally with f_d = switches per second (the f_d of (2.17)): C·V² per
    /// switch, i.e. twice [`Self::HalfCv2PerSwitch`] and twice the tables. (If f_d is read as
    /// charges per second, i.e. off→on edges only, (2.1b) equals the default.)
    Eq2_1b,
}

/// How the actuator energy of an analog (amplifier-held, piecewise-constant) voltage is booked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnalogActuatorModel {
    /// (2.1a) from the voltage history: energy rate C·u(t)²/(2·T_act), which integrates to
    /// (2.1a)'s C/(2·T_act)·∫u² dt per motion period T_act. See [`eq2_1a_energy_j`].
    #[default]
    Eq2_1a,
    /// ½·C·(ΔV)² per voltage step, rises and falls alike (the resistive loss of each step).
    /// A 0/V square wave then costs exactly what the switching drive's default costs.
    StepCharge,
}

/// Actuator energy of one switch of the switching drive (J), for capacitance `c_f` (F) and
/// drive voltage `v` (V). See [`ActuatorSwitchingModel`].
pub fn switch_energy_j(model: ActuatorSwitchingModel, c_f: f64, v: f64) -> f64 {
    match model {
        ActuatorSwitchingModel::HalfCv2PerSwitch => 0.5 * c_f * v * v,
        ActuatorSwitchingModel::Eq2_1b => c_f * v * v,
    }
}

/// Average actuator power (W) of the switching drive at `switches_per_s` (Hz): (2.1b) form
/// P = E_switch,act · f_d with the energy per switch of [`switch_energy_j`].
pub fn switching_power_w(
    model: ActuatorSwitchingModel,
    c_f: f64,
    v: f64,
    switches_per_s: f64,
) -> f64 {
    switch_energy_j(model, c_f, v) * switches_per_s
}

/// Resistive energy (J) of one analog voltage step of `dv` volts into `c_f` farads: ½·C·ΔV².
pub fn step_energy_j(c_f: f64, dv: f64) -> f64 {
    0.5 * c_f * dv * dv
}

/// (2.1a) C/(2·T_act)·∫₀^T_act u² dt for a piecewise-constant history of
/// `(duration_s, volts)` segments, with T_act = `motion_period_s` (s). Returns J.
///
/// Units note: as printed, (2.1a) is labelled a power, but F/s·V²·s = F·V² is an energy. We
/// read it, as §2.1.1's prose says ("energy ... multiplied by the frequency that the actuator is
/// charged"), as the energy per motion; the power is this divided by T_act
/// ([`eq2_1a_power_w`]). For a DC hold at V: ½·C·V² per motion (0.2 µJ at 1 nF, 20 V; 0.2 µW at
/// the 1 Hz motion of §2.4). The 6.9 µW §2.4 quotes for the DC case comes from reference \[10\]
/// ("quiescent and resistive currents in the amplifier") and does not follow from (2.1a).
pub fn eq2_1a_energy_j(c_f: f64, motion_period_s: f64, segments: &[(f64, f64)]) -> f64 {
    let integral: f64 = segments.iter().map(|&(dt, u)| dt * u * u).sum();
    c_f / (2.0 * motion_period_s) * integral
}

/// Average actuator power (W) by (2.1a) over one motion period: [`eq2_1a_energy_j`] / T_act.
pub fn eq2_1a_power_w(c_f: f64, motion_period_s: f64, segments: &[(f64, f64)]) -> f64 {
    eq2_1a_energy_j(c_f, motion_period_s, segments) / motion_period_s
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: f64 = 1e-9;
    const V: f64 = 20.0;

    #[test]
    fn table_5_1_actuator_power_from_half_cv2() {
        // PWM: 500 switches/iteration × 5 iterations/s; HA: 15 × 5.
        let m = ActuatorSwitchingModel::HalfCv2PerSwitch;
        assert!((switching_power_w(m, C, V, 2500.0) - 500e-6).abs() < 1e-12);
        assert!((switching_power_w(m, C, V, 75.0) - 15e-6).abs() < 1e-12);
    }

    #[test]
    fn eq2_1b_is_twice_the_default() {
        let half = switch_energy_j(ActuatorSwitchingModel::HalfCv2PerSwitch, C, V);
        let full = switch_energy_j(ActuatorSwitchingModel::Eq2_1b, C, V);
        assert_eq!(full, 2.0 * half);
        assert!((full - C * V * V).abs() < 1e-20);
    }

    #[test]
    fn eq2_1a_dc_hold_is_half_cv2_per_motion() {
        let e = eq2_1a_energy_j(C, 1.0, &[(1.0, V)]);
        assert!((e - 0.5 * C * V * V).abs() < 1e-20);
        // Half the period at V, half at 0: half the energy.
        let e2 = eq2_1a_energy_j(C, 1.0, &[(0.5, V), (0.5, 0.0)]);
        assert!((e2 - 0.25 * C * V * V).abs() < 1e-20);
        assert!((eq2_1a_power_w(C, 0.2, &[(0.2, V)]) - 0.5 * C * V * V / 0.2).abs() < 1e-18);
    }

    #[test]
    fn step_energy_matches_switch_energy_for_full_swing() {
        assert_eq!(
            step_energy_j(C, -V),
            switch_energy_j(ActuatorSwitchingModel::default(), C, V)
        );
    }
}
