//! The checks of a scenario beyond each table's own ranges: that the controller's first
//! iteration fits the plant's (a dry run), that a leg's joints share one sensing schedule,
//! the `[run]` ranges, and which `[controller.<kind>]` tables the selected kind leaves unused.

use controllers::api::SamplePlan;
use controllers::config::{ControllerConfig, ControllerKind};
use plant_proc::config::PlantConfig;

use crate::run::scenario::RunSection;

/// Builds the controller and plans its first iteration, so a schedule that cannot fit the
/// plant's iteration or a message is refused before anything starts.
/// The joints of a leg are sampled together (one observation per leg and instant), so the
/// joints' first-iteration plans must be shareable, by the same rule the controller shell
/// applies every iteration ([`SamplePlan::shared_with`]).
pub fn same_sensing_schedule(
    plans: &[SamplePlan],
    default_plan: SamplePlan,
    joints: usize,
) -> Result<(), String> {
    let plan = |j: usize| plans.get(j).copied().unwrap_or(default_plan);
    let mut leg = plan(0);
    for j in 1..joints {
        leg = leg.shared_with(plan(j)).ok_or_else(|| {
            format!(
                "joint_controller[{j}]: samples at {} but the leg's other joints at {}; allowed: \
                 the joints of a leg share one sensing schedule (same sample instants, e.g. the \
                 same t_f_s, or none)",
                describe_plan(plan(j)),
                describe_plan(leg)
            )
        })?;
    }
    Ok(())
}

fn describe_plan(p: SamplePlan) -> String {
    if p.count == 0 {
        return "no instants".into();
    }
    let times: Vec<String> = (0..p.count.min(4))
        .map(|i| format!("{} s", p.offset_ns(i) as f64 * 1e-9))
        .collect();
    let more = if p.count > 4 { ", …" } else { "" };
    format!("[{}{more}] ({} samples)", times.join(", "), p.count)
}

/// Builds the controller and checks its first iteration against the plant; returns its
/// sample plan.
pub fn dry_run(plant: &PlantConfig, controller: &ControllerConfig) -> Result<SamplePlan, String> {
    use controllers::api::Program;
    // An external program plans at run time; the plant checks every program it is sent.
    if controller.kind == ControllerKind::External {
        return Ok(SamplePlan::NONE);
    }
    let p = plant.preset().map_err(|e| e.to_string())?;
    let m = &p.model;
    let model = controllers::lqg::NominalModel {
        a: m.a.clone(),
        b: m.b.clone(),
        c: m.c.clone(),
        u_max_v: p.u_max_v,
    };
    controller
        .validate_within(plant.step_period_s)
        .map_err(|e| e.to_string())?;
    let mut c = controller
        .build(Some(&model), 0)
        .map_err(|e| e.to_string())?;
    let plan = c.begin_iteration(1);
    let period_ns = (plant.step_period_s * 1e9).round() as u64;
    let s = plan.samples;
    if s.count > 0 {
        let last = s.offset_ns(s.count - 1);
        if last >= period_ns {
            return Err(format!(
                "controller: its last sample at {} s falls outside the plant's iteration \
                 (plant.step_period_s = {} s); allowed: sample instants < step_period_s",
                last as f64 * 1e-9,
                plant.step_period_s
            ));
        }
    }
    if let Program::OnOff { toggles_s, .. } = &plan.program
        && let Some(&last) = toggles_s.last()
        && last >= plant.step_period_s
    {
        return Err(format!(
            "controller: its first iteration switches at {last:?} s, beyond the plant's \
             iteration (plant.step_period_s = {:?} s); allowed: switching instants < \
             step_period_s",
            plant.step_period_s
        ));
    }
    if let Program::OnOff { toggles_s, .. } = &plan.program
        && toggles_s.len() > ipc_types::MAX_TOGGLES
    {
        return Err(format!(
            "controller: one iteration's program needs {} switching instants; allowed: at most \
             {} (MAX_TOGGLES) — lower the drive frequency or the step duration",
            toggles_s.len(),
            ipc_types::MAX_TOGGLES
        ));
    }
    Ok(s)
}

pub fn validate_run(r: &RunSection) -> Result<(), String> {
    if !(r.timeout_s.is_finite() && (0.1..=3600.0).contains(&r.timeout_s)) {
        return Err(format!(
            "run.timeout_s: is {}; allowed: a finite number in [0.1, 3600] s",
            r.timeout_s
        ));
    }
    if !(r.frames_hz.is_finite() && (0.0..=100_000.0).contains(&r.frames_hz)) {
        return Err(format!(
            "run.frames_hz: is {}; allowed: a finite number in [0, 100000] frames per simulated \
             second (0 = no frames)",
            r.frames_hz
        ));
    }
    if r.legs_per_process == 0 || r.legs_per_process > ipc_types::MAX_LEGS {
        return Err(format!(
            "run.legs_per_process: is {}; allowed: 1..={}",
            r.legs_per_process,
            ipc_types::MAX_LEGS
        ));
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    placement(r).validate(cpus)
}

/// Where the run's processes go (`run.cpu_affinity`, `run.realtime_priority`).
pub fn placement(r: &RunSection) -> ipc_types::placement::Placement {
    ipc_types::placement::Placement {
        cpu_affinity: r.cpu_affinity.clone(),
        realtime_priority: r.realtime_priority,
    }
}

/// The `[controller.<kind>]` tables of `table` (a `[controller]` or `[[joint_controller]]`
/// table at `prefix`) that the selected kind does not read: a warning each, naming the table
/// and the kind (`--set controller.kind=lqg` on an SAA scenario leaves `[controller.saa]`).
pub fn unused_tables(prefix: &str, table: &toml::Table, c: &ControllerConfig) -> Vec<String> {
    let (kind, used): (&str, &[&str]) = match c.kind {
        ControllerKind::Ha => ("ha", &["ha"]),
        ControllerKind::Saa => ("saa", &["saa"]),
        ControllerKind::Lqg => ("lqg", &["lqg"]),
        ControllerKind::Pwm => ("pwm", &["lqg", "pwm"]),
        ControllerKind::OpenLoop => ("open-loop", &["open_loop"]),
        ControllerKind::External => ("external", &["external"]),
    };
    // Scalars (`kind`, `latency_s`, ...) belong to every kind; only kinds' tables can be unused.
    table
        .iter()
        .filter(|(_, v)| v.is_table())
        .map(|(k, _)| k)
        .filter(|k| !used.contains(&k.as_str()))
        .map(|k| {
            format!(
                "{prefix}.{k} is set but not used: {prefix}.kind = \"{kind}\" reads only {}",
                used.iter()
                    .map(|u| format!("{prefix}.{u}"))
                    .collect::<Vec<_>>()
                    .join(" and ")
            )
        })
        .collect()
}
