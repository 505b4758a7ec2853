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

use models::keys::table::{n, row, v};
use models::keys::{KeyDef, KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::api::JointController;
pub use crate::external::ExternalParams;
pub use crate::fields::ConfigError;
use crate::ha::HaParams;
use crate::kind::{ControllerParams, KindDef, KindTable, Target};
use crate::lqg::{LqgParams, NominalModel};
use crate::open_loop::OpenLoopParams;
use crate::pwm::{PwmParams, PwmWithLqg};
use crate::saa::SaaParams;
use crate::sensing_off::SensingOffParams;

/// Which controller a joint runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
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

/// The kinds `controller.kind` accepts, as scenarios spell them.
pub const KINDS: &[&str] = &NAMES;

/// `[controller]` (and each `[[joint_controller]]`).
#[rustfmt::skip]
pub const CONTROLLER: &[KeyDef] = &[
    row("kind", "", KeyDefault::Required, Range::Choice(KINDS), "which controller the joint runs", ""),
    row("latency_s", "s", v("0.0"), Range::Closed(n(0.0), n(MAX_LATENCY_S)),
        "controller hardware latency from a measurement to its command (also < plant.step_period_s with the jitter)", ""),
    row("latency_jitter_s", "s", v("0.0"), Range::Closed(n(0.0), n(MAX_LATENCY_S)),
        "uniform jitter added to latency_s, its own seeded stream", ""),
];

/// The `[controller]` keys that describe the link to the controller, not its law: a
/// `[[joint_controller]]` table that does not set one inherits it from `[controller]`.
pub const LINK_KEYS: &[&str] = &["latency_s", "latency_jitter_s"];

/// Where one kind's parameters are in a [`ControllerConfig`].
pub type ParamsOf = for<'a> fn(&'a ControllerConfig) -> Box<dyn ControllerParams + 'a>;

/// One kind of the [`REGISTRY`].
pub struct Registered {
    pub kind: ControllerKind,
    pub def: &'static KindDef,
    pub params: ParamsOf,
}

/// Every controller kind, once, in the order the reference and `controller.kind`'s range list
/// them: the scenario loader, its checks and the reference printer read kinds from here
/// (a kind of [`ControllerKind`] left out fails `every_kind_is_registered_once`).
#[rustfmt::skip]
pub const REGISTRY: &[Registered] = &[
    Registered { kind: ControllerKind::Ha, def: &crate::ha::KIND, params: |c| Box::new(&c.ha) },
    Registered { kind: ControllerKind::Saa, def: &crate::saa::KIND, params: |c| Box::new(&c.saa) },
    Registered { kind: ControllerKind::Lqg, def: &crate::lqg::KIND, params: |c| Box::new(&c.lqg) },
    Registered { kind: ControllerKind::Pwm, def: &crate::pwm::KIND, params: |c| Box::new(PwmWithLqg { lqg: &c.lqg, pwm: &c.pwm }) },
    Registered { kind: ControllerKind::OpenLoop, def: &crate::open_loop::KIND, params: |c| Box::new(&c.open_loop) },
    Registered { kind: ControllerKind::External, def: &crate::external::KIND, params: |c| Box::new(&c.external) },
];

/// The registered kinds' names, as scenarios spell them.
pub const NAMES: [&str; REGISTRY.len()] = {
    let mut names = [""; REGISTRY.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = REGISTRY[i].def.name;
        i += 1;
    }
    names
};

/// The kind named `name` (as scenarios spell it), if one is registered.
pub fn registered(name: &str) -> Option<&'static Registered> {
    REGISTRY.iter().find(|r| r.def.name == name)
}

/// Every `[controller.<table>]` some kind reads, once each, in registry order.
pub fn every_table() -> Vec<&'static KindTable> {
    let mut out: Vec<&'static KindTable> = Vec::new();
    for t in REGISTRY.iter().flat_map(|r| r.def.tables.iter().copied()) {
        if !out.iter().any(|o| o.name == t.name) {
            out.push(t);
        }
    }
    out
}

/// The table of `[controller.<sub>]` (`sub` as the scenario spells the table).
pub fn table_of(sub: &str) -> Option<&'static [KeyDef]> {
    let every = every_table();
    every.into_iter().find(|t| t.name == sub).map(|t| t.rows)
}

impl ControllerKind {
    /// Its entry in the [`REGISTRY`].
    pub fn registered(self) -> &'static Registered {
        (REGISTRY.iter().find(|r| r.kind == self))
            .expect("every kind is registered (tested by every_kind_is_registered_once)")
    }

    /// Its static description: name and tables.
    pub fn def(self) -> &'static KindDef {
        self.registered().def
    }

    /// As scenarios spell it (`open-loop`).
    pub fn name(self) -> &'static str {
        self.def().name
    }
}

impl ControllerConfig {
    /// The selected kind's parameters.
    pub fn params(&self) -> Box<dyn ControllerParams + '_> {
        (self.kind.registered().params)(self)
    }

    /// Validates the link keys and the tables of the selected kind (and `lqg` for PWM).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = crate::fields::Fields("controller");
        let t = CONTROLLER;
        f.fixed(t, "latency_s", self.latency_s)?;
        f.fixed(t, "latency_jitter_s", self.latency_jitter_s)?;
        self.params().validate()
    }

    /// The selected controller's reference r (output units), if it has one.
    pub fn reference(&self) -> Option<f64> {
        self.params().reference()
    }

    /// The target the selected controller drives its joint to, if any.
    pub fn target(&self) -> Option<Target> {
        self.params().target()
    }

    /// When the selected controller counts itself converged and stops sensing (HA, SAA).
    pub fn sensing_off(&self) -> Option<SensingOffParams> {
        self.params().sensing_off()
    }

    /// The latest instant each switching key of the selected kind puts into an iteration:
    /// `(dotted key, instant in s)`.
    pub fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        self.params().latest_instants()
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
        self.params().build(model, seed)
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

    /// The registry holds each variant of [`ControllerKind`] once, under the name serde
    /// gives it: serde's own list of variants is in its refusal of an unknown kind.
    #[test]
    fn every_kind_is_registered_once() {
        let e = toml::from_str::<ControllerConfig>("kind = \"?\"")
            .unwrap_err()
            .to_string();
        let listed = e.split("expected one of ").nth(1).expect("serde's list");
        let listed: Vec<&str> = (listed.lines().next().unwrap().split(", "))
            .map(|v| v.trim().trim_matches('`'))
            .collect();
        assert_eq!(listed, NAMES, "{e}");
        for r in REGISTRY {
            let c = parse(&format!("kind = \"{}\"", r.def.name));
            assert_eq!(c.kind, r.kind);
            // By name, not address: a `const` slice has no guaranteed single address (two
            // uses may be two copies; debug builds made them so).
            assert_eq!(c.kind.registered().def.name, r.def.name);
        }
        let tables: Vec<&str> = every_table().iter().map(|t| t.name).collect();
        assert_eq!(tables, ["ha", "saa", "lqg", "pwm", "open_loop", "external"]);
    }
}
