//! One run end to end: makes the run id, stages the output directory, starts the plant, the
//! controller processes and the monitor (or their threads with `--in-process`), and merges
//! their results into `summary.json`.
//!
//! Nothing is half-written: children write into `DIR/.partial-<run-id>/`, which is moved into
//! place only when every process succeeded, and removed otherwise ([`Staging::inside`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;

use crate::run::hosts::{RunOptions, hosts};
use crate::run::scenario::Scenario;
use crate::run::{inproc, iterations, procs, reconverge, robot_plots, summary};
use crate::staging::Staging;

/// A finished run: where its results are and the summary written there.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The output directory.
    pub dir: PathBuf,
    /// `summary.json` as written (field names: see the README).
    pub summary: serde_json::Value,
}

impl RunResult {
    /// The run's trajectory hash (32 hex digits): equal hashes mean bit-identical runs.
    pub fn trajectory_hash(&self) -> &str {
        self.summary["trajectory_hash"].as_str().unwrap_or("")
    }
}

/// A fresh run id: scenario name, time and pid, so simultaneous runs never collide.
pub fn new_run_id(scenario: &str) -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name: String = scenario
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .take(24)
        .collect();
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros())
        .unwrap_or(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{name}-{t:x}-{}-{n}", std::process::id())
}

/// Files of an earlier run in the output directory, replaced by this run's.
fn earlier_run_file(n: &str) -> bool {
    n == "summary.json"
        || n == "plant.json"
        || n == "monitor.json"
        || n == "scenario.toml"
        || n.ends_with(".csv")
        || n.ends_with(".stderr")
        || (n.starts_with("controller-") && n.ends_with(".json"))
}

/// The processes' host files and the monitor's live view: scratch, not results.
fn scratch_file(n: &str) -> bool {
    n.ends_with(".host.json") || n.starts_with("live.json")
}

/// Runs one scenario to completion and returns its summary.
///
/// ```no_run
/// use piezogait::run::{RunOptions, run, shipped};
///
/// let s = shipped::load("saa-mems", &["plant.iterations=20".to_owned()])?;
/// let r = run(&s, &RunOptions::into_dir("out/saa-mems".into()).with_in_process(true))?;
/// println!("{} in {}", r.trajectory_hash(), r.dir.display());
/// # Ok::<(), anyhow::Error>(())
/// ```
pub fn run(s: &Scenario, opts: &RunOptions) -> Result<RunResult> {
    let run_id = new_run_id(&s.name);
    let staging = Staging::inside(&opts.out, &run_id)?
        .replacing(earlier_run_file)
        .skipping(scratch_file);
    let summary = run_staged(s, opts, &run_id, staging.dir())?;
    let dir = staging.commit()?;
    Ok(RunResult { dir, summary })
}

fn run_staged(
    s: &Scenario,
    opts: &RunOptions,
    run_id: &str,
    dir: &Path,
) -> Result<serde_json::Value> {
    let h = hosts(s, run_id, opts);
    std::fs::write(dir.join("scenario.toml"), &s.resolved_toml)?;
    let started = Instant::now();
    let processes = if opts.in_process {
        inproc::run(&h, dir)?
    } else {
        procs::run_processes(&h, dir)?
    };
    let wall = started.elapsed().as_secs_f64();
    // Per-iteration records feed the robot's convergence report and plots; joint runs
    // (sweeps of hundreds of runs) need neither, so they skip the read.
    let records = if h.plant.plant.is_robot() {
        reconverge::read_records(dir, h.run.controller_procs())?
    } else {
        Default::default()
    };
    let summary = summary::merge(s, &h.run, dir, processes, opts.in_process, wall, &records)?;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_vec_pretty(&summary)?,
    )?;
    iterations::merge_csv(dir, h.run.controller_procs())?;
    if h.plant.plant.is_robot() {
        robot_plots::write(dir, &summary, &records)?;
    }
    Ok(summary)
}
