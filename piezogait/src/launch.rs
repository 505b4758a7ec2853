//! `piezogait run`: makes the run id, stages the output directory, starts the plant, the
//! controller processes and the monitor (or their threads with `--in-process`), supervises
//! them, and merges their results into `summary.json`.
//!
//! Nothing is half-written: children write into `DIR/.partial-<run-id>/`, which is moved into
//! place only when every process succeeded, and removed otherwise.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use controller_proc::host::ControllerHost;
use iceoryx2::prelude::ipc;
use ipc_types::run::RunParams;
use ipc_types::transport::iox;
use monitor::host::MonitorHost;
use plant_proc::host::PlantHost;

use crate::procs::{self, Child, Role};
use crate::scenario::Scenario;
use crate::summary::{self, ProcessInfo};

/// Options of one run beyond the scenario.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    pub in_process: bool,
    /// Debug: controllers sleep a random 0..=N µs before answering.
    pub jitter_us: u64,
    /// Paced mode: simulated seconds per wall second (`--realtime`).
    pub realtime: Option<f64>,
}

impl RunOptions {
    /// A plain multi-process run into `out`.
    pub fn into_dir(out: PathBuf) -> Self {
        RunOptions {
            out,
            in_process: false,
            jitter_us: 0,
            realtime: None,
        }
    }
}

/// A finished run: where its results are and the summary written there.
pub struct RunResult {
    pub dir: PathBuf,
    pub summary: serde_json::Value,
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

/// The staging directory and whether the output directory was created by this run.
pub struct Staging {
    pub out: PathBuf,
    pub dir: PathBuf,
    created_out: bool,
}

impl Staging {
    pub fn new(out: &Path, run_id: &str) -> Result<Staging> {
        let created_out = !out.exists();
        std::fs::create_dir_all(out).with_context(|| format!("creating {out:?}"))?;
        let dir = out.join(format!(".partial-{run_id}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {dir:?}"))?;
        Ok(Staging {
            out: out.to_owned(),
            dir,
            created_out,
        })
    }

    /// Moves every staged file into the output directory, first removing what an earlier
    /// run left there (its files would otherwise mix with this run's).
    pub fn commit(self) -> Result<PathBuf> {
        for entry in std::fs::read_dir(&self.out)? {
            let entry = entry?;
            let n = entry.file_name().to_string_lossy().into_owned();
            let ours = n == "summary.json"
                || n == "plant.json"
                || n == "monitor.json"
                || n == "scenario.toml"
                || n.ends_with(".csv")
                || n.ends_with(".stderr")
                || (n.starts_with("controller-") && n.ends_with(".json"));
            if ours && entry.path().is_file() {
                std::fs::remove_file(entry.path())?;
            }
        }
        for entry in std::fs::read_dir(&self.dir)? {
            let entry = entry?;
            let name = entry.file_name();
            let n = name.to_string_lossy();
            let keep = !n.ends_with(".host.json") && !n.starts_with("live.json");
            if keep {
                std::fs::rename(entry.path(), self.out.join(&name))?;
            }
        }
        std::fs::remove_dir_all(&self.dir)?;
        Ok(self.out)
    }

    /// Removes everything this run wrote.
    pub fn abandon(self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        if self.created_out {
            let _ = std::fs::remove_dir(&self.out);
        }
    }
}

/// Host configurations of every process of the run.
pub struct Hosts {
    pub run: RunParams,
    pub plant: PlantHost,
    pub controllers: Vec<ControllerHost>,
    pub monitor: MonitorHost,
}

pub fn hosts(s: &Scenario, run_id: &str, opts: &RunOptions) -> Hosts {
    let legs = s.plant.legs;
    // A paced plant may hold a rendezvous back by up to a step's wall time.
    let paced_wait_s = opts.realtime.map_or(0.0, |f| s.plant.step_period_s / f);
    let run = RunParams {
        run_id: run_id.to_owned(),
        seed: s.run.seed,
        wait: s.run.wait,
        timeout_s: s.run.timeout_s + paced_wait_s,
        legs,
        joints_per_leg: s.plant.joints_per_leg(),
        leg_host: RunParams::hosts(legs, s.run.legs_per_process),
        jitter_us: opts.jitter_us,
        realtime: opts.realtime,
    };
    let nominal = s.nominal();
    let controllers = (0..run.controller_procs())
        .map(|p| ControllerHost {
            controller_toml: s.controller_toml.clone(),
            joint_controller_toml: s.joint_controller_toml.clone(),
            nominal: nominal.clone(),
            run: run.clone(),
            proc_index: p,
        })
        .collect();
    Hosts {
        plant: PlantHost {
            plant: s.plant.clone(),
            run: run.clone(),
        },
        controllers,
        monitor: MonitorHost {
            power: monitor::config::PowerConfig {
                // (2.1a) averages over one motion: the plant's iteration period.
                analog_motion_period_s: s.plant.step_period_s,
                ..s.monitor
            },
            run: run.clone(),
        },
        run,
    }
}

/// Runs one scenario to completion.
pub fn run(s: &Scenario, opts: &RunOptions) -> Result<RunResult> {
    let run_id = new_run_id(&s.name);
    let staging = Staging::new(&opts.out, &run_id)?;
    match run_staged(s, opts, &run_id, &staging.dir) {
        Ok(summary) => {
            let dir = staging.commit()?;
            Ok(RunResult { dir, summary })
        }
        Err(e) => {
            staging.abandon();
            Err(e)
        }
    }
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
        crate::inproc::run(&h, dir)?
    } else {
        run_processes(&h, dir)?
    };
    let wall = started.elapsed().as_secs_f64();
    // Per-iteration records feed the robot's convergence report and plots; joint runs
    // (sweeps of hundreds of runs) need neither, so they skip the read.
    let records = if h.plant.plant.is_robot() {
        crate::reconverge::read_records(dir, h.run.controller_procs())?
    } else {
        Default::default()
    };
    let summary = summary::merge(s, &h.run, dir, processes, opts.in_process, wall, &records)?;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_vec_pretty(&summary)?,
    )?;
    crate::iterations::merge_csv(dir, h.run.controller_procs())?;
    if h.plant.plant.is_robot() {
        crate::robot_plots::write(dir, &summary, &records)?;
    }
    Ok(summary)
}

fn run_processes(h: &Hosts, dir: &Path) -> Result<Vec<ProcessInfo>> {
    if h.plant.plant.is_robot() {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "piezogait: run {} started (inject: piezogait inject --run {} friction 0.3)",
            h.run.run_id,
            h.run.run_id
        );
    }
    iox::quiet_logs();
    iox::cleanup_dead_nodes::<ipc::Service>();
    let write = |name: &str, v: &dyn erased_json::Json| -> Result<PathBuf> {
        let p = dir.join(name);
        std::fs::write(&p, v.to_json()?)?;
        Ok(p)
    };
    let mut children: Vec<Child> = Vec::new();
    let spawned = (|| -> Result<()> {
        let p = write("monitor.host.json", &h.monitor)?;
        children.push(procs::spawn(Role::Monitor, vec![], &p, dir)?);
        for (i, c) in h.controllers.iter().enumerate() {
            let p = write(&format!("controller-{i}.host.json"), c)?;
            children.push(procs::spawn(
                Role::Controller(i),
                h.run.legs_of(i),
                &p,
                dir,
            )?);
        }
        let p = write("plant.host.json", &h.plant)?;
        children.push(procs::spawn(
            Role::Plant,
            (0..h.run.legs).collect(),
            &p,
            dir,
        )?);
        Ok(())
    })();
    if let Err(e) = spawned {
        procs::kill_all(&mut children);
        iox::cleanup_dead_nodes::<ipc::Service>();
        return Err(e);
    }
    let infos = children.iter().map(Child::info).collect();
    let total_s = h.plant.plant.iterations as f64 * h.plant.plant.step_period_s;
    let mut view = crate::live::Viewer::new(dir, total_s);
    let supervised = procs::supervise(&mut children, &mut || view.tick());
    view.finish();
    supervised?;
    let left = iox::services_of_run::<ipc::Service>(&h.run.run_id);
    if !left.is_empty() {
        iox::cleanup_dead_nodes::<ipc::Service>();
        bail!("the run left iceoryx2 services behind: {left:?}");
    }
    Ok(infos)
}

/// Serialising the three host types through one closure.
mod erased_json {
    pub trait Json {
        fn to_json(&self) -> anyhow::Result<Vec<u8>>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> anyhow::Result<Vec<u8>> {
            Ok(serde_json::to_vec_pretty(self)?)
        }
    }
}
