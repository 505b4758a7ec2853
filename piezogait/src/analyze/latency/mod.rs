//! `piezogait analyze latency`: how much controller latency each controller tolerates, and
//! whether its implementation fits that budget (issue 15).
//!
//! Real co-simulations of the shipped single-joint scenarios (`ha-macro`, `saa-mems`,
//! `lqg-mems`, `pwm-mems`; or one robot scenario with one latency for every joint) over a grid
//! of `controller.latency_s` (the rule: `plant-proc/src/barrier/latency.rs`). Per latency:
//! iterations to converge (HA, SAA, the robot's slowest joint: the controller's own
//! criterion), or, for the per-sample feedbacks LQG and PWM, which converge within their one
//! closed-loop iteration, the RMS error of the noise-free output over it; energy to
//! convergence (through that iteration, from `power.csv`); final error; share of seeds
//! converged; the robot's walking speed.
//!
//! The **tolerated latency** is the largest grid latency up to which every latency converges
//! as often as at zero latency and with at most 10 % more effort (iterations, or RMS error),
//! and, for a controller with a tolerance (HA, SAA, the robot's joint 0), ends with a final
//! error within it as often as at zero latency ([`verdict::tolerated`]). The **budget verdict** compares the implementation's tail in the
//! zero-latency runs, compute p99.9 (`legs[].compute_ns.p999`) plus lockstep round trip p99.9
//! (`ipc_round_trip_us.p999`), with it.
//!
//! The default grid comes from each scenario's first sample plan: for an iterative controller
//! it spans the rest between its last sample and the next iteration start (where nothing can
//! change: the next program is returned at the iteration start) and goes past it by fractions
//! of the motion ([`grid::PAST_REST`]); for a per-sample feedback it runs from 0 to 3 sample
//! periods ([`grid::SAMPLE_PERIODS`]).

pub mod grid;
pub mod output;
pub mod shard;
pub mod verdict;

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;

use crate::analyze::latency::grid::{Line, SeedRun};
use crate::analyze::latency::verdict::{Budget, Cell, Measure, Tolerated};
use crate::run::scenario::Scenario;
use crate::say::sayln;
use crate::staging::Staging;

/// A controller `analyze latency` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Timed {
    /// HA (§3.3) on `ha-macro`.
    Ha,
    /// SAA (§3.4) on `saa-mems`.
    Saa,
    /// LQG (§5.1) on `lqg-mems`.
    Lqg,
    /// PWM (§5.1) on `pwm-mems`.
    Pwm,
}

impl Timed {
    pub fn name(self) -> &'static str {
        match self {
            Timed::Ha => "ha",
            Timed::Saa => "saa",
            Timed::Lqg => "lqg",
            Timed::Pwm => "pwm",
        }
    }

    /// The shipped scenario it runs on.
    pub fn scenario(self) -> &'static str {
        match self {
            Timed::Ha => "ha-macro",
            Timed::Saa => "saa-mems",
            Timed::Lqg => "lqg-mems",
            Timed::Pwm => "pwm-mems",
        }
    }

    pub fn measure(self) -> Measure {
        match self {
            Timed::Ha | Timed::Saa => Measure::Iterations,
            Timed::Lqg | Timed::Pwm => Measure::RmsError,
        }
    }
}

/// The flags of `piezogait analyze latency`.
#[derive(Debug, Args)]
#[command(
    after_help = "Each grid point is a full co-simulation per seed (iceoryx2 processes unless \
--in-process) with controller.latency_s set (every joint's, for a robot). Writes latency.json, \
latency.csv (one row per controller, latency and seed) and latency.png/.svg (iterations or RMS \
error relative to zero latency, and energy to converge, vs latency), and prints the budget \
table: controller | compute p99.9 | round trip p99.9 | tolerated latency | fits?\n\nWith \
--shard K/M only runs K, K+M, … of the (controller, latency, seed) grid run (in that order), \
into OUT/shard-K-of-M/; `piezogait merge OUT` writes the same files.\n\nExamples:\n  \
piezogait analyze latency\n  piezogait analyze latency --controller lqg,pwm --latencies-s \
0,1e-4,2e-4,5e-4\n  piezogait analyze latency --scenario hexapod-tripod-flat --seeds 1\n  \
The same grid in 4 shards, then merged:\n  for k in 0 1 2 3; do piezogait analyze latency \
--controller lqg,pwm --shard $k/4 --out out/l; done; piezogait merge out/l"
)]
pub struct LatencyArgs {
    /// Controllers to measure (default: all four).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controller: Vec<Timed>,
    /// A robot (or other shipped) scenario instead, one latency for all its joints.
    #[arg(long, conflicts_with = "controller")]
    pub scenario: Option<String>,
    /// Latencies (s); 0 is always added. Default: each scenario's own grid (see --help).
    #[arg(long, value_delimiter = ',', value_parser = crate::analyze::args::non_negative_s)]
    pub latencies_s: Vec<f64>,
    /// Seeded runs per latency (plant draw and noise change with the seed).
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Run the co-simulations as threads instead of iceoryx2 processes (same trajectories;
    /// the budget's round trip is then the channels').
    #[arg(long)]
    pub in_process: bool,
    /// Runs at once (default: the number of cores).
    #[arg(long, value_parser = crate::analyze::args::jobs)]
    pub jobs: Option<usize>,
    /// Output directory (default out/analyze-latency, or out/analyze-latency-<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard K of M (0 <= K < M) of the (controller, latency, seed) runs, into
    /// OUT/shard-K-of-M/ (merge with `piezogait merge OUT`).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<crate::cluster::shard::ShardSpec>,
}

impl LatencyArgs {
    /// The command line's defaults: all four controllers, their default grids.
    pub fn new() -> Self {
        Self {
            controller: Vec::new(),
            scenario: None,
            latencies_s: Vec::new(),
            seeds: 3,
            in_process: false,
            jobs: None,
            out: None,
            shard: None,
        }
    }
}

impl Default for LatencyArgs {
    fn default() -> Self {
        Self::new()
    }
}

/// One line's result: its cells, tolerated latency, budget and seeds' runs.
#[derive(Debug, Clone, Serialize)]
pub struct LineReport {
    pub label: String,
    pub scenario: String,
    pub measure: Measure,
    /// The rest between the last sample and the next iteration (iterative controllers) or
    /// the sample period (per-sample feedback), s: the plot's latency unit.
    pub slack_s: f64,
    /// The tolerance the final error is judged by (output units); None: no tolerance.
    pub tolerance: Option<f64>,
    /// The unit of `rms_error` and `final_error`: the scenario's output unit (`rad`, `1`).
    #[serde(serialize_with = "crate::csv_columns::unit_suffix")]
    pub output_unit: ipc_types::columns::OutputUnit,
    pub cells: Vec<Cell>,
    pub tolerated: Tolerated,
    /// Whether the effort never decreases with latency over the grid.
    pub effort_non_decreasing: bool,
    pub budget: Budget,
    /// Per latency (as `cells`), per seed.
    pub runs: Vec<Vec<SeedRun>>,
}

/// What `latency.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyReport {
    pub seeds: u64,
    pub mode: &'static str,
    pub tolerated_ratio: f64,
    pub lines: Vec<LineReport>,
}

/// The most runs one analysis starts (lines × latencies × seeds).
pub const MAX_RUNS: usize = 10_000;

/// Validates the flags and builds every line's scenarios (nothing runs).
pub fn lines(a: &LatencyArgs) -> Result<Vec<Line>> {
    validate(a)?;
    let lines: Vec<Line> = match &a.scenario {
        Some(name) => vec![grid::line(name, name, Measure::Iterations, &a.latencies_s)?],
        None => controllers(a)
            .iter()
            .map(|c| grid::line(c.name(), c.scenario(), c.measure(), &a.latencies_s))
            .collect::<Result<_>>()?,
    };
    let total: usize = lines.iter().map(|l| l.scenarios.len()).sum::<usize>() * a.seeds as usize;
    if total > MAX_RUNS {
        bail!(
            "--seeds {} × the grid = {total} co-simulations; allowed at most {MAX_RUNS}",
            a.seeds
        );
    }
    Ok(lines)
}

/// Runs the plan's items `items` (indices into [`grid::work`]): their runs, in that order.
pub fn run_items(a: &LatencyArgs, lines: &[Line], items: &[u64]) -> Result<Vec<SeedRun>> {
    let work = grid::work(lines, a.seeds);
    let items: Vec<grid::Item> = items.iter().map(|&n| work[n as usize]).collect();
    let bar = crate::progress::bar(items.len() as u64, "co-simulations");
    let scratch = crate::staging::scratch_dir("latency");
    let jobs = crate::pool::jobs(a.jobs);
    let runs = grid::run_items(lines, &items, jobs, a.in_process, &scratch, &bar);
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    runs
}

/// The report from every item's run, in plan order (from one machine or merged shards).
pub fn assemble(a: &LatencyArgs, lines: &[Line], runs: Vec<SeedRun>) -> LatencyReport {
    let per = grid::group(lines, &grid::work(lines, a.seeds), runs);
    let reports = lines.iter().zip(per).map(|(l, r)| report(l, r)).collect();
    LatencyReport {
        seeds: a.seeds,
        mode: if a.in_process {
            "in-process"
        } else {
            "multi-process"
        },
        tolerated_ratio: verdict::TOLERATED_RATIO,
        lines: reports,
    }
}

/// Validates the flags, builds every line's scenarios and runs them.
pub fn analyze(a: &LatencyArgs) -> Result<LatencyReport> {
    let lines = lines(a)?;
    let all: Vec<u64> = (0..grid::work(&lines, a.seeds).len() as u64).collect();
    let runs = run_items(a, &lines, &all)?;
    Ok(assemble(a, &lines, runs))
}

fn report(l: &Line, runs: Vec<Vec<SeedRun>>) -> LineReport {
    let cells: Vec<Cell> = (l.latencies_s.iter().zip(&runs))
        .map(|(&lat, r)| grid::cell(lat, r, l.measure, l.tolerance))
        .collect();
    let tolerated = verdict::tolerated(&cells, l.measure);
    let zero = &runs[0];
    let max = |f: fn(&SeedRun) -> Option<u64>| zero.iter().filter_map(f).max();
    let budget = Budget::new(
        &l.label,
        max(|r| r.compute_p999_ns),
        max(|r| r.compute_max_ns),
        max(|r| r.round_trip_p999_ns),
        tolerated,
    );
    LineReport {
        label: l.label.clone(),
        scenario: l.scenario_name.clone(),
        measure: l.measure,
        slack_s: l.slack_s,
        tolerance: l.tolerance,
        output_unit: l
            .scenarios
            .first()
            .map(Scenario::output_unit)
            .unwrap_or_default(),
        effort_non_decreasing: verdict::non_decreasing(&cells, l.measure),
        cells,
        tolerated,
        budget,
        runs,
    }
}

fn controllers(a: &LatencyArgs) -> Vec<Timed> {
    if a.controller.is_empty() {
        vec![Timed::Ha, Timed::Saa, Timed::Lqg, Timed::Pwm]
    } else {
        let mut c = a.controller.clone();
        c.dedup();
        c
    }
}

fn validate(a: &LatencyArgs) -> Result<()> {
    if a.seeds == 0 || a.seeds > 1000 {
        bail!("--seeds {}: allowed 1..=1000", a.seeds);
    }
    if a.latencies_s.len() > 200 {
        bail!(
            "--latencies-s: {} values; allowed at most 200",
            a.latencies_s.len()
        );
    }
    Ok(())
}

impl LatencyArgs {
    /// `--out`, or its default.
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            PathBuf::from("out").join(match &self.scenario {
                Some(s) => format!("analyze-latency-{}", crate::run::launch::safe_component(s)),
                None => "analyze-latency".to_owned(),
            })
        })
    }
}

/// `piezogait analyze latency`: the grid run, the table printed, the files written; with
/// `--shard`, one shard into `OUT/shard-K-of-M/`.
pub fn command(a: &LatencyArgs) -> Result<()> {
    validate(a)?;
    let out = a.out_dir();
    if let Some(spec) = a.shard {
        return shard::command(a, spec, &out);
    }
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&out)?;
    staging.refuse_foreign(&output::FILES)?;
    let report = analyze(a)?;
    output::write(&staging, &report)?;
    staging.commit()?;
    output::print_table(&report);
    sayln!("wrote {}/: {}", out.display(), output::FILES.join(", "));
    Ok(())
}
