//! The scenarios shipped in `scenarios/`, compiled in so `piezogait run NAME` works from any
//! directory.

use std::path::Path;

use anyhow::{Result, bail};

use crate::run::scenario::Scenario;

macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!("../../../scenarios/", $name, ".toml")))),*]
    };
}

/// (name, TOML text) of every shipped scenario.
pub const ALL: &[(&str, &str)] = shipped![
    "saa-mems",
    "ha-macro",
    "lqg-macro",
    "pwm-macro",
    "lqg-mems",
    "pwm-mems",
    "lqg-macro-paper",
    "lqg-mems-paper",
    "open-loop-mems",
    "hexapod-tripod-flat",
    "hexapod-tripod-open-loop",
    "hexapod-ha",
    "hexapod-disturbances",
    "hexapod-rough",
    "external-rust-mems",
    "external-rust-hexapod",
];

/// Loads a scenario file, or a shipped scenario by name.
pub fn load(name_or_path: &str, sets: &[String]) -> Result<Scenario> {
    let path = Path::new(name_or_path);
    if path.exists() {
        return Ok(Scenario::load(path, sets)?);
    }
    if let Some((name, text)) = ALL.iter().find(|(n, _)| *n == name_or_path) {
        return Ok(Scenario::from_str(text, name, name, sets)?);
    }
    let names: Vec<&str> = ALL.iter().map(|(n, _)| *n).collect();
    bail!(
        "no scenario file {name_or_path:?} and no shipped scenario of that name; shipped: {}",
        names.join(", ")
    )
}
