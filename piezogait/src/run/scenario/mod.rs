//! Scenario files: TOML with unknown keys refused, `--set key=value` overrides applied before
//! validation, and every error naming the dotted key and the allowed range.

use std::path::{Path, PathBuf};

use controller_proc::host::NominalWire;
use controllers::config::{ControllerConfig, LINK_KEYS};
use monitor::config::PowerConfig;
use plant_proc::barrier::latency::LatencySpec;
use plant_proc::config::PlantConfig;
use serde::Deserialize;

pub mod checks;
pub mod external;
pub mod overrides;
pub mod problem;
pub mod reference;
pub mod section;
pub mod shipped;

use crate::input::{MAX_SCENARIO_BYTES, read_text};
use crate::run::scenario::checks::{
    dry_run, robot_keys_on_joints, same_sensing_schedule, shadowed_keys, unused_tables,
    validate_run,
};
use crate::run::scenario::external::External;
use crate::run::scenario::overrides::apply_set;
pub use crate::run::scenario::problem::{Problem, ScenarioError};
pub use crate::run::scenario::section::{MAX_SEED, RunSection};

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
    /// `[[joint_controller]]` tables, validated (joint j = entry j; `controller` for the
    /// joints beyond): what the controller processes are given.
    pub joint_configs: Vec<ControllerConfig>,
    /// Controller latency per joint slot, for the plant (`controller.latency_s`, or the
    /// joint's `[[joint_controller]]`).
    pub latency: Vec<LatencySpec>,
    pub monitor: PowerConfig,
    /// The resolved scenario (overrides applied) as TOML, written next to the results.
    pub resolved_toml: String,
    /// What the scenario sets but the run will not use, or will use late (see
    /// [`Scenario::warnings`]).
    pub warnings: Vec<String>,
    /// The program of the joints whose controller is `"external"`, if any.
    pub external: Option<External>,
    /// The scenario file's directory, which relative external commands start from (None:
    /// the current directory).
    pub base_dir: Option<PathBuf>,
}

impl Scenario {
    /// Loads `path`, applies `sets` (`key.path=value`, value in TOML syntax or a bare string),
    /// and validates everything.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let p = path.display().to_string();
        let text = read_text(path, MAX_SCENARIO_BYTES).map_err(ScenarioError::Read)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let s = Self::from_str(&text, &p, &stem, sets)?;
        let base_dir = path.parent().map(Path::to_path_buf);
        Ok(Scenario { base_dir, ..s })
    }

    /// Parses `text` (read from `path`, named `default_name` unless it names itself),
    /// applies `sets` and validates everything.
    pub fn from_str(
        text: &str,
        path: &str,
        default_name: &str,
        sets: &[String],
    ) -> Result<Scenario, ScenarioError> {
        if text.trim().is_empty() {
            return Err(ScenarioError::Parse {
                path: path.to_owned(),
                message: "the file is empty; allowed: a TOML scenario with at least [plant] and \
                          [controller] tables (`piezogait scenarios` lists shipped examples)"
                    .into(),
            });
        }
        let mut table: toml::Table = toml::from_str(text).map_err(|e| {
            let mut message = e.to_string();
            if message.contains("too large") {
                message.push_str(
                    "(TOML integers are 64-bit signed: at most 9223372036854775807; run.seed \
                     allows 0..=9223372036854775807)",
                );
            }
            ScenarioError::Parse {
                path: path.to_owned(),
                message,
            }
        })?;
        for s in sets {
            apply_set(&mut table, s)?;
        }
        let resolved_toml = toml::to_string(&table).unwrap_or_default();
        let plant_section = table.get("plant").cloned();
        let invalid = |problem: Problem| ScenarioError::Invalid {
            path: path.to_owned(),
            problem,
        };
        let whole = toml::Value::Table(table);
        let file: ScenarioFile = serde_path_to_error::deserialize(whole.clone())
            .map_err(|e| invalid(keyed("", e, &whole)))?;
        file.plant.validate().map_err(|e| invalid(e.into()))?;
        file.monitor.validate().map_err(|e| invalid(e.into()))?;
        validate_run(&file.run).map_err(|e| invalid(e.into()))?;
        crate::run::scenario::checks::inject_needs_a_body(&file.run, file.plant.is_robot())
            .map_err(|e| invalid(e.into()))?;
        let controller: ControllerConfig =
            serde_path_to_error::deserialize(toml::Value::Table(file.controller.clone()))
                .map_err(|e| invalid(keyed("controller", e, &whole)))?;
        controller.validate().map_err(|e| invalid(e.into()))?;
        let default_plan = dry_run(&file.plant, &controller)
            .map_err(|e| invalid(said_if_default(e, &file.controller)))?;
        let mut warnings: Vec<String> = file.plant.late_disturbances();
        let joints = file.plant.joints_per_leg();
        if file.joint_controller.len() >= joints {
            warnings.extend(shadowed_keys(&file.controller, &controller, joints));
        } else {
            warnings.extend(unused_tables("controller", &file.controller, &controller));
        }
        warnings.extend(robot_keys_on_joints(
            plant_section.as_ref(),
            file.plant.is_robot(),
        ));
        let mut plans = Vec::new();
        let mut joint_configs = Vec::new();
        let spec = |c: &ControllerConfig| LatencySpec::from_s(c.latency_s, c.latency_jitter_s);
        let mut latency = vec![spec(&controller); file.plant.joints_per_leg()];
        for (j, t) in file.joint_controller.iter().enumerate() {
            let at = format!("joint_controller[{j}]");
            let t = &with_link_keys(t, &file.controller);
            let c: ControllerConfig =
                serde_path_to_error::deserialize(toml::Value::Table(t.clone()))
                    .map_err(|e| invalid(keyed(&at, e, &whole)))?;
            c.validate()
                .map_err(|e| invalid(Problem::from(e).under(&at)))?;
            let plan = dry_run(&file.plant, &c).map_err(|e| invalid(e.under(&at)))?;
            plans.push(plan);
            if let Some(l) = latency.get_mut(j) {
                *l = spec(&c);
            }
            warnings.extend(unused_tables(&at, t, &c));
            joint_configs.push(c);
        }
        if joint_configs.len() > file.plant.joints_per_leg() {
            let (n, most) = (joint_configs.len(), file.plant.joints_per_leg());
            return Err(invalid(Problem::at(
                "joint_controller",
                Some(format!("{n} entries")),
                Some(format!("at most one per joint ({most})")),
                format!("joint_controller: {n} entries; allowed: at most one per joint ({most})"),
            )));
        }
        same_sensing_schedule(&plans, default_plan, file.plant.joints_per_leg())
            .map_err(|e| invalid(e.into()))?;
        let external =
            external::of_scenario(&controller, &joint_configs, file.plant.joints_per_leg())
                .map_err(|e| invalid(e.into()))?;
        Ok(Scenario {
            name: file.name.unwrap_or_else(|| default_name.to_owned()),
            description: file.description.unwrap_or_default(),
            run: file.run,
            plant: file.plant,
            controller,
            joint_configs,
            latency,
            monitor: file.monitor,
            resolved_toml,
            warnings,
            external,
            base_dir: None,
        })
    }

    /// What the scenario sets but the run will not use (a `[controller.<kind>]` table of
    /// another kind than `controller.kind`), or uses late (disturbances after the run's end):
    /// the commands print these as warnings.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The same scenario with `run.seed = seed`, re-validated from its resolved text (so
    /// `scenario.toml` in the run directory shows the seed that ran).
    pub fn with_seed(&self, seed: u64) -> Result<Scenario, ScenarioError> {
        let s = Scenario::from_str(
            &self.resolved_toml,
            &self.name,
            &self.name,
            &[format!("run.seed={seed}")],
        )?;
        let base_dir = self.base_dir.clone();
        Ok(Scenario { base_dir, ..s })
    }

    /// The controller's kind as scenarios spell it (`ha`, `saa`, `lqg`, `pwm`, `open-loop`).
    pub fn controller_kind(&self) -> &'static str {
        self.controller.kind.name()
    }

    /// The controller's reference r (output units), if it has one.
    pub fn reference(&self) -> Option<f64> {
        self.controller.reference()
    }

    /// The error tolerance the scenario's controller converges to (its sensing-off
    /// tolerance), if it has one.
    pub fn tolerance(&self) -> Option<f64> {
        self.controller.sensing_off().map(|o| o.tolerance)
    }

    /// Each joint's controller (`[[joint_controller]]` of a robot, else `[controller]`)
    /// with its joint's name: joint 0 is the lift, 1 the swing.
    pub fn joint_controllers(&self) -> Vec<(&'static str, ControllerConfig)> {
        if self.joint_configs.is_empty() {
            return vec![("joint", self.controller.clone())];
        }
        (self.joint_configs.iter().enumerate())
            .map(|(j, c)| (if j == 0 { "lift" } else { "swing" }, c.clone()))
            .collect()
    }

    /// The unit of the joints' output (the preset's `output_unit`), which the output
    /// columns of the run's CSVs carry (`truth_rad`, `error_1`: [`ipc_types::columns`]).
    pub fn output_unit(&self) -> ipc_types::columns::OutputUnit {
        (self.plant.preset().ok())
            .and_then(|p| ipc_types::columns::OutputUnit::from_preset(p.output_unit))
            .unwrap_or_default()
    }

    /// "tolerance <joint> (unit)" and its value for each joint whose controller has one.
    pub fn joint_tolerances(&self) -> Vec<(String, f64)> {
        let unit = self.plant.preset().map_or("", |p| p.output_unit);
        let mut out: Vec<(String, f64)> = Vec::new();
        for (name, c) in self.joint_controllers() {
            if let Some(o) = c.sensing_off() {
                match out.iter_mut().find(|(_, t)| *t == o.tolerance) {
                    Some(same) => same.0 = format!("tolerance {} {unit}", o.tolerance),
                    None => out.push((
                        format!("tolerance {name} {} {unit}", o.tolerance),
                        o.tolerance,
                    )),
                }
            }
        }
        out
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

/// Loads a scenario file, or a shipped scenario by name.
pub fn load(name_or_path: &str, sets: &[String]) -> anyhow::Result<Scenario> {
    let path = Path::new(name_or_path);
    if path.exists() {
        return Ok(Scenario::load(path, sets)?);
    }
    if let Some((name, text)) = shipped::ALL.iter().find(|(n, _)| *n == name_or_path) {
        return Ok(Scenario::from_str(text, name, name, sets)?);
    }
    let names: Vec<&str> = shipped::ALL.iter().map(|(n, _)| *n).collect();
    anyhow::bail!(
        "no scenario file {name_or_path:?} and no shipped scenario of that name; shipped: {}",
        names.join(", ")
    )
}

/// Joint table `t` with the `[controller]` link keys ([`LINK_KEYS`]: latency and its jitter)
/// it does not set itself.
fn with_link_keys(t: &toml::Table, controller: &toml::Table) -> toml::Table {
    let mut t = t.clone();
    for k in LINK_KEYS {
        if let (false, Some(v)) = (t.contains_key(*k), controller.get(*k)) {
            t.insert((*k).to_owned(), v.clone());
        }
    }
    t
}

/// A target error about `controller.<kind>.r` when the scenario never set it: says that
/// the value is the table's default (after `--set controller.kind=ha` on an SAA scenario,
/// HA's default r is what fails, not anything the user wrote).
fn said_if_default(e: Problem, controller: &toml::Table) -> Problem {
    let Some(rest) = e.message.strip_prefix("controller.") else {
        return e;
    };
    let Some((kind, _)) = rest.split_once(".r = ") else {
        return e;
    };
    let kind = kind.to_owned();
    let set = (controller.get(&kind))
        .and_then(toml::Value::as_table)
        .is_some_and(|t| t.contains_key("r"));
    if set {
        e
    } else {
        e.reworded(|m| {
            format!(
                "{m}; controller.{kind}.r is not set in this scenario, so this is its default: \
                 set one in range (--set controller.{kind}.r=…)"
            )
        })
    }
}

/// `key: message` for a deserialisation error at `path` under `prefix` (`controller`,
/// `joint_controller[1]`, or nothing for the file's top level), never with an empty or
/// doubled dot; the value is the one `whole` (the scenario's table) holds there.
fn keyed<E: std::fmt::Display>(
    prefix: &str,
    e: serde_path_to_error::Error<E>,
    whole: &toml::Value,
) -> Problem {
    let p = e.path().to_string();
    let key = match (prefix.is_empty(), p == ".") {
        (true, true) => String::new(),
        (true, false) => p,
        (false, true) => prefix.to_owned(),
        (false, false) => format!("{prefix}.{p}"),
    };
    let msg = e.into_inner().to_string();
    // toml's own messages end with an "in `key`" line that repeats the path.
    let msg = msg.split("\nin `").next().unwrap_or_default().trim_end();
    if key.is_empty() {
        return Problem::from_message(msg.to_owned());
    }
    let value = value_at(whole, &key).map(|v| v.to_string());
    // A value of the wrong type (`nan` for an integer, a string for a number) never reaches
    // the range check, so the range is said here.
    match crate::run::scenario::reference::def_at(&key) {
        Some(d) if msg.starts_with("invalid type") || msg.starts_with("invalid value") => {
            let allowed = d.allowed();
            let message = format!("{key}: {msg}; allowed: {allowed}");
            Problem::at(&key, value, Some(allowed), message)
        }
        _ => Problem::at(&key, value, None, format!("{key}: {msg}")),
    }
}

/// The value at dotted `key` of `whole` (`joint_controller[1].saa.r`, indices as
/// `name[N]`), if there is one.
fn value_at<'a>(whole: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    let mut v = whole;
    for part in key.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, i.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        v = v.get(name)?;
        if let Some(i) = index {
            v = v.get(i)?;
        }
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::transport::WaitMode;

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

    /// A value of the wrong type fails in serde, before any range check: the error still
    /// names the key's range.
    #[test]
    fn a_value_of_the_wrong_type_is_told_the_range() {
        for (set, range) in [
            ("plant.iterations=nan", "allowed: 1..=1000000"),
            ("plant.iterations=-5", "allowed: 1..=1000000"),
            ("plant.noise_sigma=\"0.1\"", "allowed: [0.0, 1000.0]"),
            ("run.frames_hz=true", "allowed: [0.0, 100000.0]"),
        ] {
            let e = load(OK, &[set]).unwrap_err().to_string();
            let key = set.split('=').next().unwrap();
            assert!(e.contains(key) && e.contains(range), "{set}: {e}");
        }
    }

    /// Issue 23 point 4: the key, the value and the allowed range are data beside the
    /// message, from each validator (plant, monitor, run, controller, serde, a joint's
    /// table, `--set`).
    #[test]
    fn errors_carry_key_value_and_range_as_data() {
        let joints = "[[joint_controller]]\nkind = \"open-loop\"\n";
        let robot = format!("{OK}\n{joints}{joints}")
            .replace("[plant]", "[plant]\nmodel = \"robot\"\nlegs = 2");
        for (text, set, key, value, allowed) in [
            (
                OK,
                "plant.iterations=0",
                "plant.iterations",
                "0",
                "integers 1..=1000000",
            ),
            (OK, "run.timeout_s=-1", "run.timeout_s", "-1.0", "[0.1, "),
            (
                OK,
                "monitor.drive_voltage_v=-3",
                "monitor.drive_voltage_v",
                "-3",
                "(0.0, 1000.0]",
            ),
            (
                OK,
                "controller.latency_s=11",
                "controller.latency_s",
                "11.0",
                "[0.0, 10.0]",
            ),
            (
                OK,
                "plant.noise_sigma=\"0.1\"",
                "plant.noise_sigma",
                "\"0.1\"",
                "[0.0, 1000.0]",
            ),
            (
                &robot,
                "joint_controller.1.latency_s=11",
                "joint_controller[1].latency_s",
                "11.0",
                "[0.0, 10.0]",
            ),
            (
                OK,
                "plant.x.y.z.a.b.c.d.e.f.g.h.i.j.k.l.m=1",
                "plant.x.y.z.a.b.c.d.e.f.g.h.i.j.k.l.m",
                "1",
                "at most 16 (e.g. controller.saa.r)",
            ),
        ] {
            let e = load(text, &[set]).unwrap_err();
            let shown = e.to_string();
            assert_eq!(e.key(), Some(key), "{set}: {shown}");
            assert_eq!(e.value(), Some(value), "{set}: {shown}");
            assert!(
                e.allowed().is_some_and(|a| a.starts_with(allowed)),
                "{set}: {:?} in {shown}",
                e.allowed()
            );
            assert!(shown.contains(key.split('[').next().unwrap()), "{shown}");
        }
        let e = load(" \n", &[]).unwrap_err();
        assert_eq!((e.key(), e.value(), e.allowed()), (None, None, None));
    }

    #[test]
    fn a_default_target_out_of_reach_says_it_is_the_default() {
        let text = OK.replace("open-loop", "ha");
        let e = load(&text, &[]).unwrap_err().to_string();
        assert!(
            e.contains("controller.ha.r = 0.5 rad") && e.contains("is not set in this scenario"),
            "{e}"
        );
        let e = load(&text, &["controller.ha.r=0.5"])
            .unwrap_err()
            .to_string();
        assert!(!e.contains("not set"), "{e}");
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
        assert_eq!(s.joint_configs[1].open_loop.toggles_s, vec![0.001]);
        assert!(s.joint_configs[0].open_loop.toggles_s.is_empty());
        let e = load(&two, &["joint_controller.2.kind=\"ha\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2 entries") && e.contains("allowed index: 0..=1"),
            "{e}"
        );
        let e = load(&two, &["joint_controller.kind=\"ha\""])
            .unwrap_err()
            .to_string();
        assert!(e.contains("give an index"), "{e}");
    }

    #[test]
    fn seeds_are_checked_against_one_range() {
        assert_eq!(
            load(OK, &["run.seed=9223372036854775807"])
                .unwrap()
                .run
                .seed,
            MAX_SEED
        );
        for bad in [
            "run.seed=9223372036854775808",
            "run.seed=-1",
            "run.seed=\"x\"",
        ] {
            let e = load(OK, &[bad]).unwrap_err().to_string();
            assert!(
                e.contains("run.seed") && e.contains("0..=9223372036854775807"),
                "{e}"
            );
        }
    }

    #[test]
    fn keys_in_errors_have_no_empty_or_doubled_dots() {
        let e = load(
            "[plant]\npreset = \"mems-leg\"\niterations = 3\n[controller]\n",
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("controller: missing field `kind`") && !e.contains(".."),
            "{e}"
        );
        let e = load("[controller]\nkind = \"ha\"\n", &[])
            .unwrap_err()
            .to_string();
        assert!(!e.contains(".:"), "{e}");
        let e = load(" \n", &[]).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
    }

    #[test]
    fn unused_controller_tables_are_warned_about() {
        let with_saa = format!("{OK}\n[controller.saa]\nr = 0.2\n");
        let s = load(&with_saa, &[]).unwrap();
        assert_eq!(s.warnings().len(), 1, "{:?}", s.warnings());
        assert!(
            s.warnings()[0].contains("controller.saa") && s.warnings()[0].contains("open-loop")
        );
        assert!(load(OK, &[]).unwrap().warnings().is_empty());
    }

    fn shipped_text(name: &str) -> &'static str {
        let found = crate::run::scenario::shipped::ALL
            .iter()
            .find(|(n, _)| *n == name);
        found.expect("shipped").1
    }

    /// Issue 25: `--set controller.latency_s=0.0185` on a robot whose joints all have their
    /// own `[[joint_controller]]` was replaced by the joints' zero latency, silently.
    #[test]
    fn a_robots_joints_inherit_the_controller_link_unless_they_set_their_own() {
        let text = shipped_text("hexapod-tripod-flat");
        let at = LatencySpec::from_s;
        let s = load(
            text,
            &[
                "controller.latency_s=0.0185",
                "controller.latency_jitter_s=1e-4",
            ],
        )
        .unwrap();
        assert_eq!(s.latency, vec![at(0.0185, 1e-4); 2]);
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());
        let own = load(
            text,
            &[
                "controller.latency_s=0.0185",
                "joint_controller.1.latency_s=0.001",
            ],
        )
        .unwrap();
        assert_eq!(own.latency, vec![at(0.0185, 0.0), at(0.001, 0.0)]);
        assert_eq!(load(text, &[]).unwrap().latency, vec![at(0.0, 0.0); 2]);
    }

    #[test]
    fn controller_keys_every_joint_shadows_are_warned_about_by_key() {
        let text = shipped_text("hexapod-tripod-flat");
        let s = load(
            text,
            &[
                "controller.saa.r=0.1",
                "controller.saa.sensing_off.tolerance=0.02",
            ],
        )
        .unwrap();
        let w = s.warnings();
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].starts_with("controller.saa.r is set but not used: each of the 2 joints")
                && w[0].ends_with("set joint_controller.<j>.saa.r for joint j in 0..=1"),
            "{w:?}"
        );
        assert!(
            w[1].starts_with("controller.saa.sensing_off.tolerance is set but not used"),
            "{w:?}"
        );
    }

    #[test]
    fn switching_instants_must_fall_inside_the_step_period() {
        let e = load(OK, &["controller.open_loop.toggles_s=[0.0005, 9.0]"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("controller.open_loop.toggles_s") && e.contains("9.0") && e.contains("0.2"),
            "{e}"
        );
        assert!(load(OK, &["controller.open_loop.toggles_s=[0.0005, 0.19]"]).is_ok());
    }
}
