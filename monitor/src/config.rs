//! The monitor's power configuration (the `monitor` section of a scenario) and its validation.
//!
//! All fields are SI (F, V, J, A, W, s). Unknown keys are rejected; missing keys take defaults.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use models::keys::table::{n, row, v};
use models::keys::{KeyDef, Range};

use models::power::actuator::{ActuatorSwitchingModel, AnalogActuatorModel};
use models::power::analog_drive::AnalogDriveParams;
use models::power::battery::{DEFAULT_BATTERY_J, DEFAULT_BUDGET_W};
use models::power::sensing::{DEFAULT_IQ_A, SensingModel};
use models::power::switching_drive::E_SWITCH_J;

/// Which sensing circuit is charged per sample (TOML: `"eq2_31"` or `"state_of_the_art"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingKind {
    /// (2.31) with Table 2.1 and [`PowerConfig::sensing_iq_a`].
    #[default]
    Eq2_31,
    /// §6.1.1: 1.6·(1/T_s)^0.65 µW.
    StateOfTheArt,
}

/// Power-model parameters of the monitor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerConfig {
    /// Actuator capacitance C_act, F. Default 1 nF (§2.4).
    pub actuator_capacitance_f: f64,
    /// Switching drive 'ON' voltage V, V. Default 20 V (§2.4).
    pub drive_voltage_v: f64,
    /// Switching drive energy per switch E_switch, J. Default 0.15 µJ (§2.2.2, (2.17)).
    pub e_switch_j: f64,
    /// Actuator energy per switch. Default ½·C·V² per switch (reproduces Tables 5.1/5.2).
    pub actuator_model: ActuatorSwitchingModel,
    /// Sensing circuit model. Default (2.31).
    pub sensing: SensingKind,
    /// Sensing op-amp quiescent current I_q,op for (2.31), A. Default 47.6 µA.
    pub sensing_iq_a: f64,
    /// Analog amplifier (2.4): supply ±20 V and quiescent current 10 µA by default (≈ 400 µW).
    pub analog: AnalogDriveParams,
    /// Actuator energy of analog drive. Default (2.1a) from the voltage history.
    pub analog_actuator_model: AnalogActuatorModel,
    /// Motion period T_act of (2.1a), s. Default 1 s (§2.4 assumes 1 Hz stepping motion).
    pub analog_motion_period_s: f64,
    /// Power budget, W. Default 1 mW (§1.1 range 0.4–4 mW).
    pub budget_w: f64,
    /// Battery energy, J. Default 2.88 J = 0.8 mW·h (§1.1).
    pub battery_j: f64,
}

impl Default for PowerConfig {
    fn default() -> Self {
        Self {
            actuator_capacitance_f: 1e-9,
            drive_voltage_v: 20.0,
            e_switch_j: E_SWITCH_J,
            actuator_model: ActuatorSwitchingModel::default(),
            sensing: SensingKind::default(),
            sensing_iq_a: DEFAULT_IQ_A,
            analog: AnalogDriveParams::default(),
            analog_actuator_model: AnalogActuatorModel::default(),
            analog_motion_period_s: 1.0,
            budget_w: DEFAULT_BUDGET_W,
            battery_j: DEFAULT_BATTERY_J,
        }
    }
}

/// A configuration value outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value} is invalid: must be finite and in {range}")]
pub struct ConfigError {
    /// Dotted field name, e.g. `monitor.analog.iq_a`.
    pub field: String,
    /// The rejected value.
    pub value: f64,
    /// Allowed range with unit, e.g. `(0.0, 1000.0] V`, from the key's row of [`MONITOR`].
    pub range: String,
}

/// `[monitor]`'s keys (see [`models::keys`]): [`PowerConfig::validate`] checks these ranges,
/// `piezogait scenarios` prints them as the scenario reference.
#[rustfmt::skip]
pub const MONITOR: &[KeyDef] = &[
    row("actuator_capacitance_f", "F", v("1e-9"), Range::OpenClosed(n(0.0), n(1e-3)), "actuator capacitance C_act", "§2.4"),
    row("drive_voltage_v", "V", v("20.0"), Range::OpenClosed(n(0.0), n(1e3)), "switching drive 'on' voltage", "§2.4"),
    row("e_switch_j", "J", v("1.5e-7"), Range::Closed(n(0.0), n(1.0)), "switching drive energy per switch", "§2.2.2, (2.17)"),
    row("actuator_model", "", v("\"half_cv2_per_switch\""), Range::Choice(&["half_cv2_per_switch", "eq2_1b"]),
        "actuator energy per switch: ½·C·V² (Tables 5.1/5.2), or C·V² ((2.1b) with f_d counting every switch)", "(2.1b)"),
    row("sensing", "", v("\"eq2_31\""), Range::Choice(&["eq2_31", "state_of_the_art"]), "sensing circuit model", "(2.31), §6.1.1"),
    row("sensing_iq_a", "A", v("4.76e-5"), Range::Closed(n(0.0), n(1.0)), "sensing op-amp quiescent current I_q,op", "(2.31)"),
    row("analog_actuator_model", "", v("\"eq2_1a\""), Range::Choice(&["eq2_1a", "step_charge"]),
        "actuator energy of analog drive: from the voltage history, or ½·C·ΔV² per step", "(2.1a)"),
    row("analog_motion_period_s", "s", v("1.0"), Range::OpenClosed(n(0.0), n(1e6)), "motion period T_act of (2.1a)", "(2.1a)"),
    row("budget_w", "W", v("0.001"), Range::OpenClosed(n(0.0), n(1e3)), "power budget", "§1.1"),
    row("battery_j", "J", v("2.88"), Range::OpenClosed(n(0.0), n(1e9)), "battery energy (0.8 mWh)", "§1.1"),
];

/// `[monitor.analog]`: the amplifier of Figure 2.3.
#[rustfmt::skip]
pub const ANALOG: &[KeyDef] = &[
    row("supply_v", "V", v("20.0"), Range::Closed(n(0.0), n(1e3)), "supply V_s of the ±V_s rails", "(2.4)"),
    row("iq_a", "A", v("1e-5"), Range::Closed(n(0.0), n(1.0)), "quiescent current I_q,op (§2.1.2's 400 µW)", "(2.4)"),
];

impl PowerConfig {
    /// Rejects NaN, infinities, negatives and implausible magnitudes; the error names the field
    /// and the range of its row in [`MONITOR`] or [`ANALOG`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fields = [
            (
                "",
                MONITOR,
                "actuator_capacitance_f",
                self.actuator_capacitance_f,
            ),
            ("", MONITOR, "drive_voltage_v", self.drive_voltage_v),
            ("", MONITOR, "e_switch_j", self.e_switch_j),
            ("", MONITOR, "sensing_iq_a", self.sensing_iq_a),
            ("analog.", ANALOG, "supply_v", self.analog.supply_v),
            ("analog.", ANALOG, "iq_a", self.analog.iq_a),
            (
                "",
                MONITOR,
                "analog_motion_period_s",
                self.analog_motion_period_s,
            ),
            ("", MONITOR, "budget_w", self.budget_w),
            ("", MONITOR, "battery_j", self.battery_j),
        ];
        for (sub, table, key, v) in fields {
            models::keys::def(table, key)
                .check(v, &|_| f64::NAN)
                .map_err(|range| ConfigError {
                    field: format!("monitor.{sub}{key}"),
                    value: v,
                    range,
                })?;
        }
        Ok(())
    }

    /// The sensing model this configuration selects.
    pub fn sensing_model(&self) -> SensingModel {
        match self.sensing {
            SensingKind::Eq2_31 => SensingModel::Eq2_31 {
                iq_a: self.sensing_iq_a,
            },
            SensingKind::StateOfTheArt => SensingModel::StateOfTheArt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        assert_eq!(PowerConfig::default().validate(), Ok(()));
    }

    #[test]
    fn rejects_nan_negative_and_inf_naming_the_field() {
        type Case = (fn(&mut PowerConfig), &'static str);
        let cases: [Case; 5] = [
            (|c| c.drive_voltage_v = f64::NAN, "monitor.drive_voltage_v"),
            (
                |c| c.actuator_capacitance_f = -1e-9,
                "monitor.actuator_capacitance_f",
            ),
            (|c| c.analog.iq_a = -1.0, "monitor.analog.iq_a"),
            (|c| c.sensing_iq_a = f64::INFINITY, "monitor.sensing_iq_a"),
            (|c| c.battery_j = 0.0, "monitor.battery_j"),
        ];
        for (set, field) in cases {
            let mut c = PowerConfig::default();
            set(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.field, field);
            let msg = err.to_string();
            assert!(msg.starts_with(field) && msg.contains(&err.range), "{msg}");
        }
    }

    #[test]
    fn toml_partial_and_unknown_fields() {
        let c: PowerConfig = toml::from_str(
            "drive_voltage_v = 30.0\nsensing = \"state_of_the_art\"\nactuator_model = \"eq2_1b\"\n[analog]\niq_a = 1e-8\n",
        )
        .unwrap();
        assert_eq!(c.drive_voltage_v, 30.0);
        assert_eq!(c.analog.iq_a, 1e-8);
        assert_eq!(c.analog.supply_v, 20.0);
        assert_eq!(c.sensing_model(), SensingModel::StateOfTheArt);
        assert_eq!(c.actuator_model, ActuatorSwitchingModel::Eq2_1b);
        assert!(toml::from_str::<PowerConfig>("drive_voltage = 1.0").is_err());
        assert!(toml::from_str::<PowerConfig>("[analog]\nsupply = 1.0").is_err());
    }
}
