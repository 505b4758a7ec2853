//! `kind = "external"`: a controller program of the user's, started by the launcher as the
//! leg's controller process. It is described here like every kind but never built here.

use serde::{Deserialize, Serialize};

use crate::api::JointController;
use crate::fields::ConfigError;
use crate::kind::{ControllerParams, KindDef, KindTable};
use crate::lqg::NominalModel;

/// `[controller.external]`: a controller program of the user's, started by the launcher in
/// place of `piezogait-controller` for the legs whose joints select it. It speaks the
/// controller protocol itself (`controller_proc::external` for Rust, `python/piezogait` for
/// Python).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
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

/// `[controller.external]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "external",
    rows: crate::keys::EXTERNAL,
    note: "kind = \"external\": a program of yours",
    children: &[],
};

/// The kind `external`.
pub const KIND: KindDef = KindDef {
    name: "external",
    tables: &[&TABLE],
};

impl ControllerParams for ExternalParams {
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
    fn built_here(&self) -> bool {
        false
    }
    /// Its instants are the program's: the plant checks every program it is sent; its
    /// target is the program's business (the scenario's params may hold anything).
    fn build(
        &self,
        _: Option<&NominalModel>,
        _: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        Err(ConfigError::OutOfRange {
            field: "controller.kind".into(),
            value: "\"external\"".into(),
            allowed: "a built-in kind here: an external controller runs in its own process, \
                      the program of controller.external.command"
                .into(),
        })
    }
}
