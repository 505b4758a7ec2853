//! `piezogait bench robot`: µs per physics step and real-time factor of the full
//! co-simulation (plant, controller and monitor processes over iceoryx2, joint models, SAA
//! controllers) for several leg counts, next to the same robot stepped by rapier alone
//! ([`plant_proc::robot::RobotBody::step_bare`]: no joint models, controllers or IPC), both
//! measured in the same run on the same scenario.
//!
//! The co-simulation's figure is the plant's rendezvous-loop wall time divided by its
//! physics steps, so process start-up and result writing are not counted. The bare run
//! replays the co-simulation's applied switching edges (`edges.csv`) as motor targets held
//! over each step, so rapier sees the same gait and the same contacts (a standing robot,
//! all six feet down, costs more per step than a walking one).
//!
//! A second bare figure touches every joint each step: any mutable access to a rapier joint
//! makes rapier re-assemble its joint solver, which the exact coupling's per-step motor
//! targets cause and held targets do not; it is the floor for the exact coupling.
//!
//! Each row also reports the joint fidelity at the step used
//! ([`plant_proc::robot::fidelity`]: one joint driven alone, body pinned, 2 ms on-off
//! sequence, max |θ − θ_(3.58)|) for the lift and for the swing with the lift held.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use plant_proc::robot::fidelity::{self, FidelityCase};
use plant_proc::robot::{RobotBody, params};
use serde::Serialize;

use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;

/// The flags of `piezogait bench robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// Leg counts to measure (even, 2..=48, the leg cap `ipc_types::MAX_LEGS`).
    #[arg(long, value_delimiter = ',', default_value = "6,12,24,32")]
    pub legs: Vec<usize>,
    /// Simulated time per measurement (s).
    #[arg(long, default_value_t = 0.4)]
    pub sim_s: f64,
    /// Scenario whose robot, gait and controllers are measured.
    #[arg(long, default_value = "hexapod-tripod-flat")]
    pub scenario: String,
    /// Run the co-simulation as threads (`--in-process`) instead of processes.
    #[arg(long)]
    pub in_process: bool,
    /// Scenario overrides, e.g. --set plant.robot.dt_ns=20000 --set
    /// plant.robot.solver_substeps=4 (the earlier 20 µs / 4-substep physics step) or --set
    /// plant.robot.coupling=averaged.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Where to write the JSON report.
    #[arg(long, default_value = "out/bench-robot.json")]
    pub out: PathBuf,
}

#[derive(Debug, Serialize)]
struct Row {
    legs: usize,
    dt_us: f64,
    physics_steps: u64,
    bare_us_per_step: f64,
    /// Bare rapier with every joint touched each step (what changing motor targets cost
    /// rapier: a joint-solver re-assembly per step).
    bare_touched_us_per_step: f64,
    cosim_us_per_step: f64,
    /// Co-simulation cost over bare rapier's.
    ratio: f64,
    /// Simulated over wall time of the co-simulation's loop (1 = real time).
    realtime_factor: f64,
    bare_realtime_factor: f64,
    us_per_leg_per_step: f64,
    solver_substeps: usize,
    coupling: plant_proc::robot::CouplingKind,
    /// Joint fidelity at this step (rad): the lift, and the swing with the lift held.
    fidelity_lift_rad: f64,
    fidelity_swing_rad: f64,
    /// The same run with `run.frames_hz = 0` (no frames for viewers), µs per step, and what
    /// the frames (on by default) cost: co-simulation µs/step with them over without, − 1.
    frames_off_us_per_step: f64,
    frames_cost: f64,
}

/// `piezogait bench robot`: every leg count measured, printed and written to `--out`.
pub fn command(a: &RobotArgs) -> Result<()> {
    if !(a.sim_s.is_finite() && (0.01..=60.0).contains(&a.sim_s)) {
        bail!("--sim-s {}: allowed [0.01, 60] s", a.sim_s);
    }
    if let Some(n) = a.legs.iter().find(|n| !params::legs_allowed(**n)) {
        bail!(
            "--legs {n}: allowed even numbers in 2..={}",
            params::MAX_ROBOT_LEGS
        );
    }
    // The inner runs' progress would interleave with the rows.
    crate::run::launch::live::silence();
    let host = super::Host::start();
    let mut rows = Vec::new();
    for &legs in &a.legs {
        let row = measure(a, legs)?;
        eprintln!(
            "  {:>2} legs: co-simulation {:7.1} µs/step ({:.2}× real time), bare rapier {:7.1} µs/step, ratio {:.2}, joint fidelity {:.1e} / {:.1e} rad, frames cost {:+.1} %",
            row.legs,
            row.cosim_us_per_step,
            row.realtime_factor,
            row.bare_us_per_step,
            row.ratio,
            row.fidelity_lift_rad,
            row.fidelity_swing_rad,
            row.frames_cost * 100.0
        );
        rows.push(row);
    }
    print_table(&rows);
    let host = host.finish();
    let warning = host.load_warning();
    if let Some(w) = &warning {
        crate::say::tellln!("{w}");
    }
    let report = serde_json::json!({
        "host": host,
        "load_warning": warning,
        "scenario": a.scenario,
        "sim_s": a.sim_s,
        "mode": if a.in_process { "in-process" } else { "multi-process" },
        "sets": a.sets,
        "rows": rows,
    });
    crate::staging::write_file(&a.out, &serde_json::to_vec_pretty(&report)?)?;
    println!("report: {}", a.out.display());
    Ok(())
}

fn measure(a: &RobotArgs, legs: usize) -> Result<Row> {
    let probe = crate::run::scenario::load(&a.scenario, &a.sets)?;
    if !probe.plant.is_robot() {
        bail!(
            "--scenario {}: not a robot scenario (plant.model = \"robot\")",
            a.scenario
        );
    }
    let iterations = (a.sim_s / probe.plant.step_period_s).ceil().max(1.0) as u64;
    let mut sets = a.sets.clone();
    sets.extend([
        format!("plant.legs={legs}"),
        format!("plant.iterations={iterations}"),
    ]);
    let s = crate::run::scenario::load(&a.scenario, &sets)?;
    let out = crate::staging::scratch_dir("bench-robot");
    let opts = RunOptions::into_dir(out.clone()).with_in_process(a.in_process);
    let r = run(&s, &opts);
    let frames_off = frames_off_us_per_step(&sets, a);
    let edges = r
        .as_ref()
        .ok()
        .map(|r| read_edges(&r.dir.join("edges.csv")));
    let _ = std::fs::remove_dir_all(&out);
    let summary = r?.summary;
    let edges = edges.transpose()?.unwrap_or_default();
    let steps = summary["physics_steps"].as_u64().unwrap_or(0).max(1);
    let wall = summary["plant_loop_wall_s"].as_f64().unwrap_or(f64::NAN);
    let sim = summary["sim_time_s"].as_f64().unwrap_or(f64::NAN);
    let cosim = wall * 1e6 / steps as f64;

    let params = s.plant.robot_params();
    let preset = s.plant.preset()?;
    let bare_us = |touch: bool| -> Result<f64> {
        let mut levels = EdgeReplay::new(edges.clone());
        let mut body = RobotBody::new(&params, &preset, s.run.seed)?;
        let started = Instant::now();
        body.step_bare(steps, touch, &mut |leg, joint, t| {
            levels.level(leg, joint, t)
        });
        Ok(started.elapsed().as_secs_f64() * 1e6 / steps as f64)
    };
    let bare = bare_us(false)?;
    let bare_touched = bare_us(true)?;
    let dt_us = params.dt_ns as f64 * 1e-3;
    let frames_off = frames_off?;
    let fidelity = |case| fidelity::measure(&params, &preset, case).map(|f| f.max_error_rad);
    Ok(Row {
        legs,
        dt_us,
        physics_steps: steps,
        bare_us_per_step: bare,
        bare_touched_us_per_step: bare_touched,
        cosim_us_per_step: cosim,
        ratio: cosim / bare,
        realtime_factor: sim / wall,
        bare_realtime_factor: dt_us / bare,
        us_per_leg_per_step: cosim / legs as f64,
        solver_substeps: params.solver_substeps,
        coupling: params.coupling,
        fidelity_lift_rad: fidelity(FidelityCase::Lift)?,
        fidelity_swing_rad: fidelity(FidelityCase::SwingLiftHeld)?,
        frames_off_us_per_step: frames_off,
        frames_cost: cosim / frames_off - 1.0,
    })
}

/// µs per physics step of the same run without frames (`run.frames_hz = 0`), into `out`.
fn frames_off_us_per_step(sets: &[String], a: &RobotArgs) -> Result<f64> {
    let mut sets = sets.to_vec();
    sets.push("run.frames_hz=0".to_owned());
    let s = crate::run::scenario::load(&a.scenario, &sets)?;
    let off = crate::staging::scratch_dir("bench-robot-noframes");
    let r = run(
        &s,
        &RunOptions::into_dir(off.clone()).with_in_process(a.in_process),
    );
    let _ = std::fs::remove_dir_all(&off);
    let summary = r?.summary;
    let steps = summary["physics_steps"].as_u64().unwrap_or(0).max(1);
    let wall = summary["plant_loop_wall_s"].as_f64().unwrap_or(f64::NAN);
    Ok(wall * 1e6 / steps as f64)
}

/// (time s, leg, joint index, level) from a run's `edges.csv` (columns found by name).
fn read_edges(path: &std::path::Path) -> Result<Vec<(f64, usize, usize, f64)>> {
    use crate::csv_columns::{Header, numbers};
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {path:?}"))?;
    let file = path.display().to_string();
    let cols = Header::of(&text).require_all(&file, ["time_s", "leg", "joint_index", "level"])?;
    (text.lines().enumerate().skip(1))
        .map(|(n, l)| {
            let [t, leg, joint, level] =
                numbers(l, cols).with_context(|| format!("{file} line {}", n + 1))?;
            Ok((t, leg as usize, joint as usize, level))
        })
        .collect()
}

/// The input level of each joint at increasing times, from a time-ordered edge list.
struct EdgeReplay {
    edges: std::collections::HashMap<(usize, usize), Vec<(f64, f64)>>,
    cursor: std::collections::HashMap<(usize, usize), usize>,
}

impl EdgeReplay {
    fn new(list: Vec<(f64, usize, usize, f64)>) -> Self {
        let mut edges: std::collections::HashMap<_, Vec<_>> = Default::default();
        for (t, l, j, v) in list {
            edges.entry((l, j)).or_default().push((t, v));
        }
        EdgeReplay {
            edges,
            cursor: Default::default(),
        }
    }

    fn level(&mut self, leg: usize, joint: usize, t: f64) -> f64 {
        let Some(e) = self.edges.get(&(leg, joint)) else {
            return 0.0;
        };
        let c = self.cursor.entry((leg, joint)).or_insert(0);
        while *c < e.len() && e[*c].0 <= t {
            *c += 1;
        }
        if *c == 0 { 0.0 } else { e[*c - 1].1 }
    }
}

fn print_table(rows: &[Row]) {
    println!(
        "| legs | dt (µs) / substeps | co-simulation µs/step | bare rapier µs/step (joints touched) | ratio | real-time factor | µs/leg/step | fidelity lift / swing (rad) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {:.0} / {} | {:.1} | {:.1} ({:.1}) | {:.2} | {:.2} | {:.1} | {:.1e} / {:.1e} |",
            r.legs,
            r.dt_us,
            r.solver_substeps,
            r.cosim_us_per_step,
            r.bare_us_per_step,
            r.bare_touched_us_per_step,
            r.ratio,
            r.realtime_factor,
            r.us_per_leg_per_step,
            r.fidelity_lift_rad,
            r.fidelity_swing_rad
        );
    }
}
