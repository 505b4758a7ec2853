//! `[plant.robot]`: the robot's immutable geometry, masses and solver settings (SI units).
//! Defaults are at the dissertation's scale: a 6×3×1 mm silicon body (~42 mg) with six 2 mm
//! legs, ~45 mg in all. Ranges, units and meanings are the rows of
//! [`crate::config::keys::ROBOT`], which validation checks and the reference prints.

use serde::Deserialize;

use super::coupling::CouplingKind;
use super::error::{RobotError, check};
use super::terrain::TerrainParams;
use crate::config::keys::ROBOT;

/// The most legs a robot may have: the run's leg cap ([`ipc_types::MAX_LEGS`]); the cost is
/// linear in legs (`piezogait bench robot`).
pub const MAX_ROBOT_LEGS: usize = ipc_types::MAX_LEGS;

/// Robot geometry and simulation settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Legs, even, 2..=[`MAX_ROBOT_LEGS`]. Default 6.
    pub legs: usize,
    /// Body box length along x (m). Default 6 mm.
    pub body_length_m: f64,
    /// Body box width along z (m). Default 3 mm.
    pub body_width_m: f64,
    /// Body box height along y (m). Default 1 mm.
    pub body_height_m: f64,
    /// Density of body and legs (kg/m³). Default 2330 (silicon).
    pub density_kg_m3: f64,
    /// Payload carried at the body's centre (kg), 0..=100 mg. Default 0.
    pub payload_kg: f64,
    /// Edge of the cubic hip block at each leg pivot, rigid with the body (m). Default 0.4 mm.
    pub hip_size_m: f64,
    /// Leg link length, pivot to foot centre (m). Default 2 mm.
    pub leg_length_m: f64,
    /// Leg link square cross-section edge (m). Default 0.35 mm (0.57 mg link).
    pub leg_width_m: f64,
    /// Leg angle below the horizontal at rest (deg). Default 45.
    pub leg_down_deg: f64,
    /// Foot sphere radius (m); only the feet and the body touch the ground. Default 0.1 mm.
    pub foot_radius_m: f64,
    /// Joint end stops at ±this (deg). Default 24, the leg's travel; a full step from rest
    /// (peak ≈ 0.44 rad) touches the stop.
    pub joint_range_deg: f64,
    /// Coulomb friction of every contact with the ground (outside friction patches): the
    /// ground's coefficient rules the pair, the feet's and body's own do not enter. Default 0.8.
    pub friction: f64,
    /// Gravity (m/s², pointing −y). Default 9.81.
    pub gravity_m_s2: f64,
    /// Physics step (ns). Default 40 µs (chosen by measurement with the exact coupling, see
    /// `plant-proc/examples/{step_probe,settings_probe}.rs` and the README; 20 µs / 4
    /// substeps before issue 12).
    pub dt_ns: u64,
    /// Solver substeps per step (rapier `num_solver_iterations`), 1..=16. Default 2: at 40 µs
    /// one substep lets a standing robot's height drift 2.8 µm per 0.8 s; 50 µs / 3 costs the
    /// same but slows `hexapod-ha`'s walk by 17 % (its 5 kHz hold is 4 steps long).
    pub solver_substeps: usize,
    /// PGS iterations inside each substep (rapier `num_internal_pgs_iterations`), 1..=16.
    /// Default 1: both motors act on the leg link itself, and the exact coupling accounts for
    /// the motor row's convergence per pass (`coupling::exact::motor_substep`); more
    /// iterations cost ~40 % per step each and slowed the walk (contacts) in every setting
    /// measured.
    pub pgs_iterations: usize,
    /// Contact natural frequency (Hz), ≥ 3 kHz keeps mm feet from sinking (the static contact
    /// gets twice this). Default 3000.
    pub contact_frequency_hz: f64,
    /// How the joint models drive their motors: `"exact"` (default) or `"averaged"` (the
    /// coupling before issue 12), see [`super::coupling`].
    pub coupling: CouplingKind,
    /// Gap between feet and ground at the start (m). Default 0.
    pub spawn_clearance_m: f64,
    /// rapier's default linear speed cap (0.4 m/s at `length_unit = 1e-3`), the setting
    /// before issue 24, kept only to compare against: it breaks free fall and pushes.
    /// Default false (no cap; see `body/build.rs`).
    pub speed_cap: bool,
    pub terrain: TerrainParams,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            legs: 6,
            body_length_m: 6e-3,
            body_width_m: 3e-3,
            body_height_m: 1e-3,
            density_kg_m3: 2330.0,
            payload_kg: 0.0,
            hip_size_m: 0.4e-3,
            leg_length_m: 2e-3,
            leg_width_m: 0.35e-3,
            leg_down_deg: 45.0,
            foot_radius_m: 0.1e-3,
            joint_range_deg: 24.0,
            friction: 0.8,
            gravity_m_s2: 9.81,
            dt_ns: 40_000,
            solver_substeps: 2,
            pgs_iterations: 1,
            contact_frequency_hz: 3000.0,
            coupling: CouplingKind::Exact,
            spawn_clearance_m: 0.0,
            speed_cap: false,
            terrain: TerrainParams::default(),
        }
    }
}

/// Whether a robot may have `legs` legs: an even number in 2..=[`MAX_ROBOT_LEGS`].
pub fn legs_allowed(legs: usize) -> bool {
    (2..=MAX_ROBOT_LEGS).contains(&legs) && legs.is_multiple_of(2)
}

impl RobotParams {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), RobotError> {
        if !legs_allowed(self.legs) {
            return Err(RobotError::OutOfRange {
                field: "legs".into(),
                value: self.legs as f64,
                range: format!("an even number in [2, {MAX_ROBOT_LEGS}]"),
            });
        }
        let at = |k: &str| match k {
            "leg_length_m" => self.leg_length_m,
            _ => f64::NAN,
        };
        for (key, v) in self.numbers() {
            check(ROBOT, "", key, v, &at)?;
        }
        self.terrain.validate()
    }

    /// Every numeric key with its value, in the table's order ([`ROBOT`]; `legs` and the
    /// enum `coupling` are checked by their own rules).
    fn numbers(&self) -> [(&'static str, f64); 18] {
        [
            ("body_length_m", self.body_length_m),
            ("body_width_m", self.body_width_m),
            ("body_height_m", self.body_height_m),
            ("density_kg_m3", self.density_kg_m3),
            ("payload_kg", self.payload_kg),
            ("hip_size_m", self.hip_size_m),
            ("leg_length_m", self.leg_length_m),
            ("leg_width_m", self.leg_width_m),
            ("leg_down_deg", self.leg_down_deg),
            ("foot_radius_m", self.foot_radius_m),
            ("joint_range_deg", self.joint_range_deg),
            ("friction", self.friction),
            ("gravity_m_s2", self.gravity_m_s2),
            ("dt_ns", self.dt_ns as f64),
            ("solver_substeps", self.solver_substeps as f64),
            ("pgs_iterations", self.pgs_iterations as f64),
            ("contact_frequency_hz", self.contact_frequency_hz),
            ("spawn_clearance_m", self.spawn_clearance_m),
        ]
    }

    /// Leg pairs (legs per side).
    pub fn pairs(&self) -> usize {
        self.legs / 2
    }

    /// Mass of the bare body box (kg).
    pub fn body_mass_kg(&self) -> f64 {
        self.density_kg_m3 * self.body_length_m * self.body_width_m * self.body_height_m
    }

    /// Mass of one hip link (kg).
    pub fn hip_mass_kg(&self) -> f64 {
        self.density_kg_m3 * self.hip_size_m.powi(3)
    }

    /// Mass of one leg link (kg).
    pub fn leg_mass_kg(&self) -> f64 {
        self.density_kg_m3 * self.leg_length_m * self.leg_width_m.powi(2)
    }

    /// The fastest the robot may be pushed (m/s): a foot then moves its own radius in one
    /// physics step, as far as a step can carry it and still meet a surface it is heading
    /// for (faster, CCD would clamp the motion and drop time). A push of |J| / m above this
    /// is refused at validation.
    pub fn resolvable_speed_m_s(&self) -> f64 {
        self.foot_radius_m / (self.dt_ns as f64 * 1e-9)
    }

    /// Total robot mass with payload (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.body_mass_kg()
            + self.payload_kg
            + self.legs as f64 * (self.hip_mass_kg() + self.leg_mass_kg())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_at_scale() {
        let p = RobotParams::default();
        p.validate().unwrap();
        let mg = p.total_mass_kg() * 1e6;
        assert!((44.0..47.0).contains(&mg), "{mg} mg");
    }

    #[test]
    fn errors_name_the_field() {
        let p = RobotParams {
            legs: 7,
            ..RobotParams::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("plant.robot.legs")
        );
        let p = RobotParams {
            friction: -1.0,
            ..RobotParams::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.contains("plant.robot.friction") && e.contains("[0.0, 10.0]"),
            "{e}"
        );
        let p = RobotParams {
            foot_radius_m: 3e-3,
            ..RobotParams::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.contains("plant.robot.foot_radius_m: is 0.003")
                && e.contains("[1e-6, 0.002] m (leg_length_m)"),
            "{e}"
        );
    }

    /// The table has a row for every key serde reads and nothing else.
    #[test]
    fn the_table_has_every_key() {
        let toml = serde_json::to_value(RobotParams::default()).unwrap();
        let mut keys: Vec<&str> = toml
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        keys.retain(|k| *k != "terrain");
        keys.sort_unstable();
        let mut rows: Vec<&str> = ROBOT.iter().map(|r| r.key).collect();
        rows.sort_unstable();
        assert_eq!(keys, rows);
    }
}
