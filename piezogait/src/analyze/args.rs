//! What the analyses' flags share: the presets and levels they take, parsers that name the
//! allowed range, and printing that survives a closed pipe.

use anyhow::{Result, bail};
use clap::ValueEnum;
use serde::Serialize;

/// The joint presets the analyses run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// The macro-scale testbed, (3.31) with the bounds (3.33); output normalised ("1").
    MacroTestbed,
    /// The MEMS leg joint, (3.58) with Table 3.2's bounds; output in rad.
    MemsLeg,
}

impl Preset {
    /// The preset's name in `models::joint`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::MacroTestbed => "macro-testbed",
            Preset::MemsLeg => "mems-leg",
        }
    }

    /// The preset itself.
    pub fn joint(self) -> models::joint::JointPreset {
        models::joint::preset(self.name()).expect("built-in preset")
    }
}

/// The controller a co-simulation analysis plans or measures for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planned {
    /// HA (§3.3): the ha-macro scenario on the macro-testbed joint.
    Ha,
    /// SAA (§3.4): the saa-mems scenario on the MEMS leg joint.
    Saa,
}

impl Planned {
    /// `ha` or `saa`, as in scenarios and file names.
    pub fn name(self) -> &'static str {
        match self {
            Planned::Ha => "ha",
            Planned::Saa => "saa",
        }
    }
}

/// An input level on [0, τ1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Level {
    Off,
    On,
}

fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| "must be a finite number".to_owned())
}

/// `--jobs`: runs at once, 1..=1024 (0 used to mean 1, silently).
pub fn jobs(s: &str) -> Result<usize, String> {
    (s.trim().parse::<usize>().ok())
        .filter(|n| (1..=1024).contains(n))
        .ok_or_else(|| {
            "allowed: integers 1..=1024 (runs at once; default: the number of cores)".to_owned()
        })
}

/// Seconds, finite and > 0.
pub fn positive_s(s: &str) -> Result<f64, String> {
    number(s)
        .ok()
        .filter(|v| *v > 0.0)
        .ok_or_else(|| "must be a finite number of seconds > 0".to_owned())
}

/// Seconds, finite and ≥ 0.
pub fn non_negative_s(s: &str) -> Result<f64, String> {
    number(s)
        .ok()
        .filter(|v| *v >= 0.0)
        .ok_or_else(|| "must be a finite number of seconds >= 0".to_owned())
}

/// Any finite number (shifts may be negative, references any value).
pub fn finite(s: &str) -> Result<f64, String> {
    number(s)
}

/// A gain: finite and ≥ 0 (s per unit output error).
pub fn gain(s: &str) -> Result<f64, String> {
    number(s)
        .ok()
        .filter(|v| *v >= 0.0)
        .ok_or_else(|| "must be a finite gain >= 0 (s per unit output error)".to_owned())
}

/// Fails with "FLAG VALUE: allowed ALLOWED" unless `ok`.
pub fn require(ok: bool, flag: &str, value: impl std::fmt::Display, allowed: &str) -> Result<()> {
    if !ok {
        bail!("{flag} {}: allowed {allowed}", shown(&value.to_string()));
    }
    Ok(())
}

/// A number as typed back to the user: `f64`'s Display spells 1e300 with 300 digits and
/// 1e-12 with twelve zeros; such a number is shown in its shortest form instead (`{:?}`).
fn shown(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(v) if format!("{v:?}").len() + 4 < text.len() => format!("{v:?}"),
        _ => text.to_owned(),
    }
}

/// Whether `t` is a whole multiple of `step` (within rounding).
pub fn on_grid(t: f64, step: f64) -> bool {
    let r = t / step;
    (r - r.round()).abs() <= 1e-6
}

/// Prints to stdout, ignoring write errors (see [`crate::say`]).
pub use crate::say::say;
pub(crate) use crate::say::sayln;
