//! The model-vs-dissertation table every offline analysis prints: one line per quantity,
//! marked where the two are more than 5 % apart.

use std::fmt::Write as _;

use serde::Serialize;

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
    /// A line comparing one number.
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

    /// A line comparing an interval, end by end (an empty model interval differs).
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
    // A column is as wide as its widest cell, and at least as wide as its heading.
    let width = |cell: fn(&Comparison) -> &str, heading: &str| {
        let w = rows.iter().map(|r| cell(r).chars().count()).max();
        w.unwrap_or(0).max(heading.chars().count())
    };
    let w0 = width(|r| &r.quantity, "quantity");
    let w1 = width(|r| &r.model_text, "model");
    let w2 = width(|r| &r.dissertation_text, "dissertation");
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

/// Four decimals.
pub fn f4(v: f64) -> String {
    format!("{v:.4}")
}

/// Three decimals.
pub fn f3(v: f64) -> String {
    format!("{v:.3}")
}
