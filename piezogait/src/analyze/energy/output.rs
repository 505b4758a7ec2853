//! What `analyze energy` prints and writes, from the report's JSON (`energy.json`): the
//! table of settings, the recommendation line, and the two plots.

use anyhow::Result;
use serde_json::Value;

use crate::analyze::args::sayln;
use crate::plot::lines::{LineChart, Series};
use crate::staging::Staging;

/// What [`write`] writes.
pub const FILES: [&str; 5] = [
    "energy.json",
    "energy.png",
    "energy.svg",
    "energy-evolution.png",
    "energy-evolution.svg",
];

/// `energy.json` and the plots into `staging`.
pub fn write(staging: &Staging, report: &Value) -> Result<()> {
    staging.write("energy.json", &serde_json::to_vec_pretty(report)?)?;
    plots(staging, report)
}

fn plots(staging: &Staging, r: &Value) -> Result<()> {
    let settings = r["settings"].as_array().cloned().unwrap_or_default();
    let ha = r["controller"] == "ha";
    let x_desc = if ha {
        "sample rate (Hz)"
    } else {
        "switching instants Q"
    };
    let col = |key: &str| -> Vec<(f64, f64)> {
        settings
            .iter()
            .filter_map(|s| Some((s["value"].as_f64()?, s[key].as_f64()?)))
            .collect()
    };
    let series = vec![
        Series::line(
            "measured energy to converge (µJ)",
            col("mean_energy_to_converge_uj"),
        ),
        Series::markers(
            "predicted (Chapter 4 iterations × energy per iteration)",
            col("predicted_energy_to_converge_uj"),
        ),
        Series::line(
            "measured energy over the horizon (µJ)",
            col("mean_horizon_energy_uj"),
        ),
    ];
    let title = format!("energy to converge vs {x_desc}");
    let chart = LineChart::new(title, x_desc, "µJ (log)", series).log_y();
    crate::plot::write(&chart, staging.dir(), "energy")?;
    let evolution: Vec<Series> = settings
        .iter()
        .map(|s| {
            let curve = s["runs"][0]["energy_through_iteration_uj"].as_array();
            Series::line(
                s["label"].as_str().unwrap_or(""),
                curve
                    .map(|c| {
                        c.iter()
                            .enumerate()
                            .filter_map(|(i, e)| Some(((i + 1) as f64, e.as_f64()?)))
                            .collect()
                    })
                    .unwrap_or_default(),
            )
        })
        .collect();
    let chart = LineChart::new(
        "cumulative energy per iteration (first seed): the slope drops when sensing turns off",
        "iteration",
        "µJ",
        evolution,
    );
    crate::plot::write(&chart, staging.dir(), "energy-evolution")
}

/// The table of settings and the recommendation, on stdout.
pub fn print_table(r: &Value) {
    sayln!(
        "| setting | converged | iterations (measured) | iterations (predicted; as printed) | energy to converge µJ | predicted µJ | horizon µJ | µJ/iteration adapting → replay |"
    );
    sayln!("|---|---|---|---|---|---|---|---|");
    let f = |v: &Value| v.as_f64().map_or("–".into(), |x| format!("{x:.1}"));
    for s in r["settings"].as_array().into_iter().flatten() {
        sayln!(
            "| {} | {:.0}% | {} | {} | {} | {} | {} | {} → {} |",
            s["label"].as_str().unwrap_or(""),
            s["fraction_converged"].as_f64().unwrap_or(0.0) * 100.0,
            f(&s["mean_iterations_to_converge"]),
            predicted_text(s),
            f(&s["mean_energy_to_converge_uj"]),
            f(&s["predicted_energy_to_converge_uj"]),
            f(&s["mean_horizon_energy_uj"]),
            f(&s["energy_per_adapting_iteration_uj"]),
            f(&s["energy_per_replay_iteration_uj"]),
        );
    }
    let pick = |k: &str| r[k]["label"].as_str().unwrap_or("none").to_owned();
    sayln!(
        "recommended (measured minimum of energy to convergence): {}; over the horizon: {}; Chapter 4's pick: {} (dissertation: {})",
        pick("recommended"),
        pick("recommended_for_horizon"),
        pick("predicted_pick"),
        r["dissertation"].as_str().unwrap_or("")
    );
}

fn predicted_text(s: &Value) -> String {
    let k = |v: &Value| v.as_u64().map_or("never".into(), |k| k.to_string());
    match &s["predicted_iterations_as_printed"] {
        Value::Null => k(&s["predicted_iterations"]),
        p => format!("{}; {}", k(&s["predicted_iterations"]), k(p)),
    }
}
