//! The latency grid and its co-simulations: one validated scenario per (line, latency), every
//! one run for every seed on the worker pool, and what each run says about convergence,
//! energy and the implementation's timing tail.

use std::path::Path;

use anyhow::{Context, Result, bail};
use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::analyze::latency::verdict::{Cell, Measure};
use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;
use crate::run::scenario::Scenario;
use crate::run::scenario::checks::dry_run;

/// Iterative controllers' default grid past the rest between the last sample and the next
/// iteration start, in fractions of the motion before that sample: a late program shifts the
/// motion against the fixed sample instants by (latency − rest).
pub const PAST_REST: [f64; 6] = [0.0, 0.1, 0.25, 0.5, 0.75, 0.9];
/// ... and below the rest, in fractions of it (where nothing can change).
pub const BELOW_REST: [f64; 2] = [0.0, 0.5];
/// Per-sample feedback's default grid, in sample periods.
pub const SAMPLE_PERIODS: [f64; 11] = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0];

/// One line of the analysis: a scenario over the latency grid.
#[derive(Debug, Clone)]
pub struct Line {
    /// `ha`, `saa`, `lqg`, `pwm`, or the robot scenario's name.
    pub label: String,
    pub scenario_name: String,
    pub measure: Measure,
    /// The controller's slack (s): the rest between its last sample and the next iteration
    /// start (iterative), or its sample period (per-sample feedback).
    pub slack_s: f64,
    /// The tolerance leg 0's joint 0 converges to (its `sensing_off.tolerance`, output
    /// units), which its final error is judged by; None for controllers without one.
    pub tolerance: Option<f64>,
    pub latencies_s: Vec<f64>,
    /// Scenario per latency, validated before anything runs.
    pub scenarios: Vec<Scenario>,
}

/// The controller's slack (see [`Line::slack_s`]) and the motion before its last sample (s),
/// from its first iteration's sample plan.
pub fn slack(base: &Scenario, measure: Measure) -> Result<(f64, f64)> {
    // A robot's joints share one sensing schedule: joint 0's controller gives it.
    let c = base.joint_configs.first().unwrap_or(&base.controller);
    let plan = dry_run(&base.plant, c).map_err(anyhow::Error::msg)?;
    if plan.count == 0 {
        bail!(
            "{}: its controller takes no samples, so no latency applies",
            base.name
        );
    }
    let last = plan.offset_ns(plan.count - 1) as f64 * 1e-9;
    Ok(match measure {
        Measure::RmsError => (plan.period_ns.max(plan.first_ns) as f64 * 1e-9, last),
        Measure::Iterations => (base.plant.step_period_s - last, last),
    })
}

/// The default grid (see [`PAST_REST`], [`SAMPLE_PERIODS`]) for slack `slack_s` and motion
/// `motion_s`.
pub fn default_grid(measure: Measure, slack_s: f64, motion_s: f64) -> Vec<f64> {
    match measure {
        Measure::RmsError => SAMPLE_PERIODS
            .iter()
            .map(|k| round_ns(k * slack_s))
            .collect(),
        Measure::Iterations => {
            let below = BELOW_REST.iter().map(|k| k * slack_s);
            let past = PAST_REST.iter().map(|k| slack_s + k * motion_s);
            below.chain(past).map(round_ns).collect()
        }
    }
}

fn round_ns(s: f64) -> f64 {
    (s * 1e9).round() * 1e-9
}

/// The overrides giving every joint of `base` the latency `l`.
fn latency_sets(base: &Scenario, l: f64) -> Vec<String> {
    let mut sets = vec![format!("controller.latency_s={l:e}")];
    for j in 0..base.joint_configs.len() {
        sets.push(format!("joint_controller.{j}.latency_s={l:e}"));
    }
    sets
}

/// A line over `latencies_s` (the default grid when empty), every scenario validated.
pub fn line(label: &str, name: &str, measure: Measure, latencies_s: &[f64]) -> Result<Line> {
    let base = crate::run::scenario::load(name, &[])?;
    let (slack_s, motion_s) = slack(&base, measure)?;
    let mut grid = if latencies_s.is_empty() {
        default_grid(measure, slack_s, motion_s)
    } else {
        latencies_s.to_vec()
    };
    if !grid.contains(&0.0) {
        grid.push(0.0);
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let scenarios = grid
        .iter()
        .map(|&l| {
            crate::run::scenario::load(name, &latency_sets(&base, l))
                .with_context(|| format!("{label}: latency {l} s"))
        })
        .collect::<Result<Vec<_>>>()?;
    // `final_error` is leg 0's joint 0's: judged by that joint's controller.
    let tolerance = (base.joint_controllers().first())
        .and_then(|(_, c)| c.sensing_off())
        .map(|o| o.tolerance);
    Ok(Line {
        label: label.to_owned(),
        scenario_name: name.to_owned(),
        measure,
        slack_s,
        tolerance,
        latencies_s: grid,
        scenarios,
    })
}

/// One seeded co-simulation (also what a shard carries per item).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedRun {
    pub seed: u64,
    pub trajectory_hash: String,
    pub iterations_to_converge: Option<u64>,
    pub rms_error: Option<f64>,
    pub energy_to_converge_uj: Option<f64>,
    pub final_error: Option<f64>,
    pub speed_mm_s: Option<f64>,
    /// Largest p99.9 / max of any leg's compute time (ns).
    pub compute_p999_ns: Option<u64>,
    pub compute_max_ns: Option<u64>,
    /// p99.9 of the lockstep round trip (ns).
    pub round_trip_p999_ns: Option<u64>,
}

/// One work item of the plan: (line, latency index, seed).
pub type Item = (usize, usize, u64);

/// Every (line, latency, seed 1..=seeds) in plan order: item `n` of the plan is `work[n]`
/// (what `--shard K/M` splits).
pub fn work(lines: &[Line], seeds: u64) -> Vec<Item> {
    let mut work = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        for g in 0..l.scenarios.len() {
            work.extend((1..=seeds).map(|s| (i, g, s)));
        }
    }
    work
}

/// Runs `items` on `jobs` workers: their runs, in `items` order.
pub fn run_items(
    lines: &[Line],
    items: &[Item],
    jobs: usize,
    in_process: bool,
    scratch: &Path,
    bar: &ProgressBar,
) -> Result<Vec<SeedRun>> {
    let outcomes = crate::pool::map(items, jobs, bar, |&(i, g, seed)| {
        let dir = scratch.join(format!("{i}-{g}-{seed}"));
        let line = &lines[i];
        one_run(line, &line.scenarios[g], seed, &dir, in_process).map_err(|e| {
            let l = line.latencies_s[g];
            format!("{} latency {l} s seed {seed}: {e:#}", line.label)
        })
    });
    crate::pool::all_ok(outcomes, "co-simulations")
}

/// The runs of `items` (as [`run_items`] returns them) per line and latency, in item order.
pub fn group(lines: &[Line], items: &[Item], runs: Vec<SeedRun>) -> Vec<Vec<Vec<SeedRun>>> {
    let mut per: Vec<Vec<Vec<SeedRun>>> = lines
        .iter()
        .map(|l| vec![Vec::new(); l.scenarios.len()])
        .collect();
    for (&(i, g, _), r) in items.iter().zip(runs) {
        per[i][g].push(r);
    }
    per
}

fn one_run(line: &Line, s: &Scenario, seed: u64, dir: &Path, in_process: bool) -> Result<SeedRun> {
    let s = s.with_seed(seed)?;
    let opts = RunOptions::into_dir(dir.to_path_buf()).with_in_process(in_process);
    let r = run(&s, &opts)?;
    let sum = &r.summary;
    let series = crate::run::output::summary::energy_series(&r.dir)?;
    let legs = sum["legs"].as_array().context("summary has legs")?;
    let max_of = |key: &str| {
        legs.iter()
            .filter_map(|l| l["compute_ns"][key].as_u64())
            .max()
    };
    let rtt = sum["ipc_round_trip_us"]["p999"]
        .as_f64()
        .map(|us| (us * 1e3).round() as u64);
    let robot = sum["robot"].is_object();
    let k = if robot {
        sum["robot"]["converge_iterations"].as_u64()
    } else {
        legs[0]["iterations_to_converge"].as_u64()
    };
    let (rms, k_energy) = match line.measure {
        Measure::Iterations => (None, k),
        // The closed-loop iteration is the first; its energy is the first iteration's.
        Measure::RmsError => (rms_first_iteration(&r.dir, &s)?, Some(1)),
    };
    let energy = if robot {
        k_energy.and_then(|k| energy_through(&series, k, legs.len()))
    } else {
        k_energy.and_then(|k| series.get(&0)?.get(k as usize - 1).map(|p| p.1))
    };
    let l0 = &legs[0];
    let run = SeedRun {
        seed,
        trajectory_hash: r.trajectory_hash().to_owned(),
        iterations_to_converge: k.filter(|_| line.measure == Measure::Iterations),
        rms_error: rms,
        energy_to_converge_uj: energy,
        final_error: l0["final_error_true"]
            .as_f64()
            .or(l0["final_error"].as_f64()),
        speed_mm_s: sum["robot"]["speed_mm_s"].as_f64(),
        compute_p999_ns: max_of("p999"),
        compute_max_ns: max_of("max"),
        round_trip_p999_ns: rtt,
    };
    let _ = std::fs::remove_dir_all(dir);
    Ok(run)
}

/// Every leg's energy through its `k`-th iteration, summed (µJ).
fn energy_through(
    series: &std::collections::BTreeMap<usize, Vec<(f64, f64)>>,
    k: u64,
    legs: usize,
) -> Option<f64> {
    (0..legs)
        .map(|l| series.get(&l)?.get(k as usize - 1).map(|p| p.1))
        .sum()
}

/// RMS of (noise-free output − r) over leg 0's samples in the first iteration (`samples.csv`).
fn rms_first_iteration(dir: &Path, s: &Scenario) -> Result<Option<f64>> {
    let r = s.reference().context("the controller has a reference r")?;
    let path = dir.join("samples.csv");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path:?}"))?;
    let end = s.plant.step_period_s;
    let (mut sum, mut n) = (0.0, 0usize);
    let h = crate::csv_columns::Header::of(&text);
    let [c_t, c_leg] = h.require_all("samples.csv", ["time_s", "leg"])?;
    let c_y = h.require_output("samples.csv", "truth_")?;
    for (i, line) in text.lines().enumerate().skip(1) {
        let [t, leg, y] = crate::csv_columns::numbers(line, [c_t, c_leg, c_y])
            .with_context(|| format!("{path:?} line {}", i + 1))?;
        if t < end && leg == 0.0 {
            sum += (y - r) * (y - r);
            n += 1;
        }
    }
    Ok((n > 0)
        .then(|| (sum / n as f64).sqrt())
        .filter(|e| e.is_finite()))
}

/// The cell of one latency from its seeds; a seed ends within `tolerance` if its final error
/// is at most it (no final error: not within).
pub fn cell(latency_s: f64, runs: &[SeedRun], measure: Measure, tolerance: Option<f64>) -> Cell {
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let converged: Vec<&SeedRun> = runs
        .iter()
        .filter(|r| match measure {
            Measure::Iterations => r.iterations_to_converge.is_some(),
            Measure::RmsError => r.rms_error.is_some(),
        })
        .collect();
    Cell {
        latency_s,
        seeds: runs.len(),
        fraction_converged: converged.len() as f64 / runs.len().max(1) as f64,
        mean_iterations_to_converge: mean(
            converged
                .iter()
                .filter_map(|r| r.iterations_to_converge.map(|k| k as f64))
                .collect(),
        ),
        mean_rms_error: mean(converged.iter().filter_map(|r| r.rms_error).collect()),
        mean_energy_to_converge_uj: mean(
            converged
                .iter()
                .filter_map(|r| r.energy_to_converge_uj)
                .collect(),
        ),
        mean_final_error: mean(runs.iter().filter_map(|r| r.final_error).collect()),
        fraction_within_tolerance: tolerance.map(|tol| {
            let within = runs
                .iter()
                .filter(|r| r.final_error.is_some_and(|e| e <= tol));
            within.count() as f64 / runs.len().max(1) as f64
        }),
        mean_speed_mm_s: mean(runs.iter().filter_map(|r| r.speed_mm_s).collect()),
    }
}
