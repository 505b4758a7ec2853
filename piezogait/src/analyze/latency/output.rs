//! What `analyze latency` writes and prints: `latency.json` (the whole report), `latency.csv`
//! (one row per line, latency and seed: one value per cell, for pandas), the two-panel plot
//! and the budget table.

use std::fmt::Write as _;

use anyhow::Result;
use ipc_types::columns::OutputUnit;
use plotters::prelude::*;

use crate::analyze::latency::verdict::{Budget, Measure, TOLERATED_RATIO};
use crate::analyze::latency::{LatencyReport, LineReport};
use crate::plot::lines::{LineChart, Series};
use crate::plot::{Area, Figure};
use crate::say::sayln;
use crate::staging::Staging;

/// What [`write`] writes.
pub const FILES: [&str; 4] = ["latency.json", "latency.csv", "latency.png", "latency.svg"];

/// `latency.json`, `latency.csv` and `latency.{png,svg}` into `staging`.
pub fn write(staging: &Staging, r: &LatencyReport) -> Result<()> {
    staging.write("latency.json", &serde_json::to_vec_pretty(r)?)?;
    staging.write("latency.csv", csv(r).as_bytes())?;
    crate::plot::write(&Panels(charts(r)), staging.dir(), "latency")
}

/// The CSV header: every column is one number (or an empty cell for none). The lines mix
/// output units (`ha-macro`'s normalised output, the mems-leg's rad), so each error has a
/// column per unit and a row fills the one of its line's `output_unit`.
pub const CSV_HEADER: &str = "controller,scenario,measure,latency_s,seed,iterations_to_converge,\
rms_error_rad,rms_error_1,energy_to_converge_uj,final_error_rad,final_error_1,speed_mm_s,\
compute_p999_ns,compute_max_ns,round_trip_p999_ns,trajectory_hash";

/// One row per line, latency and seed.
pub fn csv(r: &LatencyReport) -> String {
    fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
        v.map_or(String::new(), |v| v.to_string())
    }
    let mut out = format!("{CSV_HEADER}\n");
    for l in &r.lines {
        let measure = match l.measure {
            Measure::Iterations => "iterations",
            Measure::RmsError => "rms-error",
        };
        // The error in the column of the line's unit, the other column empty.
        let in_unit = |v: Option<f64>| match l.output_unit {
            OutputUnit::Rad => format!("{},", opt(v)),
            OutputUnit::Normalised => format!(",{}", opt(v)),
        };
        for (c, runs) in l.cells.iter().zip(&l.runs) {
            for s in runs {
                let _ = writeln!(
                    out,
                    "{},{},{measure},{:e},{},{},{},{},{},{},{},{},{},{}",
                    l.label,
                    l.scenario,
                    c.latency_s,
                    s.seed,
                    opt(s.iterations_to_converge),
                    in_unit(s.rms_error),
                    opt(s.energy_to_converge_uj),
                    in_unit(s.final_error),
                    opt(s.speed_mm_s),
                    opt(s.compute_p999_ns),
                    opt(s.compute_max_ns),
                    opt(s.round_trip_p999_ns),
                    s.trajectory_hash
                );
            }
        }
    }
    out
}

/// The plot's x: latency in units of each line's slack, so that an iterative controller's
/// rest between steps (hundreds of ms) and a feedback's sample period (1 ms) share an axis.
fn charts(r: &LatencyReport) -> [LineChart; 2] {
    let x = "latency / slack (HA, SAA: the rest between last sample and next step; LQG, PWM: \
             the sample period)";
    let effort = |l: &LineReport| -> Vec<(f64, f64)> {
        let base = l.cells.first().and_then(|c| c.effort(l.measure));
        (l.cells.iter())
            .filter_map(|c| Some((c.latency_s / l.slack_s, c.effort(l.measure)? / base?)))
            .collect()
    };
    let name = |l: &LineReport| {
        let what = match l.measure {
            Measure::Iterations => "iterations",
            Measure::RmsError => "RMS error",
        };
        format!("{} ({what}; slack {})", l.label, secs(l.slack_s))
    };
    let mut first: Vec<Series> = r
        .lines
        .iter()
        .map(|l| Series::line(name(l), effort(l)))
        .collect();
    let span = (r
        .lines
        .iter()
        .flat_map(|l| l.cells.iter().map(|c| c.latency_s / l.slack_s)))
    .fold(0.0, f64::max);
    first.push(Series::line(
        format!("tolerated: ≤ {TOLERATED_RATIO} × zero latency"),
        vec![(0.0, TOLERATED_RATIO), (span, TOLERATED_RATIO)],
    ));
    let energy: Vec<Series> = (r.lines.iter())
        .map(|l| {
            let pts = (l.cells.iter())
                .filter_map(|c| Some((c.latency_s / l.slack_s, c.mean_energy_to_converge_uj?)))
                .collect();
            Series::line(l.label.clone(), pts)
        })
        .collect();
    [
        LineChart::new(
            "convergence effort vs latency, relative to zero latency (a line ends: no convergence)",
            x,
            "× zero-latency effort (log)",
            first,
        )
        .log_y(),
        LineChart::new("energy to converge vs latency", x, "µJ (log)", energy).log_y(),
    ]
}

/// Two charts, one above the other.
struct Panels([LineChart; 2]);

impl Figure for Panels {
    fn size(&self) -> (u32, u32) {
        (960, 1120)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((2, 1));
        for (chart, area) in self.0.iter().zip(&areas) {
            chart.draw(area)?;
        }
        Ok(())
    }
}

fn us(ns: Option<u64>) -> String {
    ns.map_or("–".into(), |n| format!("{:.1} µs", n as f64 * 1e-3))
}

/// The tolerated latency as printed: `[L, next)` or `≥ L` when the grid never failed.
pub fn tolerated_text(b: &Budget) -> String {
    let t = b.tolerated;
    match (t.latency_s, t.first_failing_s) {
        (None, _) => {
            "none (at zero latency no seed converged, or none ended within the tolerance)".into()
        }
        (Some(l), Some(f)) => format!("{} (fails at {})", secs(l), secs(f)),
        (Some(l), None) => format!("≥ {} (the whole grid)", secs(l)),
    }
}

fn secs(s: f64) -> String {
    if s == 0.0 {
        "0".into()
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{:.1} µs", s * 1e6)
    }
}

/// The cells and the budget table, on stdout.
pub fn print_table(r: &LatencyReport) {
    for l in &r.lines {
        sayln!("{} ({}):", l.label, l.scenario);
        let within = l
            .tolerance
            .map_or("ended within tolerance".to_owned(), |t| {
                format!("ended within {t}")
            });
        sayln!(
            "| latency | converged | iterations | RMS error | energy µJ | final error | {within} | speed mm/s |"
        );
        sayln!("|---|---|---|---|---|---|---|---|");
        let f = |v: Option<f64>, p: usize| v.map_or("–".into(), |x| format!("{x:.p$}"));
        for c in &l.cells {
            sayln!(
                "| {} | {:.0} % | {} | {} | {} | {} | {} | {} |",
                secs(c.latency_s),
                100.0 * c.fraction_converged,
                f(c.mean_iterations_to_converge, 1),
                f(c.mean_rms_error, 4),
                f(c.mean_energy_to_converge_uj, 1),
                f(c.mean_final_error, 4),
                c.fraction_within_tolerance
                    .map_or("–".into(), |w| format!("{:.0} %", 100.0 * w)),
                f(c.mean_speed_mm_s, 2)
            );
        }
        if !l.effort_non_decreasing {
            sayln!("(effort decreases somewhere along this grid: see latency.csv)");
        }
    }
    sayln!("| controller | compute p99.9 | round trip p99.9 | tolerated latency | fits? |");
    sayln!("|---|---|---|---|---|");
    for l in &r.lines {
        let b = &l.budget;
        let fits = match b.fits {
            Some(true) => "yes",
            Some(false) => "no",
            None => "–",
        };
        sayln!(
            "| {} | {} | {} | {} | {fits} |",
            b.line,
            us(b.compute_p999_ns),
            us(b.round_trip_p999_ns),
            tolerated_text(b)
        );
    }
}
