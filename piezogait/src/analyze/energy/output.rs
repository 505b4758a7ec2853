//! What `analyze energy` prints and writes, from the report's JSON (`energy.json`): the
//! table of settings, the recommendation line, and the two plots.

use anyhow::Result;
use serde_json::Value;

use crate::analyze::args::sayln;
use crate::plot::lines::{LineChart, Series};
use crate::staging::Staging;

/// What [`write()`] writes.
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
    crate::plot::write(&energy_chart(r), staging.dir(), "energy")?;
    crate::plot::write(&evolution_chart(r), staging.dir(), "energy-evolution")
}

/// Per setting, (value, `key`) where `key` is a number.
fn column(settings: &[Value], key: &str) -> Vec<(f64, f64)> {
    settings
        .iter()
        .filter_map(|s| Some((s["value"].as_f64()?, s[key].as_f64()?)))
        .collect()
}

/// The values of the settings where `missing` holds.
fn where_missing(settings: &[Value], missing: impl Fn(&Value) -> bool) -> Vec<f64> {
    settings
        .iter()
        .filter(|s| missing(s))
        .filter_map(|s| s["value"].as_f64())
        .collect()
}

/// `energy.png`: energy to converge per setting, measured and predicted, and over the
/// horizon. A setting with no figure is not left out silently: a prediction of "never"
/// (Chapter 4's estimate does not reach the tolerance; SAA's Q = 1 with the shipped
/// gains) and a setting where not every seed converged get a marker on the top edge.
pub fn energy_chart(r: &Value) -> LineChart {
    let settings = r["settings"].as_array().cloned().unwrap_or_default();
    let ha = r["controller"] == "ha";
    let x_desc = if ha {
        "sample rate (Hz)"
    } else {
        "switching instants Q"
    };
    // The iterations the energy prediction multiplies (see settings::Predictor::settings).
    let used = if ha {
        "predicted_iterations_as_printed"
    } else {
        "predicted_iterations"
    };
    let never = where_missing(&settings, |s| {
        s["predicted_energy_to_converge_uj"].is_null() && s[used].is_null()
    });
    let unconverged = where_missing(&settings, |s| s["mean_energy_to_converge_uj"].is_null());
    let series = vec![
        Series::line(
            "measured energy to converge (µJ)",
            column(&settings, "mean_energy_to_converge_uj"),
        ),
        Series::markers(
            "predicted (Chapter 4 iterations × energy per iteration)",
            column(&settings, "predicted_energy_to_converge_uj"),
        ),
        Series::line(
            "measured energy over the horizon (µJ)",
            column(&settings, "mean_horizon_energy_uj"),
        ),
        Series::at_top(
            "predicted: never (the estimate does not reach the tolerance)",
            never,
        )
        .colored_as(1),
        Series::at_top("measured: not every seed converged", unconverged).colored_as(0),
    ];
    let title = format!("energy to converge vs {x_desc}");
    LineChart::new(title, x_desc, "energy (µJ)", series).log_y()
}

/// `energy-evolution.png`: cumulative energy per iteration of each setting's first seed.
/// Settings with the same switch count give the same curve until their convergence
/// differs, so every line has its own dash pattern and markers ([`LineChart::distinct`]).
pub fn evolution_chart(r: &Value) -> LineChart {
    let settings = r["settings"].as_array().cloned().unwrap_or_default();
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
    LineChart::new(
        "cumulative energy per iteration, first seed (the slope drops when sensing stops)",
        "iteration",
        "energy (µJ)",
        evolution,
    )
    .distinct()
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

#[cfg(test)]
mod tests {
    use serde_json::json;

    use plotters::style::RGBColor;

    use super::*;
    use crate::plot::Figure;
    use crate::plot::lines::{LEGEND_W, Mark};

    /// A report of SAA settings `(Q, predicted µJ)` whose first seeds all spend `curve`.
    fn report(settings: &[(f64, Option<f64>)], curve: &[f64]) -> Value {
        let s: Vec<Value> = settings
            .iter()
            .map(|&(q, p)| {
                json!({
                    "value": q, "label": format!("Q = {q}"),
                    "mean_energy_to_converge_uj": 30.0 + q, "mean_horizon_energy_uj": 95.0 + q,
                    "predicted_energy_to_converge_uj": p,
                    "predicted_iterations": p.map(|_| 20),
                    "runs": [{"energy_through_iteration_uj": curve}],
                })
            })
            .collect();
        json!({"controller": "saa", "settings": s})
    }

    /// Issue 17: Q = 1's prediction was missing from energy.png: Chapter 4's estimate
    /// never reaches the tolerance for it (null in energy.json), and null points were left
    /// out without a trace. It is now a marker on the top edge.
    #[test]
    fn a_never_prediction_is_drawn_at_the_top() {
        let chart = energy_chart(&report(&[(1.0, None), (2.0, Some(256.0))], &[1.0]));
        let never: Vec<&Series> = chart
            .series
            .iter()
            .filter(|s| s.mark == Mark::AtTop && s.label.starts_with("predicted"))
            .collect();
        assert_eq!(never.len(), 1);
        let drawn = chart.drawn(never[0]);
        assert_eq!(drawn.iter().map(|p| p.0).collect::<Vec<_>>(), [1.0]);
        assert!(drawn.iter().all(|p| p.0.is_finite()));
        // It shares the prediction's colour and draws.
        assert_eq!(chart.style(3).0, chart.style(1).0);
        crate::plot::bitmap(&chart);
    }

    /// Issue 17: settings with the same switch count give the same cumulative-energy curve,
    /// and the later line hid the earlier completely. Both must leave pixels of their own
    /// colour in the plot.
    #[test]
    fn coincident_evolution_lines_both_show() {
        let curve: Vec<f64> = (1..=100).map(|k| 3.9 * f64::from(k)).collect();
        let chart = evolution_chart(&report(&[(1.0, None), (2.0, None)], &curve));
        let buf = crate::plot::bitmap(&chart);
        let (w, _) = chart.size();
        let plot_w = (w - LEGEND_W) as usize;
        let count = |c: RGBColor| {
            buf.chunks(3)
                .enumerate()
                .filter(|(i, p)| (i % w as usize) < plot_w && p[..] == [c.0, c.1, c.2])
                .count()
        };
        for i in 0..2 {
            let n = count(chart.style(i).0);
            assert!(n > 150, "line {i} shows {n} pixels of its colour");
        }
    }
}
