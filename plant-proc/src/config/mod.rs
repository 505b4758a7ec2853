//! The `[plant]` section of a scenario ([`PlantConfig`]) and its validation, in one place;
//! which joint model each leg runs against (presets, custom models, the plant family's
//! members) is [`joint`]'s.

use serde::{Deserialize, Serialize};

pub mod joint;
pub mod keys;

pub use joint::{CustomModel, ExplicitDeviations, Parametric, UncertaintyKind};

use crate::disturbance::Disturbance;
use crate::disturbance::kinds::payload::Payload;
use crate::disturbance::kinds::push::Push;
use crate::fields::{FieldError, check_def, field_error};
use models::joint as joint_model;

/// `plant.model`: what the plant simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PlantModel {
    /// Independent piezo joints, one per leg.
    #[default]
    Joint,
    /// A rapier3d body with `legs` legs of two piezo joints each (0 = lift, 1 = swing).
    Robot,
}

/// `[plant]`: the physics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// `"joint"` (default): independent piezo joints, one per leg; `"robot"`: a rapier3d body
    /// with `legs` legs of two piezo joints each (0 = lift, 1 = swing), see `[plant.robot]`.
    #[serde(default)]
    pub model: PlantModel,
    /// `[plant.robot]`: geometry, masses, contact and terrain (model = "robot").
    #[serde(default)]
    pub robot: Option<crate::robot::RobotParams>,
    /// Gait of the robot: `"tripod"` (default), `"wave"`, `"ripple"`; sets each leg's phase.
    #[serde(default = "default_gait")]
    pub gait: crate::robot::GaitKind,
    /// A joint preset name (`macro-testbed`, `mems-leg`) or `custom` (then `[plant.custom]`).
    pub preset: String,
    #[serde(default)]
    pub custom: Option<CustomModel>,
    /// Legs (independent joints for `model = "joint"`), 1..=MAX_LEGS.
    #[serde(default = "one")]
    pub legs: usize,
    /// Leg step iterations per leg, >= 1.
    pub iterations: u64,
    /// Iteration period (s): 1 / stepping rate. Default 0.2 s (5 motions per second).
    #[serde(default = "default_period")]
    pub step_period_s: f64,
    /// Put each joint back at rest at every iteration start (3.8). Default true.
    #[serde(default = "yes")]
    pub reset_each_iteration: bool,
    #[serde(default)]
    pub uncertainty: UncertaintyKind,
    /// First corner for `uncertainty = "corners"`, 0..=7.
    #[serde(default)]
    pub corner: usize,
    #[serde(default)]
    pub deviations: Option<ExplicitDeviations>,
    #[serde(default)]
    pub parametric: Parametric,
    /// `"sigma"`: measurement noise d_v of (3.5) with the fixed σ `noise_sigma`;
    /// `"circuit"`: σ from the sensing circuit's noise (2.32) at each sample's period, see
    /// `[plant.sensor_circuit]`.
    #[serde(default)]
    pub noise_model: NoiseModel,
    /// Measurement noise σ in output units (zero-mean Gaussian d_v of (3.5)); 0 = none.
    #[serde(default)]
    pub noise_sigma: f64,
    #[serde(default)]
    pub sensor_circuit: Option<SensorCircuit>,
    /// Record the noise-free output this long after each iteration start (s), for reports
    /// (`truth.csv`, `legs[].truth_final`); not a measurement. Must lie in (0, step_period_s).
    #[serde(default)]
    pub truth_probe_s: Option<f64>,
    /// `[[plant.disturbances]]`, in time order (robot runs).
    #[serde(default)]
    pub disturbances: Vec<crate::disturbance::ScheduledDisturbance>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseModel {
    #[default]
    Sigma,
    Circuit,
}

/// `[plant.sensor_circuit]`: what (2.32) needs that the dissertation does not give.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorCircuit {
    /// Op-amp voltage noise density v_n,op (V/√Hz); (2.33) cannot supply it (see
    /// `models::power::sensing::eq2_33_vn_op`).
    pub vn_op_v_per_rthz: f64,
    /// Sensing circuit output per unit of joint output (V/rad for mems-leg).
    pub sensitivity_v_per_unit: f64,
}

fn default_gait() -> crate::robot::GaitKind {
    crate::robot::GaitKind::Tripod
}
fn one() -> usize {
    1
}
fn yes() -> bool {
    true
}
fn default_period() -> f64 {
    0.2
}

impl PlantConfig {
    /// Checks every field; the error names the first bad one and what is allowed.
    pub fn validate(&self) -> Result<(), FieldError> {
        // In this order, so a scenario with several errors is told about the same one first.
        self.validate_shape()?;
        self.check("noise_sigma", self.noise_sigma)?;
        self.validate_robot_legs()?;
        self.validate_disturbances()?;
        self.validate_sensing()?;
        self.validate_uncertainty()
    }

    /// Legs, robot parameters, preset, iterations and their period.
    fn validate_shape(&self) -> Result<(), FieldError> {
        if self.is_robot() {
            if !crate::robot::params::legs_allowed(self.legs) {
                return Err(field_error(
                    "plant.legs",
                    format!(
                        "is {}; allowed for a robot: an even number in 2..={}",
                        self.legs,
                        crate::robot::params::MAX_ROBOT_LEGS
                    ),
                ));
            }
            self.robot_params().validate().map_err(robot_field_error)?;
        }
        self.preset()?;
        self.check("legs", self.legs as f64)?;
        self.check("iterations", self.iterations as f64)?;
        self.check("step_period_s", self.step_period_s)
    }

    /// `plant.<key>` against its row of [`keys::PLANT`].
    fn check(&self, key: &str, v: f64) -> Result<(), FieldError> {
        let at = |k: &str| match k {
            "step_period_s" => self.step_period_s,
            _ => f64::NAN,
        };
        check_def("plant", keys::PLANT, key, v, &at)
    }

    /// `plant.robot.legs` must not contradict `plant.legs`.
    fn validate_robot_legs(&self) -> Result<(), FieldError> {
        if let Some(r) = &self.robot {
            let default = crate::robot::RobotParams::default().legs;
            if r.legs != self.legs && r.legs != default {
                return Err(field_error(
                    "plant.robot.legs",
                    format!(
                        "is {} but plant.legs is {}; allowed: leave it out (plant.legs sets the leg count)",
                        r.legs, self.legs
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `[[plant.disturbances]]`: each valid, robot runs only, in time order.
    fn validate_disturbances(&self) -> Result<(), FieldError> {
        for (i, d) in self.disturbances.iter().enumerate() {
            d.validate(i, self.legs)?;
            if !self.is_robot() {
                return Err(field_error(
                    &format!("plant.disturbances[{i}]"),
                    "disturbances need model = \"robot\"",
                ));
            }
            if let Disturbance::Push(Push { impulse_n_s }) = d.what {
                self.check_push(i, impulse_n_s)?;
            }
            if i > 0 && d.t_s < self.disturbances[i - 1].t_s {
                return Err(field_error(
                    &format!("plant.disturbances[{i}].t_s"),
                    "is earlier than the previous disturbance; allowed: non-decreasing times",
                ));
            }
        }
        Ok(())
    }

    /// Push `i` against what a physics step resolves (see
    /// [`crate::robot::RobotParams::resolvable_speed_m_s`]), at the mass the robot has then
    /// (its payload as the disturbances before set it).
    fn check_push(&self, i: usize, impulse_n_s: [f64; 3]) -> Result<(), FieldError> {
        let mut p = self.robot_params();
        for d in &self.disturbances[..i] {
            if let Disturbance::Payload(Payload { value }) = d.what {
                p.payload_kg = value;
            }
        }
        let j = impulse_n_s.iter().map(|v| v * v).sum::<f64>().sqrt();
        let (m, v_max) = (p.total_mass_kg(), p.resolvable_speed_m_s());
        if j / m <= v_max {
            return Ok(());
        }
        Err(field_error(
            &format!("plant.disturbances[{i}].impulse_n_s"),
            format!(
                "|J| = {j:e} N·s would move the {:.1} mg robot at {:.3} m/s; allowed: |J| ≤ {:.4e} N·s \
                 (mass × foot_radius_m / dt_ns: faster, a foot moves more than its {} mm radius \
                 in one {} µs step and the step cannot resolve its contacts)",
                m * 1e6,
                j / m,
                m * v_max,
                p.foot_radius_m * 1e3,
                p.dt_ns as f64 * 1e-3
            ),
        ))
    }

    /// The ground-truth probe and the sensing circuit.
    fn validate_sensing(&self) -> Result<(), FieldError> {
        if let Some(p) = self.truth_probe_s {
            self.check("truth_probe_s", p)?;
        }
        match (self.noise_model, &self.sensor_circuit) {
            (NoiseModel::Circuit, None) => Err(field_error(
                "plant.sensor_circuit",
                "is missing; noise_model = \"circuit\" needs vn_op_v_per_rthz and sensitivity_v_per_unit",
            )),
            (_, Some(c)) => {
                let (p, t, none) = ("plant.sensor_circuit", keys::SENSOR_CIRCUIT, &|_: &str| {
                    f64::NAN
                });
                check_def(p, t, "vn_op_v_per_rthz", c.vn_op_v_per_rthz, none)?;
                check_def(
                    p,
                    t,
                    "sensitivity_v_per_unit",
                    c.sensitivity_v_per_unit,
                    none,
                )
            }
            _ => Ok(()),
        }
    }

    /// The plant-family member: corner, parametric sizes, explicit deviations.
    fn validate_uncertainty(&self) -> Result<(), FieldError> {
        self.check("corner", self.corner as f64)?;
        let q = &self.parametric;
        for (key, v) in [
            ("stiffness", q.stiffness),
            ("gain", q.gain),
            ("damping", q.damping),
        ] {
            check_def("plant.parametric", keys::PARAMETRIC, key, v, &|_| f64::NAN)?;
        }
        if self.uncertainty == UncertaintyKind::Explicit && self.deviations.is_none() {
            return Err(field_error(
                "plant.deviations",
                "is missing; uncertainty = \"explicit\" needs [plant.deviations]",
            ));
        }
        if let Some(d) = &self.deviations {
            let p = self.preset()?;
            let limits = joint_model::limits(&p)
                .map_err(|e| field_error("plant.deviations", e.to_string()))?;
            joint::to_deviations(d)
                .check(&limits)
                .map_err(|e| field_error("plant.deviations", e.to_string()))?;
        }
        if self.uncertainty != UncertaintyKind::None && self.preset == "custom" {
            return Err(field_error(
                "plant.uncertainty",
                "a custom model has no uncertainty bounds; allowed: \"none\"",
            ));
        }
        Ok(())
    }

    pub fn is_robot(&self) -> bool {
        self.model == PlantModel::Robot
    }

    /// Scheduled disturbances that fall after the run's end (the last leg starts up to a
    /// step late), as warnings: a shortened run (`--set plant.iterations=3`) is legitimate,
    /// but nobody should wonder where the disturbance went.
    pub fn late_disturbances(&self) -> Vec<String> {
        let end_s = (self.iterations + 1) as f64 * self.step_period_s;
        self.disturbances
            .iter()
            .enumerate()
            .filter(|(_, d)| d.t_s >= end_s)
            .map(|(i, d)| {
                format!(
                    "plant.disturbances[{i}] ({}) at t_s = {} s is after the run's end ({end_s} s) and will not be applied",
                    d.what.kind(),
                    d.t_s
                )
            })
            .collect()
    }

    /// Joints per leg: two (lift, swing) on the robot, one otherwise.
    pub fn joints_per_leg(&self) -> usize {
        if self.is_robot() { 2 } else { 1 }
    }

    /// The robot's parameters, with `legs` from `plant.legs`.
    pub fn robot_params(&self) -> crate::robot::RobotParams {
        crate::robot::RobotParams {
            legs: self.legs,
            ..self.robot.clone().unwrap_or_default()
        }
    }
}

/// A robot parameter's error as a field error, its key named once (the robot's own errors
/// already spell `plant.robot.<key>`).
fn robot_field_error(e: crate::robot::RobotError) -> FieldError {
    use crate::robot::RobotError as E;
    match e {
        E::OutOfRange {
            field,
            value,
            range,
        } => field_error(
            &format!("plant.robot.{field}"),
            format!("is {value}; allowed: {range}"),
        ),
        E::TooMany { field, count, max } => field_error(
            &format!("plant.robot.{field}"),
            format!("has {count} entries; allowed: at most {max}"),
        ),
        E::UnsupportedPreset(_) => field_error("plant.preset", e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot_with_disturbance(t_s: f64) -> PlantConfig {
        serde_json::from_value(serde_json::json!({
            "model": "robot", "preset": "mems-leg", "legs": 6, "iterations": 3,
            "step_period_s": 0.02,
            "disturbances": [{"t_s": t_s, "kind": "friction", "value": 0.3}],
        }))
        .unwrap()
    }

    #[test]
    fn disturbances_after_the_run_are_warned_about_not_refused() {
        let late = robot_with_disturbance(1.0);
        assert!(late.validate().is_ok());
        let w = late.late_disturbances();
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("plant.disturbances[0]") && w[0].contains("0.08 s"),
            "{w:?}"
        );
        assert!(robot_with_disturbance(0.05).late_disturbances().is_empty());
    }

    fn robot_pushed(disturbances: serde_json::Value) -> PlantConfig {
        serde_json::from_value(serde_json::json!({
            "model": "robot", "preset": "mems-leg", "legs": 6, "iterations": 3,
            "step_period_s": 0.02, "disturbances": disturbances,
        }))
        .unwrap()
    }

    /// A push faster than a step resolves (a foot moving more than its radius per step) is
    /// refused naming the bound, at the mass the robot has then.
    #[test]
    fn a_push_beyond_what_a_step_resolves_is_refused() {
        let push =
            |j: f64| serde_json::json!({"t_s": 0.01, "kind": "push", "impulse_n_s": [j, 0.0, 0.0]});
        let bound = {
            let p = crate::robot::RobotParams::default();
            p.total_mass_kg() * p.resolvable_speed_m_s()
        };
        assert!(
            robot_pushed(serde_json::json!([push(bound * 0.99)]))
                .validate()
                .is_ok()
        );
        let e = robot_pushed(serde_json::json!([push(1e-3)]))
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("plant.disturbances[0].impulse_n_s") && e.contains("|J| ≤ 1.15"),
            "{e}"
        );
        // With 50 mg more on board by then, the same push is slow enough.
        let heavier = serde_json::json!([
            {"t_s": 0.0, "kind": "payload", "value": 5e-5},
            push(bound * 1.5),
        ]);
        assert!(robot_pushed(heavier).validate().is_ok());
    }

    #[test]
    fn robot_legs_must_not_contradict_plant_legs() {
        let mut c = robot_with_disturbance(0.05);
        c.robot = Some(crate::robot::RobotParams {
            legs: 8,
            ..Default::default()
        });
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("plant.robot.legs") && e.contains("plant.legs"),
            "{e}"
        );
    }
}
