//! What describes one controller kind: its tables ([`KindDef`], static, for the scenario
//! reference and the checks of what a kind reads) and the hooks on its parameters
//! ([`ControllerParams`]: validation, target, schedule, build). Each kind implements both in
//! its own module; `config::REGISTRY` lists the kinds, and everything that needs to
//! know every kind (the scenario loader, its checks, the reference printer, the JSON Schema's
//! kind list by test) reads that one list.

use crate::api::JointController;
use crate::api::NominalModel;
use crate::fields::ConfigError;
use crate::sensing_off::SensingOffParams;

pub use crate::table::{KindDef, KindTable};

/// How a controller can reach its target, for the check that the joint can reach it at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// The output at `t_f_s` from rest under an on-off schedule of `switches` instants that
    /// starts at level `initial_on` (SAA).
    Switching {
        t_f_s: f64,
        switches: usize,
        initial_on: bool,
    },
    /// A steady output held with the input in [0, 1] (HA's duty phase, LQG, PWM).
    Held,
}

/// The target a kind drives its joint to, and the table that sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// The table of its `r` (`saa`, or `lqg` for PWM).
    pub table: &'static str,
    pub r: f64,
    pub reach: Reach,
}

/// The hooks of one kind on its parameters (a kind may read another's table: PWM's are
/// `pwm::PwmWithLqg`).
pub trait ControllerParams {
    /// Checks its tables, naming the dotted field and the allowed range.
    fn validate(&self) -> Result<(), ConfigError>;
    /// Its reference r (output units), if it has one.
    fn reference(&self) -> Option<f64> {
        None
    }
    /// The target the joint must be able to reach, if the kind drives it to one.
    fn target(&self) -> Option<Target> {
        None
    }
    /// When it counts itself converged and stops sensing.
    fn sensing_off(&self) -> Option<SensingOffParams> {
        None
    }
    /// The latest instant each of its switching keys puts into an iteration: `(dotted key,
    /// instant in s)`.
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// Whether the kind is built here; false for a program of the user's, which plans at
    /// run time in its own process (the plant checks every program it is sent).
    fn built_here(&self) -> bool {
        true
    }
    /// Builds the controller. `model` (the joint preset's nominal model) is needed by the
    /// model-based kinds; `seed` seeds its random stream (ChaCha8).
    fn build(
        &self,
        model: Option<&NominalModel>,
        seed: u64,
    ) -> Result<Box<dyn JointController>, ConfigError>;
}

impl<T: ControllerParams + ?Sized> ControllerParams for &T {
    fn validate(&self) -> Result<(), ConfigError> {
        (**self).validate()
    }
    fn reference(&self) -> Option<f64> {
        (**self).reference()
    }
    fn target(&self) -> Option<Target> {
        (**self).target()
    }
    fn sensing_off(&self) -> Option<SensingOffParams> {
        (**self).sensing_off()
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        (**self).latest_instants()
    }
    fn built_here(&self) -> bool {
        (**self).built_here()
    }
    fn build(
        &self,
        model: Option<&NominalModel>,
        seed: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        (**self).build(model, seed)
    }
}

/// The latest of `v`, if any.
pub(crate) fn last(v: &[f64]) -> Option<f64> {
    v.iter()
        .copied()
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.max(t))))
}
