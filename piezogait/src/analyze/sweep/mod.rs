//! `piezogait sweep`: N seeded co-simulations of one scenario (uncertainty draws and noise
//! change with the seed), `--jobs` at a time, summarised in `sweep.json` (its JSON Schema:
//! `schemas/sweep.schema.json`), `sweep.csv` and a CDF plot. With `--shard K/M` it runs only
//! seeds K, K+M, … into `OUT/shard-K-of-M/` for `piezogait merge` ([`crate::cluster`]).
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

mod aggregate;
pub mod estimate;
pub mod output;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use ipc_types::columns::OutputUnit;
use serde::{Deserialize, Serialize};

use crate::cluster::shard::{PlanKind, ShardFile, ShardRun, ShardSpec};
use crate::csv_columns::{Header, cells};
use crate::run::launch::hosts::RunOptions;
use crate::run::launch::{run, safe_component};
use crate::run::scenario::overrides::refuse_owned;
use crate::run::scenario::{MAX_SEED, Scenario};
use crate::say::sayln;
use crate::staging::Staging;

use aggregate::aggregate;
use estimate::EstimateProbe;

/// Layout version of `sweep.json`: 2 since `first_within` is judged on the controller's
/// estimate (issue 17) and the applied motion's figure moved to `first_within_applied`.
pub const SCHEMA_VERSION: u32 = 2;

/// The most seeds one sweep runs (also the most items a sweep's shards can hold).
pub const MAX_SEEDS: u64 = 100_000;

/// The flags of `piezogait sweep`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Each seed is a full co-simulation (real processes unless --in-process) \
with run.seed = first-seed + i. Per seed it reports iterations_to_converge (the controller's \
own criterion: the iteration at which it turned sensing off, its hold iterations included), \
first_within (the first iteration whose estimate is within --tolerance: for SAA the \
noise-free output of the motion at the controller's estimate τ̂, evaluated offline on the \
run's true plant, never measured or charged; for other controllers the truth probe of the \
applied motion when the scenario sets plant.truth_probe_s, else the measured error), \
first_within_applied (the same for the motion actually applied, for SAA τ̂ + c_k·σ), \
final_error and whether it ended within tolerance. Writes sweep.json, sweep.csv (one row per \
seed and leg: pandas.read_csv) and sweep-cdf.png/svg. Joint scenarios only: a robot \
scenario is refused (its legs have two joints with their own targets; see summary.json's \
robot.convergence).\n\nWith --shard K/M only seeds K, K+M, \
K+2M, … (0-based) run, into OUT/shard-K-of-M/; `piezogait merge OUT` writes the same \
sweep.json as one run of all seeds.\n\nExamples:\n  100 SAA runs of 300 motions, plain \
SPSA:\n  piezogait sweep saa-mems --seeds 100 --set plant.iterations=300 --set \
controller.saa.variant=plain\n  The same in 4 shards, then merged:\n  for k in 0 1 2 3; do \
piezogait sweep saa-mems --seeds 100 --shard $k/4 --out out/s; done; piezogait merge out/s"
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
    #[arg(long, value_parser = crate::analyze::args::jobs)]
    pub jobs: Option<usize>,
    /// Threads instead of processes (same results, less start-up cost).
    #[arg(long)]
    pub in_process: bool,
    /// Output directory (default out/sweep-<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard K of M (0 <= K < M): seeds K, K+M, K+2M, … of the whole plan, into
    /// OUT/shard-K-of-M/ (merge with `piezogait merge OUT`).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<ShardSpec>,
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
            shard: None,
        }
    }

    /// `--out`, or its default.
    pub fn out_dir(&self) -> Result<PathBuf> {
        Ok(match &self.out {
            Some(o) => o.clone(),
            None => {
                let name = crate::run::scenario::load(&self.scenario, &self.sets)?.name;
                PathBuf::from("out").join(format!("sweep-{}", safe_component(&name)))
            }
        })
    }
}

/// Everything that fixes a sweep's results: what a shard carries and its fingerprint covers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPlan {
    /// The scenario's name.
    pub scenario: String,
    /// xxh3-64 (hex) of the resolved scenario (overrides applied), so two files of one name
    /// are not taken for one plan.
    pub scenario_hash: String,
    pub seeds: u64,
    pub first_seed: u64,
    pub overrides: Vec<String>,
    pub tolerance: f64,
    pub mode: String,
    /// What `first_within` is judged on: `estimate`, `truth-probe` or `measured`.
    pub first_within_on: String,
    /// The unit of the errors and the tolerance (the scenario's output unit).
    pub output_unit: OutputUnit,
    /// Legs of the scenario: every seed's result has this many (what a merge checks).
    pub legs: u64,
}

/// What `sweep.json` holds: the runs and their aggregate.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    pub schema_version: u32,
    pub scenario: String,
    pub seeds: u64,
    pub first_seed: u64,
    pub overrides: Vec<String>,
    /// The error tolerance used (output units).
    pub tolerance: f64,
    /// `multi-process` or `in-process`.
    pub mode: String,
    /// What `first_within` is judged on: `estimate` (the noise-free motion at the controller's
    /// estimate), `truth-probe` (the applied motion's noise-free output) or `measured`.
    pub first_within_on: String,
    /// The unit of `tolerance` and the errors: `rad` or `1` (a normalised output), as the
    /// `sweep.csv` columns say (`final_error_rad`).
    #[serde(serialize_with = "crate::csv_columns::unit_suffix")]
    pub output_unit: OutputUnit,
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
    pub first_within_applied_median: Option<f64>,
    pub first_within_applied_p90: Option<f64>,
    pub fraction_reached_applied: f64,
    pub measurements_median: Option<f64>,
}

/// One leg of one seed's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedResult {
    pub seed: u64,
    pub leg: u64,
    /// The controller's own criterion: the iteration at which it turned sensing off (SAA/HA:
    /// after its hold iterations within tolerance).
    pub iterations_to_converge: Option<u64>,
    /// First iteration whose estimate is within tolerance (see `first_within_on`).
    pub first_within: Option<u64>,
    /// First iteration whose applied motion is within tolerance (truth probe, else measured).
    pub first_within_applied: Option<u64>,
    pub final_error: Option<f64>,
    /// The estimate's error in the last iteration (with `first_within_on` = `estimate`).
    pub final_error_estimate: Option<f64>,
    pub end_within: bool,
    pub measurements_used: u64,
    pub trajectory_hash: String,
}

/// First iteration whose applied motion is within `tol`, from truth.csv (probe) or
/// iterations.csv (measured); a file without the columns is an error naming them.
fn first_within_applied(dir: &Path, leg: u64, r: Option<f64>, tol: f64) -> Result<Option<u64>> {
    if let (Ok(text), Some(r)) = (std::fs::read_to_string(dir.join("truth.csv")), r) {
        let h = Header::of(&text);
        let [c_leg, c_it] = h.require_all("truth.csv", ["leg", "iteration"])?;
        let c_y = h.require_output("truth.csv", "truth_")?;
        return Ok(text.lines().skip(1).find_map(|l| {
            let f = cells(l);
            let (lg, it, y) = (
                f.get(c_leg)?.parse::<u64>().ok()?,
                f.get(c_it)?.parse::<u64>().ok()?,
                f.get(c_y)?.parse::<f64>().ok()?,
            );
            (lg == leg && (y - r).abs() <= tol).then_some(it)
        }));
    }
    let text =
        std::fs::read_to_string(dir.join("iterations.csv")).context("reading iterations.csv")?;
    let h = Header::of(&text);
    let [c_leg, c_it] = h.require_all("iterations.csv", ["leg", "iteration"])?;
    let c_e = h.require_output("iterations.csv", "error_")?;
    Ok(text.lines().skip(1).find_map(|l| {
        let f = cells(l);
        let (lg, it, e) = (
            f.get(c_leg)?.parse::<u64>().ok()?,
            f.get(c_it)?.parse::<u64>().ok()?,
            f.get(c_e)?.parse::<f64>().ok()?,
        );
        (lg == leg && e <= tol).then_some(it)
    }))
}

/// A checked sweep before it runs: its scenario, tolerance and plan.
struct Prepared {
    plan: SweepPlan,
    reference: Option<f64>,
}

fn prepare(a: &SweepArgs) -> Result<Prepared> {
    check(a)?;
    let base = crate::run::scenario::load(&a.scenario, &a.sets)?;
    if base.plant.is_robot() {
        // A robot leg has two joints with their own targets and tolerances; a sweep row is
        // one controller per leg and would mix them (joint 0's convergence, both joints'
        // measurements, the top-level [controller]'s tolerance).
        bail!(
            "{}: sweep judges one joint per leg and this is a robot (plant.model = \"robot\", two joints per leg with their own targets); \
             run the seeds with `piezogait run {} --set run.seed=K` and read summary.json's robot.convergence (per joint)",
            base.name,
            base.name
        );
    }
    let tol = a.tolerance.or(base.tolerance()).unwrap_or(0.01);
    if !(tol.is_finite() && tol > 0.0) {
        bail!("--tolerance {tol}: allowed a finite number > 0");
    }
    let first_within_on = if EstimateProbe::for_run(&base)?.is_some() {
        "estimate"
    } else if base.plant.truth_probe_s.is_some() && base.reference().is_some() {
        "truth-probe"
    } else {
        "measured"
    };
    let plan = SweepPlan {
        scenario_hash: format!(
            "{:016x}",
            xxhash_rust::xxh3::xxh3_64(base.resolved_toml.as_bytes())
        ),
        scenario: base.name.clone(),
        seeds: a.seeds,
        first_seed: a.first_seed,
        overrides: a.sets.clone(),
        tolerance: tol,
        mode: if a.in_process {
            "in-process"
        } else {
            "multi-process"
        }
        .to_owned(),
        first_within_on: first_within_on.to_owned(),
        output_unit: base.output_unit(),
        legs: base.plant.legs as u64,
    };
    Ok(Prepared {
        plan,
        reference: base.reference(),
    })
}

/// Runs seeds `first_seed + i` for the plan's items `items`, in that order: per item its legs.
fn run_items(a: &SweepArgs, p: &Prepared, items: &[u64]) -> Result<Vec<Vec<SeedResult>>> {
    let scratch = crate::staging::scratch_dir("sweep");
    let seeds: Vec<u64> = items.iter().map(|i| a.first_seed + i).collect();
    let bar = crate::progress::bar(seeds.len() as u64, "seeds");
    let outcomes = crate::pool::map(&seeds, crate::pool::jobs(a.jobs), &bar, |&seed| {
        one_seed(a, seed, p, &scratch).map_err(|e| format!("seed {seed}: {e:#}"))
    });
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    crate::pool::all_ok(outcomes, "runs")
}

/// The checked plan of `a` (nothing runs).
pub fn plan(a: &SweepArgs) -> Result<SweepPlan> {
    prepare(a).map(|p| p.plan)
}

/// Runs the sweep (no file written): every seed's result and the aggregate.
pub fn sweep(a: &SweepArgs) -> Result<SweepReport> {
    let p = prepare(a)?;
    let items: Vec<u64> = (0..a.seeds).collect();
    let runs = run_items(a, &p, &items)?.into_iter().flatten().collect();
    Ok(SweepReport::from_plan(&p.plan, runs))
}

/// Runs shard `spec` of the sweep (no file written): its items and their results.
pub fn sweep_shard(a: &SweepArgs, spec: ShardSpec) -> Result<ShardFile> {
    let p = prepare(a)?;
    let items = spec.items(a.seeds);
    let results = run_items(a, &p, &items)?;
    let plan = serde_json::to_value(&p.plan)?;
    ShardFile::new(PlanKind::Sweep, plan, spec, a.seeds, items, &results)
}

/// The flags' ranges, checked before anything runs.
fn check(a: &SweepArgs) -> Result<()> {
    if a.seeds == 0 || a.seeds > MAX_SEEDS {
        bail!("--seeds {}: allowed 1..={MAX_SEEDS}", a.seeds);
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
    /// The report of `plan` from its runs (sorted here by seed and leg).
    pub fn from_plan(plan: &SweepPlan, mut runs: Vec<SeedResult>) -> Self {
        runs.sort_by_key(|r| (r.seed, r.leg));
        SweepReport {
            schema_version: SCHEMA_VERSION,
            scenario: plan.scenario.clone(),
            seeds: plan.seeds,
            first_seed: plan.first_seed,
            overrides: plan.overrides.clone(),
            tolerance: plan.tolerance,
            mode: plan.mode.clone(),
            first_within_on: plan.first_within_on.clone(),
            output_unit: plan.output_unit,
            aggregate: aggregate(&runs),
            runs,
        }
    }

    /// Writes `out/sweep.json`, `sweep.csv` and the plots (through a staging directory: all
    /// or nothing); returns the path of `sweep.json`.
    pub fn write(&self, out: &Path) -> Result<PathBuf> {
        let staging = Staging::beside(out)?;
        self.write_staged(&staging)?;
        Ok(staging.commit()?.join("sweep.json"))
    }

    /// The one-line summary the command prints.
    pub fn headline(&self) -> String {
        let g = &self.aggregate;
        let n = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v}"));
        let share = |f: f64| format!("{:.0}%", f * 100.0);
        format!(
            "{} × {} seeds: converged {}, end within {} {}; iterations to converge (controller's criterion, hold included) median {} p90 {}; first within on the {} ({} of runs reached it) median {} p90 {}; applied motion first within ({}) median {} p90 {}",
            self.scenario,
            self.seeds,
            share(g.fraction_converged),
            self.tolerance,
            share(g.fraction_end_within),
            n(g.median),
            n(g.p90),
            self.first_within_on,
            share(g.fraction_reached),
            n(g.first_within_median),
            n(g.first_within_p90),
            share(g.fraction_reached_applied),
            n(g.first_within_applied_median),
            n(g.first_within_applied_p90)
        )
    }
}

/// `piezogait sweep`: the sweep, written to `sweep.json` and summarised on stdout; with
/// `--shard`, one shard into `OUT/shard-K-of-M/`.
pub fn command(a: &SweepArgs) -> Result<()> {
    check(a)?;
    // The scenario's warnings once, as `run` and `validate` print them (a load error is
    // reported by `prepare` below).
    if let Ok(base) = crate::run::scenario::load(&a.scenario, &a.sets) {
        for w in base.warnings() {
            crate::say::tellln!("warning: {w}");
        }
    }
    let out = a.out_dir()?;
    if let Some(spec) = a.shard {
        prepare(a)?;
        let run = ShardRun::start(&out, spec)?;
        let path = run.finish(sweep_shard(a, spec))?;
        sayln!(
            "shard {spec}: {} of {} seeds; wrote {}",
            spec.items(a.seeds).len(),
            a.seeds,
            path.display()
        );
        sayln!(
            "when every shard is there: piezogait merge {}",
            out.display()
        );
        return Ok(());
    }
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&out)?;
    staging.refuse_foreign(&output::FILES)?;
    let report = sweep(a)?;
    report.write_staged(&staging)?;
    let dir = staging.commit()?;
    sayln!("{}", report.headline());
    sayln!("wrote {}/: {}", dir.display(), output::FILES.join(", "));
    Ok(())
}

fn one_seed(a: &SweepArgs, seed: u64, p: &Prepared, scratch: &Path) -> Result<Vec<SeedResult>> {
    let (r, tol) = (p.reference, p.plan.tolerance);
    let mut sets = a.sets.clone();
    sets.push(format!("run.seed={seed}"));
    let s: Scenario = crate::run::scenario::load(&a.scenario, &sets)?;
    let dir = scratch.join(format!("seed-{seed}"));
    let res = run(
        &s,
        &RunOptions::into_dir(dir.clone()).with_in_process(a.in_process),
    )?;
    let probe = EstimateProbe::for_run(&s)?;
    let instants = match &probe {
        Some(_) => std::fs::read_to_string(dir.join("instants.csv"))
            .with_context(|| format!("seed {seed}: reading instants.csv"))?,
        None => String::new(),
    };
    let legs = res.summary["legs"].as_array().context("summary has legs")?;
    let out = legs
        .iter()
        .map(|l| -> Result<SeedResult> {
            let leg = l["leg"].as_u64().unwrap_or(0);
            let final_error = l["final_error_true"]
                .as_f64()
                .or_else(|| l["final_error"].as_f64());
            let applied = first_within_applied(&dir, leg, r, tol)?;
            let errors = (probe.as_ref())
                .map(|pr| pr.errors(&instants, leg))
                .transpose()?;
            Ok(SeedResult {
                seed,
                leg,
                iterations_to_converge: l["iterations_to_converge"].as_u64(),
                first_within: match &errors {
                    Some(e) => estimate::first_within(e, tol),
                    None => applied,
                },
                first_within_applied: applied,
                final_error,
                final_error_estimate: errors.and_then(|e| e.last().map(|(_, x)| *x)),
                end_within: final_error.is_some_and(|e| e <= tol),
                measurements_used: l["measurements_used"].as_u64().unwrap_or(0),
                trajectory_hash: res.trajectory_hash().to_owned(),
            })
        })
        .collect::<Result<Vec<_>>>();
    let _ = std::fs::remove_dir_all(&dir);
    out.with_context(|| format!("seed {seed}"))
}
