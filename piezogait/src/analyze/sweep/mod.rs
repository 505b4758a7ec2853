//! `piezogait sweep`: N seeded co-simulations of one scenario (uncertainty draws and noise
//! change with the seed), `--jobs` at a time, summarised in `sweep.json`.
//!
//! ```no_run
//! use piezogait::analyze::sweep::{SweepArgs, sweep};
//!
//! let args = SweepArgs {
//!     sets: vec!["plant.iterations=50".to_owned()],
//!     in_process: true,
//!     ..SweepArgs::new("saa-mems", 20)
//! };
//! let report = sweep(&args)?;
//! for r in &report.runs {
//!     println!("seed {}: converged after {:?}", r.seed, r.iterations_to_converge);
//! }
//! println!("{}", report.headline());
//! # Ok::<(), anyhow::Error>(())
//! ```

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use crate::run::hosts::RunOptions;
use crate::run::launch::{run, safe_component};
use crate::run::overrides::refuse_owned;
use crate::run::scenario::MAX_SEED;
use crate::run::shipped;
use crate::say::sayln;
use crate::staging::Staging;

/// The flags of `piezogait sweep`.
#[derive(Debug, Args)]
#[command(
    after_help = "Each seed is a full co-simulation (real processes unless --in-process) \
with run.seed = first-seed + i. Per seed it reports iterations_to_converge (the controller's \
own criterion), first_within (first iteration whose error is within --tolerance: the plant's \
noise-free truth probe when the scenario sets plant.truth_probe_s, else the measured error), \
final_error and whether it ended within tolerance.\n\nExample: 100 SAA runs of 300 motions, \
plain SPSA:\n  piezogait sweep saa-mems --seeds 100 --set plant.iterations=300 --set \
controller.saa.variant=plain"
)]
pub struct SweepArgs {
    /// A scenario file or shipped scenario name.
    pub scenario: String,
    /// Number of seeds.
    #[arg(long)]
    pub seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Scenario overrides, as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Error tolerance for first_within and fraction_end_within (output units; default: the
    /// controller's sensing-off tolerance, else 0.01).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Threads instead of processes (same results, less start-up cost).
    #[arg(long)]
    pub in_process: bool,
    /// Output directory for sweep.json (default out/sweep-<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl SweepArgs {
    /// `seeds` seeds of `scenario` (a file or shipped name) from seed 1, the command line's
    /// defaults otherwise.
    pub fn new(scenario: &str, seeds: u64) -> Self {
        Self {
            scenario: scenario.to_owned(),
            seeds,
            first_seed: 1,
            sets: Vec::new(),
            tolerance: None,
            jobs: None,
            in_process: false,
            out: None,
        }
    }
}

/// What `sweep.json` holds: the runs and their aggregate.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    pub scenario: String,
    pub seeds: u64,
    pub first_seed: u64,
    pub overrides: Vec<String>,
    /// The error tolerance used (output units).
    pub tolerance: f64,
    /// `multi-process` or `in-process`.
    pub mode: &'static str,
    /// One per seed and leg, in that order.
    pub runs: Vec<SeedResult>,
    pub aggregate: Aggregate,
}

/// Medians and fractions over the runs; the medians leave out runs that never got there,
/// which the fractions count.
#[derive(Debug, Clone, Serialize)]
pub struct Aggregate {
    /// Median of `iterations_to_converge` over the runs that converged.
    pub median: Option<f64>,
    /// Nearest-rank 90th percentile of the same.
    pub p90: Option<f64>,
    pub fraction_converged: f64,
    pub fraction_end_within: f64,
    pub first_within_median: Option<f64>,
    pub first_within_p90: Option<f64>,
    pub fraction_reached: f64,
    pub measurements_median: Option<f64>,
}

/// One leg of one seed's run.
#[derive(Debug, Clone, Serialize)]
pub struct SeedResult {
    pub seed: u64,
    pub leg: u64,
    pub iterations_to_converge: Option<u64>,
    pub first_within: Option<u64>,
    pub final_error: Option<f64>,
    pub end_within: bool,
    pub measurements_used: u64,
    pub trajectory_hash: String,
}

fn percentile(sorted: &[u64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    // Nearest-rank percentile.
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1] as f64)
}

fn median(sorted: &[u64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2] as f64),
        _ => Some((sorted[n / 2 - 1] + sorted[n / 2]) as f64 / 2.0),
    }
}

/// First iteration whose error is within `tol`, from truth.csv (probe) or iterations.csv.
fn first_within(dir: &Path, leg: u64, r: Option<f64>, tol: f64) -> Option<u64> {
    if let (Ok(text), Some(r)) = (std::fs::read_to_string(dir.join("truth.csv")), r) {
        return text.lines().skip(1).find_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let (lg, it, y) = (
                f[1].parse::<u64>().ok()?,
                f[2].parse::<u64>().ok()?,
                f[4].parse::<f64>().ok()?,
            );
            (lg == leg && (y - r).abs() <= tol).then_some(it)
        });
    }
    let text = std::fs::read_to_string(dir.join("iterations.csv")).ok()?;
    text.lines().skip(1).find_map(|l| {
        let f: Vec<&str> = l.split(',').collect();
        let (lg, it, e) = (
            f[0].parse::<u64>().ok()?,
            f[3].parse::<u64>().ok()?,
            f[5].parse::<f64>().ok()?,
        );
        (lg == leg && e <= tol).then_some(it)
    })
}

/// Runs the sweep (no file written): every seed's result and the aggregate.
pub fn sweep(a: &SweepArgs) -> Result<SweepReport> {
    check(a)?;
    let base = shipped::load(&a.scenario, &a.sets)?;
    let tol = a.tolerance.or(base.tolerance()).unwrap_or(0.01);
    if !(tol.is_finite() && tol > 0.0) {
        bail!("--tolerance {tol}: allowed a finite number > 0");
    }
    let r = base.reference();
    let scratch = crate::staging::scratch_dir("sweep");
    let seeds: Vec<u64> = (0..a.seeds).map(|i| a.first_seed + i).collect();
    let bar = crate::progress::bar(a.seeds, "seeds");
    let outcomes = crate::pool::map(&seeds, crate::pool::jobs(a.jobs), &bar, |&seed| {
        one_seed(a, seed, r, tol, &scratch).map_err(|e| format!("seed {seed}: {e:#}"))
    });
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    let (mut results, mut failures) = (Vec::new(), Vec::new());
    for o in outcomes {
        match o {
            Ok(mut rs) => results.append(&mut rs),
            Err(e) => failures.push(e),
        }
    }
    if !failures.is_empty() {
        bail!(
            "{} of {} runs failed:\n{}",
            failures.len(),
            a.seeds,
            failures.join("\n")
        );
    }
    results.sort_by_key(|r| (r.seed, r.leg));
    Ok(SweepReport {
        scenario: base.name,
        seeds: a.seeds,
        first_seed: a.first_seed,
        overrides: a.sets.clone(),
        tolerance: tol,
        mode: if a.in_process {
            "in-process"
        } else {
            "multi-process"
        },
        aggregate: aggregate(&results),
        runs: results,
    })
}

/// The flags' ranges, checked before anything runs.
fn check(a: &SweepArgs) -> Result<()> {
    if a.seeds == 0 || a.seeds > 100_000 {
        bail!("--seeds {}: allowed 1..=100000", a.seeds);
    }
    // The last seed must be a valid run.seed too.
    if a.first_seed > MAX_SEED - (a.seeds - 1) {
        bail!(
            "--first-seed {}: allowed 0..={} with --seeds {} (run.seed is at most {MAX_SEED})",
            a.first_seed,
            MAX_SEED - (a.seeds - 1),
            a.seeds
        );
    }
    refuse_owned(
        "sweep",
        &a.sets,
        &[("run.seed", "--first-seed + i for i < --seeds")],
    )
}

impl SweepReport {
    /// Writes `out/sweep.json` (through a staging directory: all or nothing); returns its
    /// path.
    pub fn write(&self, out: &Path) -> Result<PathBuf> {
        let staging = Staging::beside(out)?;
        self.write_staged(&staging)?;
        Ok(staging.commit()?.join("sweep.json"))
    }

    fn write_staged(&self, staging: &Staging) -> Result<()> {
        // Through a JSON value, so keys come out sorted as they always have.
        let doc = serde_json::to_value(self)?;
        staging.write("sweep.json", &serde_json::to_vec_pretty(&doc)?)
    }

    /// The one-line summary the command prints.
    pub fn headline(&self) -> String {
        let g = serde_json::to_value(&self.aggregate).unwrap_or_default();
        format!(
            "{} × {} seeds: converged {:.0}%, end within {} {:.0}%; iterations to converge median {} p90 {}; first within median {} p90 {}",
            self.scenario,
            self.seeds,
            self.aggregate.fraction_converged * 100.0,
            self.tolerance,
            self.aggregate.fraction_end_within * 100.0,
            g["median"],
            g["p90"],
            g["first_within_median"],
            g["first_within_p90"]
        )
    }
}

/// `piezogait sweep`: the sweep, written to `sweep.json` and summarised on stdout.
pub fn command(a: &SweepArgs) -> Result<()> {
    check(a)?;
    let out = match &a.out {
        Some(o) => o.clone(),
        None => {
            let name = shipped::load(&a.scenario, &a.sets)?.name;
            PathBuf::from("out").join(format!("sweep-{}", safe_component(&name)))
        }
    };
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&out)?;
    let report = sweep(a)?;
    report.write_staged(&staging)?;
    let dir = staging.commit()?;
    sayln!("{}", report.headline());
    sayln!("wrote {}", dir.join("sweep.json").display());
    Ok(())
}

fn one_seed(
    a: &SweepArgs,
    seed: u64,
    r: Option<f64>,
    tol: f64,
    scratch: &Path,
) -> Result<Vec<SeedResult>> {
    let mut sets = a.sets.clone();
    sets.push(format!("run.seed={seed}"));
    let s = shipped::load(&a.scenario, &sets)?;
    let dir = scratch.join(format!("seed-{seed}"));
    let res = run(
        &s,
        &RunOptions::into_dir(dir.clone()).with_in_process(a.in_process),
    )?;
    let legs = res.summary["legs"].as_array().context("summary has legs")?;
    let out = legs
        .iter()
        .map(|l| {
            let leg = l["leg"].as_u64().unwrap_or(0);
            let final_error = l["final_error_true"]
                .as_f64()
                .or_else(|| l["final_error"].as_f64());
            SeedResult {
                seed,
                leg,
                iterations_to_converge: l["iterations_to_converge"].as_u64(),
                first_within: first_within(&dir, leg, r, tol),
                final_error,
                end_within: final_error.is_some_and(|e| e <= tol),
                measurements_used: l["measurements_used"].as_u64().unwrap_or(0),
                trajectory_hash: res.trajectory_hash().to_owned(),
            }
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    Ok(out)
}

fn aggregate(rs: &[SeedResult]) -> Aggregate {
    let n = rs.len().max(1) as f64;
    let mut conv: Vec<u64> = rs.iter().filter_map(|r| r.iterations_to_converge).collect();
    conv.sort_unstable();
    let mut first: Vec<u64> = rs.iter().filter_map(|r| r.first_within).collect();
    first.sort_unstable();
    let mut meas: Vec<u64> = rs.iter().map(|r| r.measurements_used).collect();
    meas.sort_unstable();
    Aggregate {
        median: median(&conv),
        p90: percentile(&conv, 0.9),
        fraction_converged: conv.len() as f64 / n,
        fraction_end_within: rs.iter().filter(|r| r.end_within).count() as f64 / n,
        first_within_median: median(&first),
        first_within_p90: percentile(&first, 0.9),
        fraction_reached: first.len() as f64 / n,
        measurements_median: median(&meas),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<u64> = (1..=10).collect();
        assert_eq!(median(&v), Some(5.5));
        assert_eq!(percentile(&v, 0.9), Some(9.0));
        assert_eq!(percentile(&v, 1.0), Some(10.0));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3]), Some(3.0));
    }
}
