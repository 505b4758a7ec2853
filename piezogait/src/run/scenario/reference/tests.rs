//! What makes the key tables honest: every numeric range in them is the one `validate`
//! enforces (a value just outside it is refused, naming the key and the range), every
//! default is the struct's, and the printouts parse back to the scenario they print.

use models::keys::{KeyDef, KeyDefault, Range};

use super::*;
use crate::run::scenario::Scenario;
use crate::run::scenario::shipped;

/// A table of the reference, the shipped scenario whose keys it is walked against, and the
/// dotted prefix of its keys there.
struct Walk {
    prefix: &'static str,
    rows: &'static [KeyDef],
    scenario: &'static str,
    /// Extra `--set`s that make the table be read (`noise_model = "circuit"`, …).
    sets: &'static [&'static str],
}

fn walks() -> Vec<Walk> {
    use controllers::keys as c;
    use plant_proc::config::keys as p;
    let w = |prefix, rows, scenario, sets| Walk {
        prefix,
        rows,
        scenario,
        sets,
    };
    vec![
        w("run", tables::RUN, "saa-mems", &[]),
        w(
            "plant",
            p::PLANT,
            "saa-mems",
            &["plant.truth_probe_s=0.002"],
        ),
        w("plant.parametric", p::PARAMETRIC, "saa-mems", &[]),
        w(
            "plant.sensor_circuit",
            p::SENSOR_CIRCUIT,
            "saa-mems",
            &[
                "plant.noise_model=\"circuit\"",
                "plant.sensor_circuit.vn_op_v_per_rthz=1e-8",
                "plant.sensor_circuit.sensitivity_v_per_unit=1.0",
            ],
        ),
        w(
            "plant.custom",
            p::CUSTOM,
            "saa-mems",
            &[
                "plant.preset=\"custom\"",
                "plant.uncertainty=\"none\"",
                "plant.custom.a=[[0.0, 1.0], [-3.0e6, -50.0]]",
                "plant.custom.b=[0.0, 6.8e5]",
                "plant.custom.c=[1.0, 0.0]",
                "plant.custom.u_max_v=20.0",
            ],
        ),
        w(
            "controller",
            controllers::config::CONTROLLER,
            "saa-mems",
            &[],
        ),
        w("controller.ha", c::HA, "ha-macro", &[]),
        w("controller.ha.sensing_off", c::SENSING_OFF, "ha-macro", &[]),
        w(
            "controller.saa",
            c::SAA,
            "saa-mems",
            &["controller.saa.gradient_prior=100.0"],
        ),
        w(
            "controller.saa.sensing_off",
            c::SENSING_OFF,
            "saa-mems",
            &[],
        ),
        w("controller.lqg", c::LQG, "lqg-mems", &[]),
        w("controller.lqg", c::LQG, "pwm-mems", &[]),
        w("controller.pwm", c::PWM, "pwm-mems", &[]),
        w(
            "controller.open_loop",
            c::OPEN_LOOP,
            "open-loop-mems",
            &["controller.open_loop.sample_count=2"],
        ),
        w("plant.robot", p::ROBOT, "hexapod-disturbances", &[]),
        w("plant.robot.terrain", p::TERRAIN, "hexapod-rough", &[]),
        w("monitor", monitor::config::MONITOR, "saa-mems", &[]),
        w("monitor.analog", monitor::config::ANALOG, "saa-mems", &[]),
    ]
}

pub(super) fn text_of(name: &str) -> &'static str {
    shipped::ALL.iter().find(|(n, _)| *n == name).unwrap().1
}

fn load(name: &str, sets: &[String]) -> Result<Scenario, String> {
    Scenario::from_str(text_of(name), name, name, sets).map_err(|e| e.to_string())
}

/// The value of `key` (a sibling in the table at `prefix`) in the resolved scenario, as
/// the row's derived bounds read it.
fn value_in(s: &Scenario, prefix: &str, key: &str) -> f64 {
    let t: toml::Table = toml::from_str(&s.resolved_toml).unwrap();
    if let Some(list) = key.strip_prefix("len(").and_then(|k| k.strip_suffix(')')) {
        return lookup(&t, prefix, list)
            .and_then(|v| v.as_array().map(|a| a.len() as f64))
            .expect("a list the scenario sets");
    }
    let from_defaults = |rows: &[KeyDef]| match models::keys::def(rows, key).default {
        KeyDefault::Value(d) => d.parse::<f64>().ok(),
        _ => None,
    };
    let rows = walks()
        .into_iter()
        .find(|w| w.prefix == prefix)
        .unwrap()
        .rows;
    lookup(&t, prefix, key)
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
        .or_else(|| from_defaults(rows))
        .unwrap_or_else(|| panic!("{prefix}.{key}: no value"))
}

fn lookup<'a>(t: &'a toml::Table, prefix: &str, key: &str) -> Option<&'a toml::Value> {
    let mut cur = t;
    for part in prefix.split('.') {
        cur = cur.get(part)?.as_table()?;
    }
    cur.get(key)
}

/// A value as `--set` spells it: integers without a fraction.
fn spelled(d: &KeyDef, v: f64) -> String {
    match d.range {
        Range::Int(..) => format!("{}", v as i64),
        _ if v.is_nan() => "nan".into(),
        _ => format!("{v:?}"),
    }
}

/// Issue 17: a range changed in a table changes the check. Every numeric row, set just
/// outside its range on a scenario that reads it, is refused naming the key and the range
/// the row gives; a choice row refuses a value not among its choices.
#[test]
fn every_range_in_the_tables_is_the_one_validate_enforces() {
    let mut checked = 0;
    for w in walks() {
        let base: Vec<String> = w.sets.iter().map(|s| s.to_string()).collect();
        let s = load(w.scenario, &base).unwrap_or_else(|e| panic!("{}: {e}", w.scenario));
        for d in w.rows {
            let key = format!("{}.{}", w.prefix, d.key);
            let at = |k: &str| value_in(&s, w.prefix, k);
            let mut bad: Vec<(String, String)> = d
                .just_outside(&at)
                .into_iter()
                .map(|v| (spelled(d, v), d.allowed_at(&at)))
                .collect();
            if let Range::Choice(choices) = d.range {
                bad.push(("\"no-such-choice\"".into(), choices[0].to_owned()));
            }
            for (v, allowed) in bad {
                let mut sets = base.clone();
                sets.push(format!("{key}={v}"));
                let e = load(w.scenario, &sets).expect_err(&format!("{key}={v} accepted"));
                assert!(
                    e.contains(&key) && e.contains(&allowed),
                    "{key}={v}: the error should name {key} and {allowed:?}: {e}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} refusals checked");
}

/// The defaults the reference prints are the structs' defaults: a table of every row's
/// default parses to `Default::default()`.
#[test]
fn the_printed_defaults_are_the_structs_defaults() {
    fn defaults(rows: &[KeyDef]) -> String {
        let mut t = String::new();
        for r in rows {
            if let KeyDefault::Value(d) = r.default {
                t.push_str(&format!("{} = {d}\n", r.key));
            }
        }
        t
    }
    use controllers::keys as c;
    let off = defaults(c::SENSING_OFF);
    let ha: controllers::ha::HaParams =
        toml::from_str(&format!("{}[sensing_off]\n{off}", defaults(c::HA))).unwrap();
    assert_eq!(ha, Default::default());
    let saa: controllers::saa::SaaParams =
        toml::from_str(&format!("{}[sensing_off]\n{off}", defaults(c::SAA))).unwrap();
    assert_eq!(saa, Default::default());
    let lqg: controllers::lqg::LqgParams = toml::from_str(&defaults(c::LQG)).unwrap();
    assert_eq!(lqg, Default::default());
    let pwm: controllers::pwm::PwmParams = toml::from_str(&defaults(c::PWM)).unwrap();
    assert_eq!(pwm, Default::default());
    let ol: controllers::open_loop::OpenLoopParams =
        toml::from_str(&defaults(c::OPEN_LOOP)).unwrap();
    assert_eq!(ol, Default::default());
    let m = &monitor::config::MONITOR;
    let mon: monitor::config::PowerConfig = toml::from_str(&format!(
        "{}[analog]\n{}",
        defaults(m),
        defaults(monitor::config::ANALOG)
    ))
    .unwrap();
    assert_eq!(mon, Default::default());
    let run: crate::run::scenario::RunSection = toml::from_str(&format!(
        "{}[cpu_affinity]\n{}",
        defaults(tables::RUN),
        defaults(tables::CPU_AFFINITY)
    ))
    .unwrap();
    assert_eq!(run, Default::default());
    let plant = format!(
        "preset = \"mems-leg\"\niterations = 1\n{}",
        defaults(plant_proc::config::keys::PLANT)
    );
    let with = |sub: &str, rows| format!("{plant}[{sub}]\n{}", defaults(rows));
    let p: plant_proc::config::PlantConfig =
        toml::from_str(&with("parametric", plant_proc::config::keys::PARAMETRIC)).unwrap();
    let bare: plant_proc::config::PlantConfig =
        toml::from_str("preset = \"mems-leg\"\niterations = 1\n").unwrap();
    assert_eq!(p, bare);
    let robot: plant_proc::robot::RobotParams = toml::from_str(&format!(
        "{}[terrain]\n{}",
        defaults(plant_proc::config::keys::ROBOT),
        defaults(plant_proc::config::keys::TERRAIN)
    ))
    .unwrap();
    assert_eq!(robot, Default::default());
}

/// `scenarios --show NAME` of every shipped scenario parses back to the same scenario.
#[test]
fn every_shown_scenario_parses_back_to_the_same_scenario() {
    for (name, text) in shipped::ALL {
        let shown = crate::run::command::annotated(text).unwrap();
        let back: toml::Table = toml::from_str(&shown)
            .unwrap_or_else(|e| panic!("{name}: the printout is not TOML: {e}\n{shown}"));
        let original: toml::Table = toml::from_str(text).unwrap();
        assert_eq!(back, original, "{name}:\n{shown}");
        let a = Scenario::from_str(text, name, name, &[]).unwrap();
        let b = Scenario::from_str(&shown, name, name, &[]).unwrap();
        assert_eq!(a.resolved_toml, b.resolved_toml, "{name}");
        // Every row of the tables the scenario reads is in the printout, set or commented.
        for key in [
            "seed",
            "timeout_s",
            "preset",
            "noise_sigma",
            "latency_s",
            "budget_w",
        ] {
            assert!(shown.contains(&format!("{key} = ")), "{name}: {key}");
        }
    }
    // The robot's tables, set or commented, each disturbance by its kind's rows.
    let shown = |name| crate::run::command::annotated(text_of(name)).unwrap();
    let d = shown("hexapod-disturbances");
    for key in [
        "# [plant.robot] ",
        "# dt_ns = 40000 ",
        "# kind = \"flat\" ",
        "# [[plant.robot.terrain.patches]] ",
        "\nkind = \"payload\" ",
        "value = 0.00002 ",
        "allowed [0.0, 0.0001] kg",
    ] {
        assert!(d.contains(key), "{key:?}:\n{d}");
    }
    let rough = shown("hexapod-rough");
    for key in [
        "\n[plant.robot.terrain] ",
        "\nroughness_cell_m = 0.0002 ",
        "\n[[plant.robot.terrain.steps]] ",
        "\n# z0_m = <unset> ",
        "\n# [[plant.disturbances]] ",
        "\n# kind = \"terrain-patch\" ",
    ] {
        assert!(rough.contains(key), "{key:?}:\n{rough}");
    }
    assert!(!shown("saa-mems").contains("plant.robot"));
    let saa = crate::run::command::annotated(text_of("hexapod-tripod-flat")).unwrap();
    for key in [
        "release_s = [",
        "constrain_346 = false",
        "recheck_every = 5",
        "# c_min_s = 2e-6",
    ] {
        assert!(saa.contains(key), "{key}:\n{saa}");
    }
}

/// The README's "Scenario reference" is `piezogait scenarios --reference`, verbatim.
#[test]
fn the_readme_reference_is_the_tables_rendering() {
    let readme = include_str!("../../../../../README.md");
    let block = format!("```toml\n{}```\n", reference());
    assert!(
        readme.contains(&block),
        "README.md's Scenario reference differs from `piezogait scenarios --reference`; \
         paste its output between the ```toml fences:\n{}",
        reference()
    );
    for key in [
        "release_s",
        "constrain_346",
        "recheck_every",
        "[controller.ha]",
        "[monitor.analog]",
    ] {
        assert!(block.contains(key), "{key}");
    }
}

/// The summary schema's list of controller kinds is the registry's (a kind added to
/// `controllers::config::REGISTRY` must be added to the schema too).
#[test]
fn the_schemas_controller_kinds_are_the_registrys() {
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../../../../../schemas/summary.schema.json")).unwrap();
    let listed: Vec<&str> = (schema["properties"]["controller"]["enum"].as_array())
        .expect("properties.controller.enum")
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(listed, controllers::config::NAMES);
}

/// `def_at` finds a key's row by its path in a scenario, array indices included.
#[test]
fn def_at_finds_rows_by_scenario_path() {
    let key = |p: &str| def_at(p).map(|d| d.key);
    assert_eq!(key("plant.iterations"), Some("iterations"));
    assert_eq!(key("controller.saa.r"), Some("r"));
    assert_eq!(
        key("joint_controller[1].saa.sensing_off.tolerance"),
        Some("tolerance")
    );
    assert_eq!(key("plant.robot.terrain.kind"), Some("kind"));
    assert_eq!(key("run.cpu_affinity.plant"), Some("plant"));
    assert_eq!(key("name"), Some("name"));
    assert_eq!(key("plant.disturbances[0].value"), None);
    assert_eq!(key("plant.nope"), None);
    assert_eq!(key("nope.x"), None);
}

/// The notes on patches and steps state the terrain's own cap (they are text, so this keeps
/// them from drifting when `MAX_FEATURES` changes).
#[test]
fn the_feature_cap_in_the_notes_is_the_terrains() {
    let cap = format!("at most {}", plant_proc::robot::terrain::MAX_FEATURES);
    let text = reference();
    for table in [
        "[[plant.robot.terrain.patches]]",
        "[[plant.robot.terrain.steps]]",
    ] {
        let line = text.lines().find(|l| l.contains(table)).unwrap_or("");
        assert!(line.contains(&cap), "{table}: {line:?} should say {cap:?}");
    }
}

/// Sample plans and switching instants inside the step, for every built-in controller: an
/// instant at or after `plant.step_period_s` (0.2 s in these scenarios) is refused naming
/// the key (or the sample) and the step period.
#[test]
fn every_controllers_instants_must_fall_inside_the_step() {
    for (scenario, set, names) in [
        (
            "ha-macro",
            "controller.ha.step_duration_s=0.25",
            "controller.ha.step_duration_s",
        ),
        (
            "saa-mems",
            "controller.saa.t_f_s=0.25",
            "controller.saa.t_f_s",
        ),
        (
            "saa-mems",
            "controller.saa.release_s=[0.003, 0.004, 0.21]",
            "controller.saa.release_s",
        ),
        (
            "lqg-mems",
            "controller.lqg.window_s=0.25",
            "controller.lqg.window_s",
        ),
        (
            "pwm-mems",
            "controller.lqg.window_s=0.25",
            "controller.lqg.window_s",
        ),
        (
            "open-loop-mems",
            "controller.open_loop.sample_first_ns=250000000",
            "last sample at 0.25 s",
        ),
    ] {
        let e = load(scenario, &[set.to_owned()]).expect_err(set);
        assert!(e.contains(names) && e.contains("0.2"), "{set}: {e}");
    }
}
