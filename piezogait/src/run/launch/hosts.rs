//! What every process of a run is given: the run's options ([`RunOptions`]) and, from them
//! and the scenario, the host configuration of the plant, each controller process and the
//! monitor ([`Hosts`]). Both ways of running them, processes ([`crate::run::launch::procs`]) and
//! threads ([`crate::run::launch::inproc`]), start from the same [`Hosts`].

use std::path::PathBuf;

use controller_proc::host::ControllerHost;
use ipc_types::run::RunParams;
use monitor::host::MonitorHost;
use plant_proc::host::PlantHost;

use crate::run::scenario::Scenario;

/// Where a run's results go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutDir {
    /// Directly into this directory (`--out DIR`): created if missing; if it exists, it may
    /// hold an earlier run (whose files this run replaces) but no file of a run's kind that
    /// piezogait did not write.
    Exactly(PathBuf),
    /// A new directory `parent/<run-id>/` (the default: `out/<scenario>/<run-id>/`), with
    /// `parent/latest` pointing at it when `latest` is set.
    NewRunIn { parent: PathBuf, latest: bool },
}

/// Options of one run beyond the scenario.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Where `summary.json` and the rest go.
    pub out: OutDir,
    /// Threads joined by channels instead of processes over iceoryx2 (`--in-process`).
    pub in_process: bool,
    /// Debug: controllers sleep a random 0..=N µs before answering.
    pub jitter_us: u64,
    /// Paced mode: simulated seconds per wall second (`--realtime`).
    pub realtime: Option<f64>,
    /// Robot runs: write the preview animation `preview.png` from `frames.csv` (default).
    pub preview: bool,
    /// Robot runs: stream the frames to a rerun viewer while the run goes (`--view`).
    pub view: bool,
    /// Say on stderr, when a run that allows injection starts, how to inject into it: only
    /// `piezogait run` without `-q` does (a benchmark's or replay's runs cannot be reached
    /// by hand in time, and a script asked for quiet).
    pub inject_hint: bool,
    /// Draw a joint run's response plot (`response.png/.svg`): `piezogait run` does; the
    /// hundreds of runs of a sweep or an analysis do not spend the time.
    pub response_plot: bool,
}

impl RunOptions {
    /// A plain multi-process run with its results directly in `out`.
    pub fn into_dir(out: PathBuf) -> Self {
        RunOptions {
            out: OutDir::Exactly(out),
            in_process: false,
            jitter_us: 0,
            realtime: None,
            preview: true,
            view: false,
            inject_hint: false,
            response_plot: false,
        }
    }

    /// The same options, as threads (`true`) or processes (`false`).
    pub fn with_in_process(self, in_process: bool) -> Self {
        RunOptions { in_process, ..self }
    }
}

/// Host configurations of every process of the run.
pub struct Hosts {
    pub run: RunParams,
    pub plant: PlantHost,
    pub controllers: Vec<ControllerHost>,
    pub monitor: MonitorHost,
    /// The program every controller process runs instead of `piezogait-controller`, and the
    /// directory a relative one starts from (`controller.kind = "external"`).
    pub external: Option<(Vec<String>, Option<PathBuf>)>,
}

/// The host configuration of every process of run `run_id` of scenario `s`.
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
        // Threads have no injection service; a process run opens one only if allowed.
        allow_inject: s.run.allow_inject && !opts.in_process,
        frames_hz: s.run.frames_hz,
        view: opts.view,
        placement: crate::run::scenario::checks::placement(&s.run),
        robot: s.plant.is_robot(),
        output_unit: s.output_unit(),
    };
    let nominal = s.nominal();
    let controllers = (0..run.controller_procs())
        .map(|p| ControllerHost {
            controller: s.controller.clone(),
            joint_controllers: s.joint_configs.clone(),
            nominal: nominal.clone(),
            run: run.clone(),
            proc_index: p,
            external: s
                .external
                .as_ref()
                .map(|e| e.params.clone())
                .unwrap_or_default(),
            external_seeds: external_seeds(s, &run, p),
        })
        .collect();
    Hosts {
        plant: PlantHost {
            plant: s.plant.clone(),
            run: run.clone(),
            latency: s.latency.clone(),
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
        external: (s.external.as_ref()).map(|e| (e.command.clone(), s.base_dir.clone())),
        run,
    }
}

/// Each joint's controller seed of the legs process `p` hosts, for an external program.
fn external_seeds(s: &Scenario, run: &RunParams, p: usize) -> Vec<Vec<u64>> {
    if s.external.is_none() {
        return Vec::new();
    }
    let seed = |leg: usize, j: usize| models::seed::controller_seed(run.seed, leg as u32, j as u32);
    (run.legs_of(p).into_iter())
        .map(|leg| (0..run.joints_per_leg).map(|j| seed(leg, j)).collect())
        .collect()
}
