//! One run end to end: makes the run id, stages the output directory, starts the plant, the
//! controller processes and the monitor (or their threads with `--in-process`), and merges
//! their results into `summary.json`.
//!
//! Nothing is half-written: children write into a staging directory (`.partial-<run-id>/`)
//! whose files reach the output directory only when every process succeeded and the result
//! was accepted, and which is removed otherwise ([`Staging`]).

pub mod hosts;
pub mod inproc;
pub mod live;
pub mod procs;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use crate::run::launch::hosts::{OutDir, RunOptions, hosts};
use crate::run::output::{iterations, joint_plots, reconverge, robot_plots, summary};
use crate::run::scenario::Scenario;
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
    let name: String = safe_component(scenario)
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

/// The kinds of file a run writes: in a `--out` directory, a file of one of these kinds that
/// piezogait did not write refuses the run (it would be replaced).
fn run_file(n: &str) -> bool {
    n == "summary.json"
        || n == "plant.json"
        || n == "monitor.json"
        || n == "scenario.toml"
        || n.ends_with(".csv")
        || n.ends_with(".stderr")
        || n.ends_with(".png")
        || n.ends_with(".svg")
        || (n.starts_with("controller-") && n.ends_with(".json"))
}

/// A scenario name as one safe path component (`out/<this>/<run-id>/`): ASCII letters,
/// digits, `-`, `_` and inner dots; anything else becomes `-`, leading dots and dashes go
/// (so never `.`, `..` or a hidden name), at most 64 characters, `unnamed` if nothing is left.
pub fn safe_component(name: &str) -> String {
    let mapped: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '-'
            }
        })
        .collect();
    let s: String = mapped
        .trim_start_matches(['.', '-'])
        .chars()
        .take(64)
        .collect();
    if s.is_empty() {
        "unnamed".to_owned()
    } else {
        s
    }
}

/// The processes' host files and the monitor's live view: scratch, not results.
fn scratch_file(n: &str) -> bool {
    n.ends_with(".host.json") || n.starts_with("live.json")
}

/// Runs one scenario to completion and returns its summary.
///
/// ```no_run
/// use piezogait::run::{RunOptions, run};
///
/// let s = piezogait::run::scenario::load("saa-mems", &["plant.iterations=20".to_owned()])?;
/// let r = run(&s, &RunOptions::into_dir("out/saa-mems".into()).with_in_process(true))?;
/// println!("{} in {}", r.trajectory_hash(), r.dir.display());
/// # Ok::<(), anyhow::Error>(())
/// ```
pub fn run(s: &Scenario, opts: &RunOptions) -> Result<RunResult> {
    run_accepted(s, opts, |_| Ok(()))
}

/// [`run`], committing the results only if `accept` accepts the summary (replay: only a run
/// with the original's trajectory hash); otherwise nothing is left and `accept`'s error is
/// returned.
pub fn run_accepted(
    s: &Scenario,
    opts: &RunOptions,
    accept: impl FnOnce(&serde_json::Value) -> Result<()>,
) -> Result<RunResult> {
    if opts.in_process {
        crate::run::scenario::external::refuse_in_process(s.external.as_ref())?;
    }
    let run_id = new_run_id(&s.name);
    let staging = match &opts.out {
        OutDir::Exactly(dir) => Staging::inside(dir, &run_id, run_file)?,
        OutDir::NewRunIn { parent, latest } => Staging::new_run(parent, &run_id, *latest)?,
    }
    .skipping(scratch_file);
    let summary = run_staged(s, opts, &run_id, staging.dir())?;
    accept(&summary)?;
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
    write(&dir.join("scenario.toml"), s.resolved_toml.as_bytes())?;
    let forwarder = live_view(s, opts, run_id, dir)?;
    let started = Instant::now();
    if opts.inject_hint && h.run.allow_inject {
        crate::say::tellln!(
            "piezogait: run {run_id} started; disturb it while it runs with e.g. `piezogait \
             inject --run {run_id} friction 0.3` (see `piezogait inject --help`)"
        );
    }
    let processes = if opts.in_process {
        inproc::run(&h, dir)
    } else {
        procs::run_processes(&h, dir, s.run.stderr_limit_bytes)
    };
    let wall = started.elapsed().as_secs_f64();
    if let Some(f) = forwarder {
        f.finish(crate::view::live::FINISH_WITHIN);
    }
    let processes = processes?;
    remove_empty_logs(dir)?;
    // Per-iteration records feed the robot's convergence report and plots; joint runs
    // (sweeps of hundreds of runs) need neither, so they skip the read.
    let records = if h.plant.plant.is_robot() {
        reconverge::read_records(dir, h.run.controller_procs())?
    } else {
        Default::default()
    };
    let summary = summary::merge(s, &h.run, dir, processes, opts.in_process, wall, &records)?;
    write(
        &dir.join("summary.json"),
        &serde_json::to_vec_pretty(&summary)?,
    )?;
    iterations::merge_csv(dir, h.run.controller_procs())?;
    if h.plant.plant.is_robot() {
        robot_plots::write(dir, &summary, &records, s.joint_tolerances())?;
        if opts.preview {
            crate::view::preview::write_for_run(dir)?;
        }
    } else if let Some(Err(e)) = opts.response_plot.then(|| joint_plots::write(dir, s)) {
        // A figure the run could not draw (a custom preset) does not fail the run.
        crate::say::tellln!("warning: response plot not written: {e:#}");
    }
    Ok(summary)
}

/// `--view`: the live forwarder, started before the run's processes (robot, multi-process).
fn live_view(
    s: &Scenario,
    opts: &RunOptions,
    run_id: &str,
    dir: &Path,
) -> Result<Option<crate::view::live::Forwarder>> {
    if !opts.view {
        return Ok(None);
    }
    if opts.in_process || !s.plant.is_robot() || s.run.frames_hz <= 0.0 {
        anyhow::bail!(
            "--view: allowed only for a multi-process robot run with frames (not \
             --in-process, plant.model = \"robot\", run.frames_hz > 0)"
        );
    }
    crate::view::live::start(run_id, dir).map(Some)
}

/// Removes the `<role>.stderr` logs of processes that wrote nothing on stderr: an empty
/// file tells a reader nothing and hides the ones that matter.
fn remove_empty_logs(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let e = e?;
        let empty = e.metadata().is_ok_and(|m| m.is_file() && m.len() == 0);
        if empty && e.file_name().to_string_lossy().ends_with(".stderr") {
            std::fs::remove_file(e.path())
                .with_context(|| format!("removing {}", e.path().display()))?;
        }
    }
    Ok(())
}

/// Writes a file, the error naming its path (a full disk says which file it could not write).
fn write(p: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(p, bytes).with_context(|| format!("writing {}", p.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_names_become_one_safe_path_component() {
        for (name, want) in [
            ("saa-mems", "saa-mems"),
            ("../../victim", "victim"),
            ("/tmp/abs", "tmp-abs"),
            ("", "unnamed"),
            ("..", "unnamed"),
            (".hidden", "hidden"),
            ("a b/c", "a-b-c"),
        ] {
            assert_eq!(safe_component(name), want, "{name:?}");
        }
        assert_eq!(safe_component(&"x".repeat(100)).len(), 64);
        assert!(new_run_id("../../victim").starts_with("victim-"));
    }
}
