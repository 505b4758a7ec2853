//! Scenario files: TOML with unknown keys refused, `--set key=value` overrides applied before
//! validation, and every error naming the dotted key and the allowed range.

use std::path::Path;

use controller_proc::host::{NominalWire, parse_controller};
use controllers::api::SamplePlan;
use controllers::config::{ControllerConfig, ControllerKind};
use ipc_types::transport::WaitMode;
use monitor::config::PowerConfig;
use plant_proc::config::PlantConfig;
use serde::Deserialize;

/// `[run]`: how the processes run (never what they compute, except `seed`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Root seed of every random stream (plant draws, noise, SPSA perturbations).
    pub seed: u64,
    /// `"blocking"` (sleep on iceoryx2 events; default) or `"spin"` (lowest latency, one busy
    /// core per process). Both give identical results.
    pub wait: WaitMode,
    /// A peer silent for longer than this (wall clock, s) fails the run. Default 10 s.
    pub timeout_s: f64,
    /// Legs hosted by one controller process (default 1: one process per leg).
    pub legs_per_process: usize,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            seed: 1,
            wait: WaitMode::Blocking,
            timeout_s: 10.0,
            legs_per_process: 1,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    run: RunSection,
    plant: PlantConfig,
    controller: toml::Table,
    /// Per-joint controllers (robot: entry 0 = lift, 1 = swing); `[controller]` otherwise.
    #[serde(default)]
    joint_controller: Vec<toml::Table>,
    #[serde(default)]
    monitor: PowerConfig,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub run: RunSection,
    pub plant: PlantConfig,
    pub controller: ControllerConfig,
    /// The `[controller]` table as TOML text, for the controller processes.
    pub controller_toml: String,
    /// `[[joint_controller]]` tables as TOML text (joint j = entry j).
    pub joint_controller_toml: Vec<String>,
    pub monitor: PowerConfig,
    /// The resolved scenario (overrides applied) as TOML, written next to the results.
    pub resolved_toml: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("--set {arg}: {message}")]
    Set { arg: String, message: String },
    #[error("scenario {path}: {message}")]
    Invalid { path: String, message: String },
}

impl Scenario {
    /// Loads `path`, applies `sets` (`key.path=value`, value in TOML syntax or a bare string),
    /// and validates everything.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: p.clone(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_str(&text, &p, &stem, sets)
    }

    /// Parses `text` (read from `path`, named `default_name` unless it names itself),
    /// applies `sets` and validates everything.
    pub fn from_str(
        text: &str,
        path: &str,
        default_name: &str,
        sets: &[String],
    ) -> Result<Scenario, ScenarioError> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        for s in sets {
            apply_set(&mut table, s)?;
        }
        let resolved_toml = toml::to_string(&table).unwrap_or_default();
        let invalid = |message: String| ScenarioError::Invalid {
            path: path.to_owned(),
            message,
        };
        let file: ScenarioFile = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = e.path().to_string();
                invalid(format!("{key}: {}", e.into_inner()))
            })?;
        file.plant.validate().map_err(|e| invalid(e.to_string()))?;
        file.monitor
            .validate()
            .map_err(|e| invalid(e.to_string()))?;
        validate_run(&file.run).map_err(invalid)?;
        let controller_toml = toml::to_string(&file.controller).unwrap_or_default();
        let controller: ControllerConfig = serde_path_to_error::deserialize(toml::Value::Table(
            file.controller.clone(),
        ))
        .map_err(|e| {
            let key = e.path().to_string();
            invalid(format!("controller.{key}: {}", e.into_inner()))
        })?;
        controller.validate().map_err(|e| invalid(e.to_string()))?;
        // The processes parse the same text; make sure they will agree.
        parse_controller(&controller_toml).map_err(invalid)?;
        let default_plan = dry_run(&file.plant, &controller).map_err(invalid)?;
        let mut plans = Vec::new();
        let mut joint_controller_toml = Vec::new();
        for (j, t) in file.joint_controller.iter().enumerate() {
            let c: ControllerConfig =
                serde_path_to_error::deserialize(toml::Value::Table(t.clone())).map_err(|e| {
                    let key = e.path().to_string();
                    invalid(format!("joint_controller[{j}].{key}: {}", e.into_inner()))
                })?;
            c.validate()
                .map_err(|e| invalid(format!("joint_controller[{j}]: {e}")))?;
            let plan = dry_run(&file.plant, &c)
                .map_err(|e| invalid(format!("joint_controller[{j}]: {e}")))?;
            plans.push(plan);
            joint_controller_toml.push(toml::to_string(t).unwrap_or_default());
        }
        if joint_controller_toml.len() > file.plant.joints_per_leg() {
            return Err(invalid(format!(
                "joint_controller: {} entries; allowed: at most one per joint ({})",
                joint_controller_toml.len(),
                file.plant.joints_per_leg()
            )));
        }
        same_sensing_schedule(&plans, default_plan, file.plant.joints_per_leg())
            .map_err(invalid)?;
        Ok(Scenario {
            name: file.name.unwrap_or_else(|| default_name.to_owned()),
            description: file.description.unwrap_or_default(),
            run: file.run,
            plant: file.plant,
            controller,
            controller_toml,
            joint_controller_toml,
            monitor: file.monitor,
            resolved_toml,
        })
    }

    /// The same scenario with `run.seed = seed`, re-validated from its resolved text (so
    /// `scenario.toml` in the run directory shows the seed that ran).
    pub fn with_seed(&self, seed: u64) -> Result<Scenario, ScenarioError> {
        Scenario::from_str(
            &self.resolved_toml,
            &self.name,
            &self.name,
            &[format!("run.seed={seed}")],
        )
    }

    /// The controller's kind as scenarios spell it (`ha`, `saa`, `lqg`, `pwm`, `open-loop`).
    pub fn controller_kind(&self) -> &'static str {
        match self.controller.kind {
            ControllerKind::Ha => "ha",
            ControllerKind::Saa => "saa",
            ControllerKind::Lqg => "lqg",
            ControllerKind::Pwm => "pwm",
            ControllerKind::OpenLoop => "open-loop",
        }
    }

    /// The controller's reference r (output units), if it has one.
    pub fn reference(&self) -> Option<f64> {
        let c = &self.controller;
        match c.kind {
            ControllerKind::Ha => Some(c.ha.r),
            ControllerKind::Saa => Some(c.saa.r),
            ControllerKind::Lqg | ControllerKind::Pwm => Some(c.lqg.r),
            ControllerKind::OpenLoop => c.open_loop.r,
        }
    }

    /// The error tolerance the scenario's controller converges to (its sensing-off
    /// tolerance), if it has one.
    pub fn tolerance(&self) -> Option<f64> {
        let c = &self.controller;
        match c.kind {
            ControllerKind::Ha => Some(c.ha.sensing_off.tolerance),
            ControllerKind::Saa => Some(c.saa.sensing_off.tolerance),
            _ => None,
        }
    }

    /// The nominal model of the scenario's joint, for the controllers.
    pub fn nominal(&self) -> NominalWire {
        let p = self.plant.preset().expect("validated");
        let m = &p.model;
        let n = m.order();
        NominalWire {
            a: (0..n)
                .map(|i| (0..n).map(|j| m.a[(i, j)]).collect())
                .collect(),
            b: m.b.iter().copied().collect(),
            c: m.c.iter().copied().collect(),
            u_max_v: p.u_max_v,
        }
    }
}

/// Builds the controller and plans its first iteration, so a schedule that cannot fit the
/// plant's iteration or a message is refused before anything starts.
/// The joints of a leg are sampled together (one observation per leg and instant), so the
/// joints' first-iteration plans must be shareable, by the same rule the controller shell
/// applies every iteration ([`SamplePlan::shared_with`]).
fn same_sensing_schedule(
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
fn dry_run(plant: &PlantConfig, controller: &ControllerConfig) -> Result<SamplePlan, String> {
    use controllers::api::Program;
    let p = plant.preset().map_err(|e| e.to_string())?;
    let m = &p.model;
    let model = controllers::lqg::NominalModel {
        a: m.a.clone(),
        b: m.b.clone(),
        c: m.c.clone(),
        u_max_v: p.u_max_v,
    };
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

fn validate_run(r: &RunSection) -> Result<(), String> {
    if !(r.timeout_s.is_finite() && (0.1..=3600.0).contains(&r.timeout_s)) {
        return Err(format!(
            "run.timeout_s: is {}; allowed: a finite number in [0.1, 3600] s",
            r.timeout_s
        ));
    }
    if r.legs_per_process == 0 || r.legs_per_process > ipc_types::MAX_LEGS {
        return Err(format!(
            "run.legs_per_process: is {}; allowed: 1..={}",
            r.legs_per_process,
            ipc_types::MAX_LEGS
        ));
    }
    Ok(())
}

/// Applies one `a.b.c=value` override to the table, creating tables on the way.
fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let err = |message: String| ScenarioError::Set {
        arg: arg.to_owned(),
        message,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key=value, e.g. plant.iterations=20".into()))?;
    let keys: Vec<&str> = key.trim().split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(err(format!("{key:?} is not a dotted key")));
    }
    let value = parse_value(raw.trim());
    let (last, parents) = keys.split_last().expect("non-empty");
    let mut t = table;
    let mut i = 0;
    while i < parents.len() {
        let k = parents[i];
        let entry = t
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        // `name.N.` picks entry N of an array of tables (`[[joint_controller]]`).
        let index = parents.get(i + 1).and_then(|n| n.parse::<usize>().ok());
        let entry = match (entry, index) {
            (toml::Value::Array(a), Some(n)) => {
                i += 1;
                let len = a.len();
                a.get_mut(n)
                    .ok_or_else(|| err(format!("{k} has {len} entries; allowed index: 0..{len}")))?
            }
            (toml::Value::Array(a), None) => {
                let len = a.len();
                return Err(err(format!(
                    "{k} is an array of {len} tables: give an index, e.g. {k}.0.<key>"
                )));
            }
            (e, _) => e,
        };
        t = entry
            .as_table_mut()
            .ok_or_else(|| err(format!("{k} is not a table")))?;
        i += 1;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// A TOML value (`20`, `0.5`, `true`, `[1, 2]`, `"x"`), or else the raw text as a string.
fn parse_value(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
        [plant]
        preset = "mems-leg"
        iterations = 3
        [controller]
        kind = "open-loop"
    "#;

    fn load(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::from_str(text, "test.toml", "test", &sets)
    }

    #[test]
    fn a_minimal_scenario_loads_with_defaults() {
        let s = load(OK, &[]).unwrap();
        assert_eq!(s.run.seed, 1);
        assert_eq!(s.plant.iterations, 3);
        assert_eq!(s.name, "test");
    }

    #[test]
    fn unknown_keys_are_refused_by_name() {
        let e = load(&format!("{OK}\n[monitor]\nbogus = 1\n"), &[]).unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
        let e = load(OK, &["plant.itterations=3"]).unwrap_err();
        assert!(e.to_string().contains("itterations"), "{e}");
    }

    #[test]
    fn sets_override_and_are_validated() {
        let s = load(OK, &["plant.iterations=7", "run.wait=spin"]).unwrap();
        assert_eq!(s.plant.iterations, 7);
        assert_eq!(s.run.wait, WaitMode::Spin);
        let e = load(OK, &["plant.step_period_s=-1"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("plant.step_period_s") && e.contains("allowed"),
            "{e}"
        );
        let e = load(OK, &["run.wait=fast"]).unwrap_err().to_string();
        assert!(
            e.contains("run.wait") && e.contains("`spin`") && e.contains("`blocking`"),
            "{e}"
        );
        assert!(load(OK, &["plant.iterations"]).is_err());
    }

    #[test]
    fn nan_is_refused_naming_the_key() {
        let e = load(OK, &["plant.step_period_s=nan"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("plant.step_period_s") && e.contains("NaN"),
            "{e}"
        );
    }

    #[test]
    fn sets_index_arrays_of_tables() {
        let two = format!(
            "{OK}\n[[joint_controller]]\nkind = \"open-loop\"\n[[joint_controller]]\nkind = \"open-loop\"\n"
        );
        let two = two.replace("[plant]", "[plant]\nmodel = \"robot\"\nlegs = 2");
        let s = load(&two, &["joint_controller.1.open_loop.toggles_s=[0.001]"]).unwrap();
        assert!(
            s.joint_controller_toml[1].contains("0.001"),
            "{:?}",
            s.joint_controller_toml
        );
        assert!(!s.joint_controller_toml[0].contains("0.001"));
        let e = load(&two, &["joint_controller.2.kind=\"ha\""])
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 entries") && e.contains("0..2"), "{e}");
        let e = load(&two, &["joint_controller.kind=\"ha\""])
            .unwrap_err()
            .to_string();
        assert!(e.contains("give an index"), "{e}");
    }
}
