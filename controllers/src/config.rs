//! Scenario configuration of one joint controller (`[controller]` table): which controller,
//! its parameters, and [`ControllerConfig::build`].
//!
//! ```toml
//! [controller]
//! kind = "saa"            # "ha" | "saa" | "lqg" | "pwm" | "open-loop" | "external"
//! [controller.saa]        # only the table of the selected kind is validated
//! r = 0.3
//! ```
//!
//! Every error names the dotted field (`controller.<kind>.<field>`) and the allowed range.
//! NaN is rejected everywhere.

use serde::Deserialize;

use crate::api::JointController;
pub use crate::fields::ConfigError;
use crate::ha::{HaController, HaParams};
use crate::lqg::{LqgController, LqgParams, NominalModel};
use crate::open_loop::{OpenLoopController, OpenLoopParams};
use crate::pwm::{PwmController, PwmParams};
use crate::saa::{SaaController, SaaParams};
use crate::sensing_off::SensingOffParams;

/// Which controller a joint runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    Ha,
    Saa,
    Lqg,
    Pwm,
    OpenLoop,
    /// A controller program of the user's (`[controller.external]`): the launcher starts it
    /// as the leg's controller process; it cannot be built here.
    External,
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
    #[serde(default)]
    pub external: ExternalParams,
    /// The controller hardware's latency between a measurement and the command that depends
    /// on it (s, default 0): applied by the plant (`plant-proc/src/barrier/latency.rs`).
    #[serde(default)]
    pub latency_s: f64,
    /// Uniform jitter added to `latency_s`, drawn per program from its own seeded stream (s,
    /// default 0).
    #[serde(default)]
    pub latency_jitter_s: f64,
}

/// The largest `latency_s` and `latency_jitter_s` accepted (s); each is further bounded by the
/// plant's iteration ([`ControllerConfig::validate_within`]).
pub const MAX_LATENCY_S: f64 = 10.0;

/// The `[controller]` keys that describe the link to the controller, not its law: a
/// `[[joint_controller]]` table that does not set one inherits it from `[controller]`.
pub const LINK_KEYS: &[&str] = &["latency_s", "latency_jitter_s"];

impl ControllerConfig {
    /// Validates the table of the selected kind (and `lqg` for PWM).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = crate::fields::Fields("controller");
        let t = crate::keys::CONTROLLER;
        f.fixed(t, "latency_s", self.latency_s)?;
        f.fixed(t, "latency_jitter_s", self.latency_jitter_s)?;
        match self.kind {
            ControllerKind::Ha => self.ha.validate(),
            ControllerKind::Saa => self.saa.validate(),
            ControllerKind::Lqg => self.lqg.validate(),
            ControllerKind::Pwm => {
                self.lqg.validate()?;
                self.pwm.validate()
            }
            ControllerKind::OpenLoop => self.open_loop.validate(),
            ControllerKind::External => self.external.validate(),
        }
    }

    /// The selected controller's reference r (output units), if it has one.
    pub fn reference(&self) -> Option<f64> {
        match self.kind {
            ControllerKind::Ha => Some(self.ha.r),
            ControllerKind::Saa => Some(self.saa.r),
            ControllerKind::Lqg | ControllerKind::Pwm => Some(self.lqg.r),
            ControllerKind::OpenLoop => self.open_loop.r,
            // Its program's own business: the scenario's params may hold anything.
            ControllerKind::External => None,
        }
    }

    /// When the selected controller counts itself converged and stops sensing (HA, SAA).
    pub fn sensing_off(&self) -> Option<SensingOffParams> {
        match self.kind {
            ControllerKind::Ha => Some(self.ha.sensing_off),
            ControllerKind::Saa => Some(self.saa.sensing_off),
            _ => None,
        }
    }

    /// The latest instant each switching key of the selected kind puts into an iteration:
    /// `(dotted key, instant in s)`.
    pub fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        let last = |v: &[f64]| {
            v.iter()
                .copied()
                .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.max(t))))
        };
        let mut out = Vec::new();
        match self.kind {
            ControllerKind::Ha => {
                out.push(("controller.ha.step_duration_s", self.ha.step_duration_s))
            }
            ControllerKind::Saa => {
                out.push(("controller.saa.t_f_s", self.saa.t_f_s));
                if let Some(t) = last(&self.saa.release_s) {
                    out.push(("controller.saa.release_s", t));
                }
            }
            ControllerKind::Lqg | ControllerKind::Pwm => {
                out.push(("controller.lqg.window_s", self.lqg.window_s));
            }
            ControllerKind::OpenLoop => {
                if let Some(t) = last(&self.open_loop.toggles_s) {
                    out.push(("controller.open_loop.toggles_s", t));
                }
            }
            // Its instants are the program's: the plant checks every program it is sent.
            ControllerKind::External => {}
        }
        out
    }

    /// Every switching instant of the selected kind falls inside an iteration of
    /// `step_period_s` (the plant would clip a later one, silently changing the motion).
    pub fn validate_within(&self, step_period_s: f64) -> Result<(), ConfigError> {
        let latest = self.latency_s + self.latency_jitter_s;
        if latest >= step_period_s {
            return Err(ConfigError::OutOfRange {
                field: "controller.latency_s".to_owned(),
                value: format!(
                    "{:?} s (+ latency_jitter_s {:?} s)",
                    self.latency_s, self.latency_jitter_s
                ),
                allowed: format!(
                    "latency_s + latency_jitter_s below the plant's iteration (plant.step_period_s = {step_period_s:?} s)"
                ),
            });
        }
        match self
            .latest_instants()
            .into_iter()
            .find(|&(_, t)| t >= step_period_s)
        {
            Some((field, t)) => Err(ConfigError::OutOfRange {
                field: field.to_owned(),
                value: format!("{t:?} s"),
                allowed: format!(
                    "instants before the end of the plant's iteration (plant.step_period_s = {step_period_s:?} s)"
                ),
            }),
            None => Ok(()),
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
            ControllerKind::External => {
                return Err(ConfigError::OutOfRange {
                    field: "controller.kind".into(),
                    value: "\"external\"".into(),
                    allowed: "a built-in kind here: an external controller runs in its own \
                              process, the program of controller.external.command"
                        .into(),
                });
            }
        })
    }
}

/// `[controller.external]`: a controller program of the user's, started by the launcher in
/// place of `piezogait-controller` for the legs whose joints select it. It speaks the
/// controller protocol itself (`controller_proc::external` for Rust, `python/piezogait` for
/// Python).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalParams {
    /// The program and its arguments: `["path/to/program", "arg", ...]`. A program with a
    /// `/` is relative to the scenario file's directory; a bare name is looked up next to the
    /// `piezogait` executable (where `cargo build --release` puts workspace binaries), then
    /// on `PATH`. The launcher appends `--host HOST.json --out DIR`.
    pub command: Vec<String>,
    /// Passed through to the program unchanged, as JSON in its host file (`external.params`
    /// of each joint).
    #[serde(default)]
    pub params: toml::Table,
}

impl ExternalParams {
    fn validate(&self) -> Result<(), ConfigError> {
        match self.command.first() {
            Some(p) if !p.trim().is_empty() => Ok(()),
            _ => Err(ConfigError::OutOfRange {
                field: "controller.external.command".into(),
                value: format!("{:?}", self.command),
                allowed: "a non-empty program name followed by its arguments, e.g. \
                          [\"piezogait-example-bang-bang\"]"
                    .into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> ControllerConfig {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn external_needs_a_program_and_is_never_built_here() {
        let c = parse(
            "kind = \"external\"\n[external]\ncommand = [\"prog\", \"-v\"]\n[external.params]\nk = 2\n",
        );
        c.validate().unwrap();
        assert_eq!(c.external.params["k"].as_integer(), Some(2));
        let e = c.build(None, 0).err().unwrap().to_string();
        assert!(e.contains("controller.external.command"), "{e}");
        for bad in ["[]", "[\" \"]"] {
            let c = parse(&format!(
                "kind = \"external\"\n[external]\ncommand = {bad}\n"
            ));
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains("controller.external.command"), "{e}");
        }
        let e = toml::from_str::<ControllerConfig>("kind = \"external\"\n[external]\ncmd = []\n");
        assert!(e.is_err(), "unknown keys are refused");
    }
}
