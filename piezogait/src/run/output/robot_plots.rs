//! Plots of a robot run, written next to its `summary.json`: the body's path seen from above,
//! to scale, with its start, end and where each disturbance landed (`trajectory.png/.svg`),
//! every joint controller's error per step with the tolerances (`joint-errors`), and the
//! cumulative electrical energy per leg (`power-per-leg`). Disturbance times are in the titles.

use std::path::Path;

use anyhow::{Context, Result};

use crate::csv_columns::{Header, numbers};
use crate::plot::lines::{LineChart, Series};
use crate::run::output::reconverge::Records;

/// Writes the three plots into `dir` (a robot run's directory, `body.csv` in it);
/// `tolerances` (label, rad) are drawn on the joint errors.
pub fn write(
    dir: &Path,
    summary: &serde_json::Value,
    records: &Records,
    tolerances: Vec<(String, f64)>,
) -> Result<()> {
    let times: Vec<(String, f64)> = summary["robot"]["disturbances"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|d| Some((d["kind"].as_str()?.to_owned(), d["t_s"].as_f64()?)))
        .collect();
    let events: Vec<String> = summary["robot"]["disturbances"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|d| format!("{} at {} s", d["kind"].as_str().unwrap_or("?"), d["t_s"]))
        .collect();
    let note = if events.is_empty() {
        String::new()
    } else {
        format!(" ({})", events.join(", "))
    };
    trajectory(dir, &note, &times)?;
    joint_errors(dir, records, &note, tolerances)?;
    power_per_leg(dir, summary, &note)
}

fn trajectory(dir: &Path, note: &str, times: &[(String, f64)]) -> Result<()> {
    let text = std::fs::read_to_string(dir.join("body.csv")).context("body.csv")?;
    let cols = Header::of(&text).require_all("body.csv", ["time_s", "x_m", "z_m"])?;
    // (t s, x mm, z mm) of every rendezvous.
    let mut rows: Vec<(f64, f64, f64)> = Vec::new();
    for (n, l) in text.lines().enumerate().skip(1) {
        let [t, x, z] = numbers(l, cols).with_context(|| format!("body.csv line {}", n + 1))?;
        rows.push((t, x * 1e3, z * 1e3));
    }
    let at = |t: f64| {
        rows.iter()
            .find(|r| r.0 >= t)
            .or(rows.last())
            .map(|r| (r.1, r.2))
    };
    let mut series = vec![Series::line(
        "body centre",
        rows.iter().map(|r| (r.1, r.2)).collect(),
    )];
    if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
        series.push(Series::markers("start", vec![(first.1, first.2)]));
        series.push(Series::markers(
            format!("end ({:.2} s)", last.0),
            vec![(last.1, last.2)],
        ));
    }
    for (kind, t) in times {
        if let Some(p) = at(*t) {
            series.push(Series::markers(format!("{kind} at {t} s"), vec![p]));
        }
    }
    let chart = LineChart::new(
        format!("body path seen from above, to scale{note}"),
        "x (mm, forward)",
        "z (mm, sideways)",
        series,
    );
    crate::plot::write(&chart.to_scale(), dir, "trajectory")
}

fn joint_errors(
    dir: &Path,
    rec: &Records,
    note: &str,
    tolerances: Vec<(String, f64)>,
) -> Result<()> {
    let series: Vec<Series> = rec
        .iter()
        .map(|(&(leg, joint), rows)| {
            Series::markers(
                format!("leg {leg} {}", if joint == 0 { "lift" } else { "swing" }),
                rows.iter()
                    .filter(|r| r.error.is_finite() && r.error > 0.0)
                    .map(|r| (r.iteration as f64, r.error))
                    .collect(),
            )
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    if series.is_empty() {
        return Ok(()); // open loop: nothing measured
    }
    let chart = LineChart::new(
        format!("measured joint error per step{note}"),
        "step (iteration)",
        "rad (log)",
        series,
    );
    crate::plot::write(&chart.log_y().with_hlines(tolerances), dir, "joint-errors")
}

fn power_per_leg(dir: &Path, _summary: &serde_json::Value, note: &str) -> Result<()> {
    let series: Vec<Series> = crate::run::output::summary::energy_series(dir)?
        .into_iter()
        .map(|(leg, points)| Series::line(format!("leg {leg}"), points))
        .collect();
    let chart = LineChart::new(
        format!("electrical energy per leg{note}"),
        "simulated time (s)",
        "µJ",
        series,
    );
    crate::plot::write(&chart, dir, "power-per-leg")
}
