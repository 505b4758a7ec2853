//! `summary.json`: the run's machine-readable result, merged from what the plant, the
//! controllers and the monitor wrote. Field names are a contract; add, never rename.

use std::path::Path;

use crate::run::reconverge;
use anyhow::{Context, Result, bail};
use controller_proc::host::LegResult;
use ipc_types::run::RunParams;
use monitor::host::MonitorSummary;
use plant_proc::summary::PlantSummary;
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::run::scenario::Scenario;

/// Version of the `summary.json` layout.
pub const SCHEMA_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ProcessInfo {
    pub role: String,
    pub legs: Vec<usize>,
    pub pid: u32,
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
    for p in 0..run.controller_procs() {
        legs.extend(read::<Vec<LegResult>>(
            dir,
            &format!("controller-{p}.json"),
        )?);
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
        "robot": robot_section(&plant, &mon.power, run.legs, records),
    }))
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

/// `robot` {legs, distance_mm, speed_mm_s, heading_drift_deg, cost_of_transport, ...}; null
/// for joint runs. Cost of transport: electrical energy / (m·g·distance), dimensionless.
/// `convergence`: every joint from the start; each disturbance carries its re-convergence
/// (the slowest joint's iterations and measurements, and every joint's; see
/// [`crate::run::reconverge`]).
fn robot_section(
    plant: &PlantSummary,
    power: &monitor::ledger::PowerReport,
    legs: usize,
    records: &reconverge::Records,
) -> serde_json::Value {
    let Some(b) = &plant.body else {
        return serde_json::Value::Null;
    };
    let energy_j = power.energy_uj.total * 1e-6;
    let cot = energy_j / (b.mass_kg * 9.81 * b.distance_m);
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
        "cost_of_transport": if cot.is_finite() { json!(cot) } else { serde_json::Value::Null },
        "converge_iterations": reconverge::slowest(&start, |j| j.iterations),
        "converge_measurements": reconverge::slowest(&start, |j| j.measurements),
        "convergence": start,
        "disturbances": disturbances,
    })
}

/// The ledger's report plus the field names (`per_leg`, `total_uW`, `energy_uJ`,
/// `budget`), which scripts rely on; both spellings stay.
fn power_section(p: &monitor::ledger::PowerReport) -> serde_json::Value {
    let mut v = serde_json::to_value(p).unwrap_or_default();
    let per_leg: Vec<serde_json::Value> = p
        .legs
        .iter()
        .map(|l| {
            let mut lv = serde_json::to_value(l).unwrap_or_default();
            lv["total_uW"] = serde_json::to_value(l.components_uw).unwrap_or_default();
            lv["energy_uJ"] = serde_json::to_value(l.energy_uj).unwrap_or_default();
            lv
        })
        .collect();
    v["per_leg"] = json!(per_leg);
    v["total_uW"] = serde_json::to_value(p.components_uw).unwrap_or_default();
    v["energy_uJ"] = serde_json::to_value(p.energy_uj).unwrap_or_default();
    let b = &p.battery;
    v["budget"] = json!({
        "budget_uW": b.budget_uw,
        "margin_uW": b.margin_uw,
        "battery_mWh": b.battery_j / 3.6,
        "projected_hours": b.projected_runtime_s.map(|s| s / 3600.0),
        "within_budget": b.within_budget,
    });
    v
}
