//! `piezogait analyze rate`: Chapter 4's convergence-rate estimate next to what the
//! controller does, on one plot (Figs 4.1, 4.8): the predicted error bound per iteration
//! ((4.8)–(4.20) for HA, (4.22)–(4.27) for SAA), the error measured by the analysis crate's
//! in-process driver, and the same error measured from real co-simulation runs of the
//! shipped scenario on the nominal plant with sensing always on (the estimators assume
//! every iteration adapts).
//!
//! HA: one noise-free co-simulation of `ha-macro`; its error column is the controller's
//! max(|y_p − r|, |y_s − y_p|, |y_d − r|). SAA: `--runs` seeded co-simulations of `saa-mems`;
//! the error is |y(t_f) − r| of the noise-free truth probe, averaged over runs.

/// Prints a line; a closed stdout (`| head`) is not an error worth a panic.
macro_rules! out {
    ($($t:tt)*) => {
        crate::analyze::args::say(&format!("{}\n", format_args!($($t)*)))
    };
}

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use crate::analyze::energy::Planned;
use crate::plot::lines::{Chart, Series, write_pair};

#[derive(Debug, Args)]
#[command(
    after_help = "Writes rate.json (per iteration k: predicted bound, measured \
in-process, measured by co-simulation) and rate.png/.svg (log scale). Where the bound does not \
hold, the JSON says so (`bound_holds`) — see analysis/src/rate_ha.rs and rate_saa.rs for why.\n\n\
Examples:\n  piezogait analyze rate --controller ha --iterations 20\n  piezogait analyze rate \
--controller saa --runs 40 --iterations 60 --set controller.saa.variant=plain"
)]
pub struct RateArgs {
    /// Which estimator: HA on macro-testbed (ha-macro) or SAA on mems-leg (saa-mems).
    #[arg(long, value_enum, default_value = "ha")]
    controller: Planned,
    /// Iterations to predict and measure.
    #[arg(long, default_value_t = 30)]
    iterations: u32,
    /// SAA: seeded runs to average (the acceptance uses 40).
    #[arg(long, default_value_t = 40)]
    runs: u32,
    /// Use (4.14) as printed (keeps the factor t_n) instead of the consistent reading.
    #[arg(long)]
    as_printed: bool,
    /// Scenario overrides applied to the controller of both the estimate and the runs.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Output directory (default out/analyze-rate-<controller>).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Clone, Serialize)]
struct Point {
    k: u64,
    predicted: Option<f64>,
    measured_in_process: f64,
    measured_cosim: f64,
}

pub fn run(a: &RateArgs) -> Result<()> {
    if a.iterations < 1 || a.iterations > 5000 {
        bail!("--iterations {}: allowed 1..=5000", a.iterations);
    }
    if a.runs < 1 || a.runs > 1000 {
        bail!("--runs {}: allowed 1..=1000", a.runs);
    }
    let (name, kind) = match a.controller {
        Planned::Ha => ("ha-macro", "ha"),
        Planned::Saa => ("saa-mems", "saa"),
    };
    let mut sets = a.sets.clone();
    sets.extend([
        "plant.uncertainty=\"none\"".to_owned(),
        format!("plant.iterations={}", a.iterations),
        format!("controller.{kind}.sensing_off.hold_iterations=0"),
    ]);
    let s = crate::run::shipped::load(name, &sets)?;
    let preset = s.plant.preset()?;
    let reading = if a.as_printed {
        analysis::rate::Reading::AsPrinted
    } else {
        analysis::rate::Reading::Consistent
    };
    let bar = crate::progress::bar(u64::from(a.runs), "co-simulations");
    let (predicted, in_process, cosim, extra) = match a.controller {
        Planned::Ha => {
            let mut cfg = analysis::rate_ha::HaRateConfig::new(s.controller.ha.clone());
            cfg.iterations = a.iterations;
            cfg.reading = reading;
            let c = analysis::rate_ha::compare_ha(&preset, &cfg)?;
            let cosim = ha_cosim(&s)?;
            let pred = c.error.iter().map(|p| p.predicted).collect::<Vec<_>>();
            let extra = serde_json::json!({
                "f": c.estimate.f, "gamma": c.estimate.gamma, "tau_star_s": c.estimate.tau_star_s,
                "spectral_radius_fg": c.estimate.spectral_radius_fg,
                "spectral_radius_map": c.estimate.spectral_radius_map,
            });
            (pred, c.measured.error, cosim, extra)
        }
        Planned::Saa => {
            let mut cfg = analysis::rate_saa::SaaRateConfig::new(s.controller.saa.clone());
            cfg.iterations = a.iterations;
            cfg.runs = a.runs;
            cfg.first_seed = 1; // the co-simulations' seeds 1..=runs
            cfg.reading = reading;
            cfg.noise_std = s.plant.noise_sigma;
            let c = analysis::rate_saa::compare_saa(&preset, &cfg)?;
            let cosim = saa_cosim(&s, a.runs, &bar)?;
            let pred = c.error.iter().map(|p| p.predicted).collect::<Vec<_>>();
            let extra = serde_json::json!({
                "f": c.estimate.f, "a": c.estimate.a, "switch_count": c.estimate.switch_count,
                "violating_fraction": c.violating_fraction,
                "standard_error": c.measured.standard_error,
            });
            (pred, c.measured.mean_error, cosim, extra)
        }
    };
    bar.finish_and_clear();
    let points: Vec<Point> = (0..a.iterations as usize)
        .map(|i| Point {
            k: i as u64 + 1,
            predicted: predicted.get(i).copied().filter(|v| v.is_finite()),
            measured_in_process: in_process.get(i).copied().unwrap_or(f64::NAN),
            measured_cosim: cosim.get(i).copied().unwrap_or(f64::NAN),
        })
        .collect();
    let holds = points
        .iter()
        .all(|p| p.predicted.is_none_or(|b| p.measured_cosim <= b));
    let first = |f: &dyn Fn(&Point) -> Option<f64>| {
        points
            .iter()
            .find(|p| f(p).is_some_and(|v| v <= 0.01))
            .map(|p| p.k)
    };
    let report = serde_json::json!({
        "controller": a.controller,
        "scenario": name,
        "reading": reading,
        "runs": if a.controller == Planned::Saa { a.runs } else { 1 },
        "bound_holds": holds,
        "first_at_or_below_0_01": {
            "predicted": first(&|p| p.predicted),
            "measured_cosim": first(&|p| Some(p.measured_cosim)),
        },
        "estimate": extra,
        "points": points,
    });
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("analyze-rate-{kind}")));
    write(&out, &report, &points)?;
    out!(
        "{name}: bound {} over {} iterations; first ≤ 0.01: predicted {}, measured {}",
        if holds { "holds" } else { "does NOT hold" },
        a.iterations,
        report["first_at_or_below_0_01"]["predicted"],
        report["first_at_or_below_0_01"]["measured_cosim"]
    );
    out!("wrote {}", out.join("rate.json").display());
    Ok(())
}

fn scratch(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("piezogait-rate-{}-{tag}", std::process::id()))
}

fn cosim(s: &crate::run::scenario::Scenario, dir: &Path) -> Result<()> {
    crate::analyze::cosimulate(s, dir, true).map(|_| ())
}

/// The controller's error per iteration from `iterations.csv` (leg 0, joint 0).
fn ha_cosim(s: &crate::run::scenario::Scenario) -> Result<Vec<f64>> {
    let dir = scratch("ha");
    cosim(s, &dir)?;
    let rec = crate::run::reconverge::read_records(&dir, 1)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(rec
        .get(&(0, 0))
        .map(|rows| rows.iter().map(|r| r.error).collect())
        .unwrap_or_default())
}

/// Mean over `runs` seeds (1..=runs) of |truth(t_f) − r| per iteration.
fn saa_cosim(
    s: &crate::run::scenario::Scenario,
    runs: u32,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<f64>> {
    let r = s.controller.saa.r;
    let mut sum: Vec<f64> = Vec::new();
    for seed in 1..=u64::from(runs) {
        let one = s.with_seed(seed)?;
        let dir = scratch(&format!("saa-{seed}"));
        cosim(&one, &dir)?;
        let text = std::fs::read_to_string(dir.join("truth.csv")).context("truth.csv")?;
        let _ = std::fs::remove_dir_all(&dir);
        for line in text.lines().skip(1) {
            // time_s,leg,iteration,joint,truth
            let f: Vec<&str> = line.split(',').collect();
            let (Some(k), Some(y)) = (f.get(2), f.get(4)) else {
                continue;
            };
            let (k, y): (usize, f64) = (k.parse()?, y.parse()?);
            if sum.len() < k {
                sum.resize(k, 0.0);
            }
            sum[k - 1] += (y - r).abs();
        }
        bar.inc(1);
    }
    Ok(sum.iter().map(|v| v / f64::from(runs)).collect())
}

fn write(out: &Path, report: &serde_json::Value, points: &[Point]) -> Result<()> {
    let mut staged = crate::staging::Staged::new(out)?;
    staged.write("rate.json", &serde_json::to_vec_pretty(report)?)?;
    let k = |f: &dyn Fn(&Point) -> Option<f64>| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter_map(|p| Some((p.k as f64, f(p)?)))
            .collect()
    };
    let series = vec![
        Series {
            label: "predicted bound (Chapter 4)".into(),
            points: k(&|p| p.predicted),
            markers: false,
        },
        Series {
            label: "measured, co-simulation".into(),
            points: k(&|p| Some(p.measured_cosim)),
            markers: false,
        },
        Series {
            label: "measured, in-process driver".into(),
            points: k(&|p| Some(p.measured_in_process)),
            markers: true,
        },
    ];
    let title = format!(
        "{}: error per iteration, predicted vs measured",
        report["scenario"].as_str().unwrap_or("")
    );
    let chart = Chart {
        title: &title,
        x_desc: "iteration k",
        y_desc: "error (log)",
        log_y: true,
    };
    let (png, svg) = (staged.path("rate.png"), staged.path("rate.svg"));
    write_pair(&png, &svg, &chart, &series)?;
    staged.commit()?;
    Ok(())
}
