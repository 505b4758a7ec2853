//! Scenario configuration of one joint controller (`[controller]` table) and the validation
//! helpers every parameter struct uses.
//!
//! ```toml
//! [controller]
//! kind = "saa"            # "ha" | "saa" | "lqg" | "pwm" | "open-loop"
//! [controller.saa]        # only the table of the selected kind is validated
//! r = 0.3
//! ```
//!
//! Every error names the dotted field (`controller.<kind>.<field>`) and the allowed range.
//! NaN is rejected everywhere.

use serde::Deserialize;

use crate::api::JointController;
use crate::ha::{HaController, HaParams};
use crate::lqg::{LqgController, LqgParams, NominalModel};
use crate::open_loop::{OpenLoopController, OpenLoopParams};
use crate::pwm::{PwmController, PwmParams};
use crate::saa::{SaaController, SaaParams};

/// A configuration value outside its allowed range, or a configuration that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// `field` holds `value`, which is not `allowed`.
    #[error("{field} = {value}: allowed {allowed}")]
    OutOfRange {
        field: String,
        value: String,
        allowed: String,
    },
    /// A structural problem (length mismatch, missing preset, ...).
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    /// LQG and PWM are designed from the nominal model, which the caller did not supply.
    #[error("controller.{kind}: needs the nominal model (A, B, C, u_max) of the joint preset")]
    MissingModel { kind: &'static str },
}

impl ConfigError {
    pub(crate) fn invalid(field: String, reason: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field,
            reason: reason.into(),
        }
    }
}

/// Builds dotted field names and range errors for one parameter table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fields<'a>(pub &'a str);

impl Fields<'_> {
    pub fn name(&self, field: &str) -> String {
        format!("{}.{field}", self.0)
    }

    fn out(&self, field: &str, value: impl std::fmt::Display, allowed: String) -> ConfigError {
        ConfigError::OutOfRange {
            field: self.name(field),
            value: value.to_string(),
            allowed,
        }
    }

    /// `lo <= v <= hi`, finite.
    pub fn closed(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.out(field, v, format!("[{lo}, {hi}]")))
        }
    }

    /// `lo < v <= hi`, finite.
    pub fn open_closed(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(())
        } else {
            Err(self.out(field, v, format!("({lo}, {hi}]")))
        }
    }

    /// Finite (any sign).
    pub fn finite(&self, field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.out(field, v, "a finite number".into()))
        }
    }

    /// `lo <= v <= hi` for integers.
    pub fn int(&self, field: &str, v: u64, lo: u64, hi: u64) -> Result<(), ConfigError> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.out(field, v, format!("[{lo}, {hi}]")))
        }
    }

    /// A `[lo, hi]` range with `lo_min <= lo <= hi <= hi_max`.
    pub fn range(
        &self,
        field: &str,
        v: [f64; 2],
        lo_min: f64,
        hi_max: f64,
    ) -> Result<(), ConfigError> {
        let ok =
            v.iter().all(|x| x.is_finite()) && lo_min <= v[0] && v[0] <= v[1] && v[1] <= hi_max;
        if ok {
            Ok(())
        } else {
            Err(self.out(
                field,
                format!("[{}, {}]", v[0], v[1]),
                format!("[lo, hi] with {lo_min} <= lo <= hi <= {hi_max}"),
            ))
        }
    }
}

/// Which controller a joint runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    Ha,
    Saa,
    Lqg,
    Pwm,
    OpenLoop,
}

/// The `[controller]` table: the selected kind plus one optional table per kind (defaults
/// apply to missing tables and fields). PWM uses both `[controller.lqg]` (the voltage
/// command) and `[controller.pwm]` (the carrier).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    #[serde(default)]
    pub ha: HaParams,
    #[serde(default)]
    pub saa: SaaParams,
    #[serde(default)]
    pub lqg: LqgParams,
    #[serde(default)]
    pub pwm: PwmParams,
    #[serde(default)]
    pub open_loop: OpenLoopParams,
}

impl ControllerConfig {
    /// Validates the table of the selected kind (and `lqg` for PWM).
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.kind {
            ControllerKind::Ha => self.ha.validate(),
            ControllerKind::Saa => self.saa.validate(),
            ControllerKind::Lqg => self.lqg.validate(),
            ControllerKind::Pwm => {
                self.lqg.validate()?;
                self.pwm.validate()
            }
            ControllerKind::OpenLoop => self.open_loop.validate(),
        }
    }

    /// Builds the selected controller. `model` (the joint preset's nominal model) is needed by
    /// LQG and PWM only; `seed` seeds the SAA perturbation stream (ChaCha8).
    pub fn build(
        &self,
        model: Option<&NominalModel>,
        seed: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        self.validate()?;
        Ok(match self.kind {
            ControllerKind::Ha => Box::new(HaController::new(self.ha.clone())?),
            ControllerKind::Saa => Box::new(SaaController::with_seed(self.saa.clone(), seed)?),
            ControllerKind::Lqg => {
                let m = model.ok_or(ConfigError::MissingModel { kind: "lqg" })?;
                Box::new(LqgController::new(self.lqg.clone(), m)?)
            }
            ControllerKind::Pwm => {
                let m = model.ok_or(ConfigError::MissingModel { kind: "pwm" })?;
                Box::new(PwmController::new(self.lqg.clone(), self.pwm.clone(), m)?)
            }
            ControllerKind::OpenLoop => Box::new(OpenLoopController::new(self.open_loop.clone())?),
        })
    }
}

/// Seconds to whole nanoseconds (rounded), for sample instants.
pub(crate) fn s_to_ns(s: f64) -> u64 {
    (s * 1e9).round().max(0.0) as u64
}

/// Whole nanoseconds to seconds.
pub(crate) fn ns_to_s(ns: u64) -> f64 {
    ns as f64 * 1e-9
}
