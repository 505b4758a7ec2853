//! `summary.json`: the run's machine-readable result, merged from what the plant, the
//! controllers and the monitor wrote. Field names are a contract: every field, with its unit,
//! is described in `schemas/summary.schema.json` (draft 2020-12, tested against every shipped
//! scenario); a rename needs a new [`SCHEMA_VERSION`].
//!
//! Version 2 (issue 17): no field twice (v1 had `power.energy_uJ` and `power.energy_uj`,
//! `power.legs` and `power.per_leg`, `power.battery` beside `power.budget`), `power.total_uW`
//! and `power.energy_uJ` are numbers, per-component values sit under `components`, and the
//! per-iteration energy series left the summary: it is `power.csv` ([`energy_series`]).
//!
//! Version 3 (issue 25): `robot.cost_of_transport` is E / (g·∫ m(t)·|v(t)| dt) with the
//! scenario's g ([`cost_of_transport`]); version 2 divided by the final mass × 9.81 × the
//! displacement.

use std::path::Path;

use crate::csv_columns::{Header, numbers};
use crate::run::output::reconverge;
use anyhow::{Context, Result, bail};
use controller_proc::host::{ControllerReport, LegResult};
use ipc_types::run::RunParams;
use monitor::host::MonitorSummary;
use plant_proc::summary::PlantSummary;
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::run::scenario::Scenario;

/// Version of the `summary.json` layout.
pub const SCHEMA_VERSION: u32 = 3;

/// One process of the run (`processes[]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ProcessInfo {
    pub role: String,
    pub legs: Vec<usize>,
    pub pid: u32,
    /// Peak resident memory of the process (its own `VmHWM`), KiB (`--in-process`: the
    /// launcher's, shared by every role); None if unknown.
    pub peak_rss_kib: Option<u64>,
}

fn read<T: for<'de> Deserialize<'de>>(dir: &Path, name: &str) -> Result<T> {
    let p = dir.join(name);
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {p:?}"))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {p:?}"))
}

/// Merges `plant.json`, `monitor.json` and every `controller-<p>.json` in `dir` into the
/// summary; fails if the monitor and the plant disagree on the hash or the message counts.
pub fn merge(
    s: &Scenario,
    run: &RunParams,
    dir: &Path,
    processes: Vec<ProcessInfo>,
    in_process: bool,
    wall_time_s: f64,
    records: &reconverge::Records,
) -> Result<serde_json::Value> {
    let plant: PlantSummary = read(dir, "plant.json")?;
    let mon: MonitorSummary = read(dir, "monitor.json")?;
    let mut legs: Vec<LegResult> = Vec::new();
    let mut controller_rss = Vec::new();
    for p in 0..run.controller_procs() {
        let c: ControllerReport = read(dir, &format!("controller-{p}.json"))?;
        legs.extend(c.legs);
        controller_rss.push(c.peak_rss_kib);
    }
    let mut processes = processes;
    let mut controllers = controller_rss.into_iter();
    for info in &mut processes {
        // Each process reports its own peak (see ipc_types::run::peak_rss_kib).
        info.peak_rss_kib = match info.role.as_str() {
            "plant" => plant.peak_rss_kib,
            "monitor" => mon.peak_rss_kib,
            _ => controllers.next().flatten(),
        };
    }
    legs.sort_by_key(|l| l.leg);
    if mon.plant_trajectory_hash != plant.trajectory_hash {
        bail!(
            "the monitor saw trajectory hash {} but the plant reported {}",
            mon.plant_trajectory_hash,
            plant.trajectory_hash
        );
    }
    // Every stream the monitor reads must match what its sender counted.
    let mut lost = mon.lost_messages;
    let mut counts_match = true;
    for (name, got) in &mon.received {
        if let Some(sent) = plant.messages.get(name) {
            counts_match &= sent == got;
            lost += sent.saturating_sub(*got);
        }
    }
    if lost > 0 || !counts_match {
        bail!(
            "messages were lost: the monitor received {:?} but the plant sent {:?}",
            mon.received,
            plant.messages
        );
    }
    let prefix = format!("piezogait/{}/", run.run_id);
    let strip =
        |m: &std::collections::BTreeMap<String, u64>| -> std::collections::BTreeMap<String, u64> {
            m.iter()
                .map(|(k, v)| (k.strip_prefix(&prefix).unwrap_or(k).to_owned(), *v))
                .collect()
        };
    let legs = legs_section(s, &plant, &legs);
    Ok(json!({
        "schema_version": SCHEMA_VERSION,
        "run_id": run.run_id,
        "scenario": s.name,
        "seed": run.seed,
        "mode": if in_process { "in-process" } else { "multi-process" },
        "wait": run.wait,
        "controller": s.controller_kind(),
        "preset": s.plant.preset,
        "scenario_dir": scenario_dir(s),
        "processes": processes,
        "sim_time_s": plant.sim_time_s,
        "wall_time_s": wall_time_s,
        "realtime_factor": if wall_time_s > 0.0 { plant.sim_time_s / wall_time_s } else { 0.0 },
        "trajectory_hash": plant.trajectory_hash,
        "plant_loop_wall_s": plant.loop_wall_s,
        "realtime": plant.realtime,
        "physics_steps": plant.physics_steps,
        "us_per_physics_step": plant
            .physics_steps
            .filter(|n| *n > 0)
            .map(|n| plant.loop_wall_s * 1e6 / n as f64),
        "rendezvous_count": plant.rendezvous_count,
        "messages": strip(&plant.messages),
        "monitor_received": strip(&mon.received),
        "monitor_counts_match": counts_match,
        "lost_messages": lost,
        "ipc_round_trip_us": plant.ipc_round_trip_us,
        "edges": plant.edges,
        "samples": plant.samples,
        "legs": legs,
        "power": power_section(&mon.power),
        "robot": robot_section(&plant, &mon.power, run.legs, records, s.plant.robot_params().gravity_m_s2),
    }))
}

/// The absolute directory the scenario's relative paths (an external controller's
/// command) started from: its file's directory, or for a shipped scenario the working
/// directory; what `replay` resolves them against. None if it is not UTF-8.
pub fn scenario_dir(s: &Scenario) -> Option<String> {
    let dir = match s.base_dir.as_deref() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let abs = std::fs::canonicalize(dir).or_else(|_| std::path::absolute(dir));
    abs.ok()?.to_str().map(str::to_owned)
}

/// Each controller's leg results with what the plant applied to that leg: switches and
/// samples per iteration and, with a truth probe, the true final error.
fn legs_section(s: &Scenario, plant: &PlantSummary, legs: &[LegResult]) -> Vec<serde_json::Value> {
    legs.iter()
        .map(|l| {
            let mut v = serde_json::to_value(l).unwrap_or_default();
            if let Some(p) = plant.legs.iter().find(|p| p.leg == l.leg) {
                // Switches the plant actually applied, per iteration (truth, not intent).
                let per = p.edges as f64 / p.iterations.max(1) as f64;
                v["switches_per_iteration"] = json!(per);
                v["samples"] = json!(p.samples);
                v["samples_per_iteration"] = json!(p.samples as f64 / p.iterations.max(1) as f64);
                if let (Some(t), Some(r)) = (&p.truth_final, s.reference()) {
                    // The plant's ground truth at the probe instant of the last iteration.
                    v["truth_final"] = json!(t);
                    v["final_error_true"] = json!((t[0] - r).abs());
                }
            }
            v
        })
        .collect()
}

/// The cost of transport, dimensionless: electrical energy `energy_j` over the work of
/// carrying the robot's weight along its path, g·∫ m(t)·|v(t)| dt (`mass_path_kg_m`, see
/// [`plant_proc::summary::MassPath`]; `g_m_s2` the scenario's `plant.robot.gravity_m_s2`).
/// A payload added mid-run weighs only from then on. None if it has no finite value (no
/// motion, or no gravity).
pub fn cost_of_transport(energy_j: f64, g_m_s2: f64, mass_path_kg_m: f64) -> Option<f64> {
    Some(energy_j / (g_m_s2 * mass_path_kg_m)).filter(|c| c.is_finite())
}

/// `robot` {legs, distance_mm, speed_mm_s, heading_drift_deg, cost_of_transport, ...}; null
/// for joint runs ([`cost_of_transport`] with gravity `g_m_s2`). `convergence`: every joint
/// from the start; each disturbance carries its re-convergence (the slowest joint's
/// iterations and measurements, and every joint's; see [`crate::run::output::reconverge`]).
fn robot_section(
    plant: &PlantSummary,
    power: &monitor::ledger::PowerReport,
    legs: usize,
    records: &reconverge::Records,
    g_m_s2: f64,
) -> serde_json::Value {
    let Some(b) = &plant.body else {
        return serde_json::Value::Null;
    };
    let cot = cost_of_transport(power.energy_uj.total * 1e-6, g_m_s2, b.mass_path_kg_m);
    let clock = reconverge::IterationClock {
        period_s: plant.step_period_s,
        first_start_s: plant.legs.iter().map(|l| l.first_start_s).collect(),
    };
    let start = reconverge::from_start(records);
    let disturbances: Vec<serde_json::Value> = plant
        .disturbances
        .iter()
        .map(|(t, k)| {
            let joints = reconverge::after(records, &clock, *t);
            json!({
                "t_s": t,
                "kind": k,
                "reconverge_iterations": reconverge::slowest(&joints, |j| j.iterations),
                "reconverge_measurements": reconverge::slowest(&joints, |j| j.measurements),
                "joints": joints,
            })
        })
        .collect();
    json!({
        "legs": legs,
        "distance_mm": b.distance_m * 1e3,
        "forward_mm": b.forward_m * 1e3,
        "speed_mm_s": b.forward_m * 1e3 / plant.sim_time_s,
        "heading_drift_deg": b.heading_drift_deg,
        "height_change_um": b.height_change_m * 1e6,
        "mass_mg": b.mass_kg * 1e6,
        "cost_of_transport": cot,
        "converge_iterations": reconverge::slowest(&start, |j| j.iterations),
        "converge_measurements": reconverge::slowest(&start, |j| j.measurements),
        "convergence": start,
        "disturbances": disturbances,
    })
}

/// `power`: the monitor's ledger in µW and µJ, each quantity once (see the schema).
fn power_section(p: &monitor::ledger::PowerReport) -> serde_json::Value {
    use monitor::ledger::Components;
    let components = |avg_uw: &Components, energy_uj: &Components| {
        let one = |a: f64, e: f64| json!({ "average_uW": a, "energy_uJ": e });
        json!({
            "actuator": one(avg_uw.actuator, energy_uj.actuator),
            "driving": one(avg_uw.driving, energy_uj.driving),
            "sensing": one(avg_uw.sensing, energy_uj.sensing),
        })
    };
    let legs: Vec<serde_json::Value> = (p.legs.iter())
        .map(|l| {
            json!({
                "leg": l.leg,
                "total_uW": l.components_uw.total,
                "energy_uJ": l.energy_uj.total,
                "components": components(&l.components_uw, &l.energy_uj),
            })
        })
        .collect();
    let b = &p.battery;
    json!({
        "sim_time_s": p.sim_time_s,
        "total_uW": p.components_uw.total,
        "energy_uJ": p.energy_uj.total,
        "components": components(&p.components_uw, &p.energy_uj),
        "legs": legs,
        "budget": {
            "budget_uW": b.budget_uw,
            "margin_uW": b.margin_uw,
            "within_budget": b.within_budget,
            "battery_mWh": b.battery_j / 3.6,
            "projected_hours": b.projected_runtime_s.map(|s| s / 3600.0),
        },
        "counts": p.counts,
    })
}

/// Per leg, the electrical energy of all components over time, from `power.csv` in `dir`:
/// (simulation time s, cumulative energy µJ) at every iteration end (of any leg: robot legs
/// step at their own phases), one point per instant. For legs that all start together (joint
/// runs) entry k − 1 is the energy through iteration k.
pub fn energy_series(dir: &Path) -> Result<std::collections::BTreeMap<usize, Vec<(f64, f64)>>> {
    use std::io::BufRead;
    let path = dir.join("power.csv");
    let file = std::fs::File::open(&path).with_context(|| format!("reading {path:?}"))?;
    let mut series: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    let mut lines = std::io::BufReader::new(file).lines();
    let first = lines.next().transpose()?.unwrap_or_default();
    let h = Header::of(&first);
    let file = "power.csv";
    let c_part = h.require(file, "component")?;
    let cols = h.require_all(file, ["time_s", "leg", "energy_j"])?;
    for (n, line) in lines.enumerate() {
        let line = line.with_context(|| format!("reading {path:?}"))?;
        if line.split(',').nth(c_part) != Some("total") {
            continue;
        }
        let [t, leg, e] =
            numbers(&line, cols).with_context(|| format!("{path:?} line {}: {line:?}", n + 2))?;
        let leg = leg as usize;
        let points = series.entry(leg).or_default();
        if points.last().is_none_or(|p| p.0 != t) {
            points.push((t, e * 1e6));
        }
    }
    Ok(series)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25: 46.3 mg for the first 2 s, 66.3 mg for the last 1 s, at a steady 25 mm/s
    /// on Mars (g = 3.71): the weight carried is g·(46.3 mg·50 mm + 66.3 mg·25 mm), not
    /// the final mass × 9.81 × the distance.
    #[test]
    fn cost_of_transport_weighs_each_mass_over_its_path_under_the_scenarios_gravity() {
        let mut path = plant_proc::summary::MassPath::default();
        let v = 0.025;
        for k in 0..=300u64 {
            let t_ns = k * 10_000_000;
            // The payload lands at the rendezvous of t = 2 s.
            let m = if t_ns >= 2_000_000_000 {
                66.3e-6
            } else {
                46.3e-6
            };
            path.record(t_ns, m, v);
        }
        let want_path = 46.3e-6 * 0.050 + 66.3e-6 * 0.025;
        assert!((path.kg_m() - want_path).abs() < 1e-15, "{}", path.kg_m());
        let e = 5e-3;
        let cot = cost_of_transport(e, 3.71, path.kg_m()).unwrap();
        let want = e / (3.71 * want_path);
        assert!((cot - want).abs() < 1e-9 * want, "{cot} vs {want}");
        assert!(cot > e / (66.3e-6 * 9.81 * 0.075) * 2.0, "{cot}");
        // No motion or no gravity: no finite cost.
        assert_eq!(cost_of_transport(e, 0.0, want_path), None);
        assert_eq!(cost_of_transport(e, 9.81, 0.0), None);
    }

    #[test]
    fn energy_series_reads_each_legs_totals_once_per_instant() {
        let dir = crate::staging::scratch_dir("energy-series");
        std::fs::create_dir_all(&dir).unwrap();
        let csv = "time_s,leg,component,energy_j,avg_power_w\n\
            0.2,0,actuator,1e-6,0\n0.2,0,total,2.5e-6,0\n0.2,1,total,1e-6,0\n\
            0.2,0,total,2.5e-6,0\n0.4,0,total,4e-6,0\n";
        std::fs::write(dir.join("power.csv"), csv).unwrap();
        let s = energy_series(&dir).unwrap();
        let leg0: Vec<(f64, f64)> = s[&0].clone();
        assert_eq!(leg0.len(), 2, "{leg0:?}");
        assert!((leg0[0].1 - 2.5).abs() < 1e-9 && (leg0[1].1 - 4.0).abs() < 1e-9);
        assert_eq!(s[&1].len(), 1);
        let bad_row = "time_s,leg,component,energy_j,avg_power_w\nx,0,total,1,0\n";
        std::fs::write(dir.join("power.csv"), bad_row).unwrap();
        let e = format!("{:#}", energy_series(&dir).unwrap_err());
        assert!(e.contains("line 2") && e.contains("column 1"), "{e}");
        std::fs::write(dir.join("power.csv"), "time_s,leg,component,avg_power_w\n").unwrap();
        let e = energy_series(&dir).unwrap_err().to_string();
        assert!(e.contains("power.csv: no column energy_j"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
