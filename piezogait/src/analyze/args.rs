//! Flag parsers that name the allowed range, and the model-vs-dissertation table.

use std::fmt::Write as _;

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
    pub fn name(self) -> &'static str {
        match self {
            Preset::MacroTestbed => "macro-testbed",
            Preset::MemsLeg => "mems-leg",
        }
    }

    pub fn joint(self) -> models::joint::JointPreset {
        models::joint::preset(self.name()).expect("built-in preset")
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
        bail!("{flag} {value}: allowed {allowed}");
    }
    Ok(())
}

/// Whether `t` is a whole multiple of `step` (within rounding).
pub fn on_grid(t: f64, step: f64) -> bool {
    let r = t / step;
    (r - r.round()).abs() <= 1e-6
}

/// One line of the model-vs-dissertation table.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub quantity: String,
    /// The model's figure (a number, an interval [lo, hi], or null when it has none).
    pub model: serde_json::Value,
    pub dissertation: serde_json::Value,
    /// More than 5% apart (each end of an interval against the dissertation's value), or the
    /// model has no figure.
    pub differs: bool,
    #[serde(skip)]
    model_text: String,
    #[serde(skip)]
    dissertation_text: String,
}

/// More than 5% apart; a NaN figure counts as apart.
fn apart(m: f64, d: f64) -> bool {
    let close = (m - d).abs() <= 0.05 * d.abs();
    !close
}

impl Comparison {
    pub fn number(
        quantity: &str,
        model: Option<f64>,
        dissertation: f64,
        fmt: fn(f64) -> String,
    ) -> Self {
        Self {
            quantity: quantity.to_owned(),
            model: model.map_or(serde_json::Value::Null, |v| v.into()),
            dissertation: dissertation.into(),
            differs: model.is_none_or(|m| apart(m, dissertation)),
            model_text: model.map_or("none".to_owned(), fmt),
            dissertation_text: fmt(dissertation),
        }
    }

    pub fn interval(
        quantity: &str,
        model: Option<(f64, f64)>,
        dissertation: (f64, f64),
        fmt: fn(f64) -> String,
    ) -> Self {
        let text = |(a, b): (f64, f64)| format!("{} – {}", fmt(a), fmt(b));
        Self {
            quantity: quantity.to_owned(),
            model: model.map_or(serde_json::Value::Null, |(a, b)| serde_json::json!([a, b])),
            dissertation: serde_json::json!([dissertation.0, dissertation.1]),
            differs: model.is_none_or(|(a, b)| {
                apart(a, dissertation.0) || apart(b, dissertation.1) || a >= b
            }),
            model_text: model.map_or("none".to_owned(), |m| {
                if m.0 < m.1 {
                    text(m)
                } else {
                    format!("empty ({})", text(m))
                }
            }),
            dissertation_text: text(dissertation),
        }
    }

    /// A line with a free-text model figure (always marked as differing when `differs`).
    pub fn text(quantity: &str, model: String, dissertation: String, differs: bool) -> Self {
        Self {
            quantity: quantity.to_owned(),
            model: model.clone().into(),
            dissertation: dissertation.clone().into(),
            differs,
            model_text: model,
            dissertation_text: dissertation,
        }
    }
}

/// The side-by-side table, with a closing line listing what differs.
pub fn table(title: &str, rows: &[Comparison]) -> String {
    let w0 = rows
        .iter()
        .map(|r| r.quantity.chars().count())
        .max()
        .unwrap_or(8)
        .max(8);
    let w1 = rows
        .iter()
        .map(|r| r.model_text.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let w2 = rows
        .iter()
        .map(|r| r.dissertation_text.chars().count())
        .max()
        .unwrap_or(12)
        .max(12);
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
    let mut s = format!("{title}\n");
    let _ = writeln!(
        s,
        "  {}  {}  {}",
        pad("quantity", w0),
        pad("model", w1),
        pad("dissertation", w2)
    );
    for r in rows {
        let _ = writeln!(
            s,
            "  {}  {}  {}{}",
            pad(&r.quantity, w0),
            pad(&r.model_text, w1),
            pad(&r.dissertation_text, w2),
            if r.differs { "  differs" } else { "" }
        );
    }
    let differ: Vec<&str> = rows
        .iter()
        .filter(|r| r.differs)
        .map(|r| r.quantity.as_str())
        .collect();
    if differ.is_empty() {
        let _ = writeln!(s, "  model and dissertation agree within 5% on every line");
    } else {
        let _ = writeln!(
            s,
            "  model and dissertation differ (> 5% or no model figure) on: {}",
            differ.join("; ")
        );
    }
    s
}

pub fn f4(v: f64) -> String {
    format!("{v:.4}")
}

pub fn f3(v: f64) -> String {
    format!("{v:.3}")
}

/// Prints to stdout, ignoring write errors: a closed pipe (`| head`) must not lose the results
/// being written to --out.
pub fn say(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
