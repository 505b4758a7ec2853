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
//!
//! ```no_run
//! use piezogait::analyze::args::Planned;
//! use piezogait::analyze::rate::{RateArgs, analyze};
//!
//! let r = analyze(&RateArgs { iterations: 10, ..RateArgs::new(Planned::Ha) })?;
//! println!("bound holds: {}", r.bound_holds());
//! for p in &r.points {
//!     println!("k {}: predicted {:?}, measured {}", p.k, p.predicted, p.measured_cosim);
//! }
//! # Ok::<(), anyhow::Error>(())
//! ```

use std::path::{Path, PathBuf};

use analysis::rate::Reading;
use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::ProgressBar;
use serde::Serialize;
use serde_json::json;

use crate::analyze::args::{Planned, sayln};
use crate::plot::lines::{LineChart, Series};
use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;
use crate::run::output::reconverge::read_records;
use crate::run::scenario::Scenario;
use crate::staging::{Staging, scratch_dir};

/// The flags of `piezogait analyze rate`.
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
    pub controller: Planned,
    /// Iterations to predict and measure.
    #[arg(long, default_value_t = 30)]
    pub iterations: u32,
    /// SAA: seeded runs to average (more runs, a smoother measured mean).
    #[arg(long, default_value_t = 40)]
    pub runs: u32,
    /// Use (4.14) as printed (keeps the factor t_n) instead of the consistent reading.
    #[arg(long)]
    pub as_printed: bool,
    /// Scenario overrides applied to the controller of both the estimate and the runs.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output directory (default out/analyze-rate-<controller>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl RateArgs {
    /// The estimate for `controller` with the command line's defaults.
    pub fn new(controller: Planned) -> Self {
        Self {
            controller,
            iterations: 30,
            runs: 40,
            as_printed: false,
            sets: Vec::new(),
            out: None,
        }
    }
}

/// One iteration: the estimate and the two measurements.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub k: u64,
    /// Chapter 4's bound (None where it is not finite).
    pub predicted: Option<f64>,
    /// The analysis crate's in-process driver.
    pub measured_in_process: f64,
    /// The co-simulations (SAA: mean over the runs).
    pub measured_cosim: f64,
}

/// The estimate against the measurements, per iteration (`rate.json`).
#[derive(Debug, Clone)]
pub struct RateReport {
    pub controller: Planned,
    /// `ha-macro` or `saa-mems`.
    pub scenario: &'static str,
    pub reading: Reading,
    /// Co-simulations averaged (1 for HA).
    pub runs: u32,
    /// The estimator's figures (F, Γ or a, spectral radii, ...).
    pub estimate: serde_json::Value,
    pub points: Vec<Point>,
}

/// The predicted and measured errors per iteration, from one controller's estimator.
struct Errors {
    predicted: Vec<f64>,
    in_process: Vec<f64>,
    cosim: Vec<f64>,
    estimate: serde_json::Value,
}

/// Validates the flags, predicts, and measures in process and by co-simulation.
pub fn analyze(a: &RateArgs) -> Result<RateReport> {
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
    crate::run::scenario::overrides::refuse_owned(
        "analyze rate",
        &a.sets,
        &[
            ("plant.uncertainty", "\"none\": the nominal plant"),
            ("plant.iterations", "--iterations"),
            (
                &format!("controller.{kind}.sensing_off.hold_iterations"),
                "0: sensing always on",
            ),
        ],
    )?;
    let mut sets = a.sets.clone();
    sets.extend([
        "plant.uncertainty=\"none\"".to_owned(),
        format!("plant.iterations={}", a.iterations),
        format!("controller.{kind}.sensing_off.hold_iterations=0"),
    ]);
    let s = crate::run::scenario::load(name, &sets)?;
    let reading = if a.as_printed {
        Reading::AsPrinted
    } else {
        Reading::Consistent
    };
    let bar = crate::progress::bar(u64::from(a.runs), "co-simulations");
    let e = match a.controller {
        Planned::Ha => ha_errors(a, &s, reading)?,
        Planned::Saa => saa_errors(a, &s, reading, &bar)?,
    };
    bar.finish_and_clear();
    let points: Vec<Point> = (0..a.iterations as usize)
        .map(|i| Point {
            k: i as u64 + 1,
            predicted: e.predicted.get(i).copied().filter(|v| v.is_finite()),
            measured_in_process: e.in_process.get(i).copied().unwrap_or(f64::NAN),
            measured_cosim: e.cosim.get(i).copied().unwrap_or(f64::NAN),
        })
        .collect();
    Ok(RateReport {
        controller: a.controller,
        scenario: name,
        reading,
        runs: if a.controller == Planned::Saa {
            a.runs
        } else {
            1
        },
        estimate: e.estimate,
        points,
    })
}

fn ha_errors(a: &RateArgs, s: &Scenario, reading: Reading) -> Result<Errors> {
    let mut cfg = analysis::rate_ha::HaRateConfig::new(s.controller.ha.clone());
    cfg.iterations = a.iterations;
    cfg.reading = reading;
    let c = analysis::rate_ha::compare_ha(&s.plant.preset()?, &cfg)?;
    let cosim = ha_cosim(s)?;
    Ok(Errors {
        predicted: c.error.iter().map(|p| p.predicted).collect(),
        in_process: c.measured.error,
        cosim,
        estimate: json!({
            "f": c.estimate.f, "gamma": c.estimate.gamma, "tau_star_s": c.estimate.tau_star_s,
            "spectral_radius_fg": c.estimate.spectral_radius_fg,
            "spectral_radius_map": c.estimate.spectral_radius_map,
        }),
    })
}

fn saa_errors(a: &RateArgs, s: &Scenario, reading: Reading, bar: &ProgressBar) -> Result<Errors> {
    let mut cfg = analysis::rate_saa::SaaRateConfig::new(s.controller.saa.clone());
    cfg.iterations = a.iterations;
    cfg.runs = a.runs;
    cfg.first_seed = 1; // the co-simulations' seeds 1..=runs
    cfg.reading = reading;
    cfg.noise_std = s.plant.noise_sigma;
    let c = analysis::rate_saa::compare_saa(&s.plant.preset()?, &cfg)?;
    let cosim = saa_cosim(s, a.runs, bar)?;
    Ok(Errors {
        predicted: c.error.iter().map(|p| p.predicted).collect(),
        in_process: c.measured.mean_error,
        cosim,
        estimate: json!({
            "f": c.estimate.f, "a": c.estimate.a, "switch_count": c.estimate.switch_count,
            "violating_fraction": c.violating_fraction,
            "standard_error": c.measured.standard_error,
        }),
    })
}

impl RateReport {
    /// Whether the measured co-simulation error stays within the bound in every iteration.
    pub fn bound_holds(&self) -> bool {
        self.points
            .iter()
            .all(|p| p.predicted.is_none_or(|b| p.measured_cosim <= b))
    }

    fn first_at_or_below(&self, f: &dyn Fn(&Point) -> Option<f64>) -> Option<u64> {
        self.points
            .iter()
            .find(|p| f(p).is_some_and(|v| v <= 0.01))
            .map(|p| p.k)
    }

    /// `rate.json`.
    pub fn json(&self) -> serde_json::Value {
        json!({
            "controller": self.controller,
            "scenario": self.scenario,
            "reading": self.reading,
            "runs": self.runs,
            "bound_holds": self.bound_holds(),
            "first_at_or_below_0_01": {
                "predicted": self.first_at_or_below(&|p| p.predicted),
                "measured_cosim": self.first_at_or_below(&|p| Some(p.measured_cosim)),
            },
            "estimate": self.estimate,
            "points": self.points,
        })
    }

    /// `rate.json` and `rate.{png,svg}` into `staging`.
    pub fn write(&self, staging: &Staging) -> Result<()> {
        staging.write("rate.json", &serde_json::to_vec_pretty(&self.json())?)?;
        let k = |f: &dyn Fn(&Point) -> Option<f64>| -> Vec<(f64, f64)> {
            self.points
                .iter()
                .filter_map(|p| Some((p.k as f64, f(p)?)))
                .collect()
        };
        let series = vec![
            Series::line("predicted bound (Chapter 4)", k(&|p| p.predicted)),
            Series::line("measured, co-simulation", k(&|p| Some(p.measured_cosim))),
            Series::markers(
                "measured, in-process driver",
                k(&|p| Some(p.measured_in_process)),
            ),
        ];
        let title = format!(
            "{}: error per iteration, predicted vs measured",
            self.scenario
        );
        let chart = LineChart::new(title, "iteration k", "error (log)", series).log_y();
        crate::plot::write(&chart, staging.dir(), "rate")
    }
}

/// `piezogait analyze rate`: the comparison written into `--out` and summarised.
pub fn command(a: &RateArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("analyze-rate-{}", a.controller.name()))
    });
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&out)?;
    staging.refuse_foreign(&["rate.json", "rate.png", "rate.svg"])?;
    let r = analyze(a)?;
    r.write(&staging)?;
    staging.commit()?;
    let report = r.json();
    sayln!(
        "{}: bound {} over {} iterations; first ≤ 0.01: predicted {}, measured {}",
        r.scenario,
        if r.bound_holds() {
            "holds"
        } else {
            "does NOT hold"
        },
        a.iterations,
        shown(&report["first_at_or_below_0_01"]["predicted"]),
        shown(&report["first_at_or_below_0_01"]["measured_cosim"])
    );
    sayln!("wrote {}/: rate.json, rate.png, rate.svg", out.display());
    Ok(())
}

fn cosim(s: &Scenario, dir: &Path) -> Result<()> {
    run(
        s,
        &RunOptions::into_dir(dir.to_path_buf()).with_in_process(true),
    )
    .map(|_| ())
}

/// The controller's error per iteration from `iterations.csv` (leg 0, joint 0).
fn ha_cosim(s: &Scenario) -> Result<Vec<f64>> {
    let dir = scratch_dir("rate-ha");
    cosim(s, &dir)?;
    let rec = read_records(&dir, 1)?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(rec
        .get(&(0, 0))
        .map(|rows| rows.iter().map(|r| r.error).collect())
        .unwrap_or_default())
}

/// Mean over `runs` seeds (1..=runs) of |truth(t_f) − r| per iteration.
fn saa_cosim(s: &Scenario, runs: u32, bar: &ProgressBar) -> Result<Vec<f64>> {
    let r = s.controller.saa.r;
    let mut sum: Vec<f64> = Vec::new();
    for seed in 1..=u64::from(runs) {
        let one = s.with_seed(seed)?;
        let dir = scratch_dir(&format!("rate-saa-{seed}"));
        cosim(&one, &dir)?;
        let text = std::fs::read_to_string(dir.join("truth.csv")).context("truth.csv")?;
        let _ = std::fs::remove_dir_all(&dir);
        let h = crate::csv_columns::Header::of(&text);
        let c_k = h.require("truth.csv", "iteration")?;
        let c_y = h.require_output("truth.csv", "truth_")?;
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (Some(k), Some(y)) = (f.get(c_k), f.get(c_y)) else {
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

/// A JSON figure as printed: `-` for none (`null`, never reached).
fn shown(v: &serde_json::Value) -> String {
    if v.is_null() {
        "-".to_owned()
    } else {
        v.to_string()
    }
}
