//! Issue 16's fuzz suite: properties over the scenario parser and validator, `--set`
//! overrides, the event log reader (`events.csv` rows and a whole run directory as
//! `replay` reads it) and the inject decoder. Each must answer every input with a value or
//! an error: no panic, no abort, and memory bounded (the peak RSS is checked at the end of
//! each property).
//!
//! Cases per property: `PIEZOGAIT_FUZZ_CASES` (default 256, so CI stays quick), e.g.
//! `PIEZOGAIT_FUZZ_CASES=25000 cargo test --release -p piezogait --test fuzz` for 125 000.

use std::path::PathBuf;

use ipc_types::{Header, Inject, PROTOCOL_VERSION};
use piezogait::run::replay::read_original;
use piezogait::run::scenario::Scenario;
use piezogait::run::scenario::shipped;
use plant_proc::disturbance::{Disturbance, csv};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn cases() -> u32 {
    std::env::var("PIEZOGAIT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    })
}

/// The process's peak resident memory (kB), from `/proc/self/status`.
fn peak_rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap()
}

/// Bounded memory: every input here is small, so a parser that allocates by what an input
/// claims (a length, a depth, a grid) rather than what it is shows up as a large peak.
fn assert_bounded_memory() {
    let kb = peak_rss_kb();
    assert!(kb < 1 << 20, "peak RSS {kb} kB");
}

/// Numbers that break parsers and range checks.
fn wild_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_owned()),
        Just("-0.0".to_owned()),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e300".to_owned()),
        Just("1e-300".to_owned()),
        Just("9223372036854775807".to_owned()),
        Just("9223372036854775808".to_owned()),
        Just("18446744073709551615".to_owned()),
        Just("-9223372036854775808".to_owned()),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (0u32..100).prop_map(|v| v.to_string()),
    ]
}

/// TOML-ish values: numbers, strings, arrays (nested), inline tables.
fn wild_value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        wild_number(),
        Just("true".to_owned()),
        Just("\"saa\"".to_owned()),
        Just("\"robot\"".to_owned()),
        "[a-z\\-]{0,12}".prop_map(|s| format!("{s:?}")),
        "\\PC{0,20}",
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z_]{1,10}", inner), 0..4).prop_map(|v| {
                let kv: Vec<String> = v.into_iter().map(|(k, x)| format!("{k} = {x}")).collect();
                format!("{{{}}}", kv.join(", "))
            }),
        ]
    })
}

/// Key parts: real scenario keys, indices and junk.
fn key_part() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "run",
            "seed",
            "wait",
            "timeout_s",
            "legs_per_process",
            "allow_inject",
            "plant",
            "model",
            "preset",
            "legs",
            "iterations",
            "step_period_s",
            "uncertainty",
            "corner",
            "noise_sigma",
            "disturbances",
            "robot",
            "terrain",
            "controller",
            "kind",
            "saa",
            "ha",
            "lqg",
            "pwm",
            "open_loop",
            "toggles_s",
            "tau_init_s",
            "t_f_s",
            "release_s",
            "sensing_off",
            "tolerance",
            "joint_controller",
            "monitor",
            "budget_w",
            "name",
            "0",
            "1",
            "2",
            "99",
        ])
        .prop_map(str::to_owned),
        "[a-z_0-9]{0,8}",
        "\\PC{0,6}",
    ]
}

fn override_arg() -> impl Strategy<Value = String> {
    prop_oneof![
        8 => (prop::collection::vec(key_part(), 1..8), wild_value())
            .prop_map(|(k, v)| format!("{}={v}", k.join("."))),
        1 => (1usize..40_000).prop_map(|n| format!("{}b=1", "a.".repeat(n))),
        1 => "\\PC{0,40}",
    ]
}

/// Edits of a shipped scenario's text: lines dropped or repeated, values replaced, text
/// inserted.
#[derive(Debug, Clone)]
enum Edit {
    Drop(usize),
    Repeat(usize),
    Value(usize, String),
    Insert(usize, String),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::Drop),
        any::<usize>().prop_map(Edit::Repeat),
        (any::<usize>(), wild_value()).prop_map(|(i, v)| Edit::Value(i, v)),
        (any::<usize>(), prop_oneof!["\\PC{0,30}", override_arg()])
            .prop_map(|(i, s)| Edit::Insert(i, s)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for e in edits {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let n = lines.len();
        match e {
            Edit::Drop(i) => {
                lines.remove(i % n);
            }
            Edit::Repeat(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::Value(i, v) => {
                let l = &mut lines[i % n];
                if let Some((k, _)) = l.split_once('=') {
                    *l = format!("{k}= {v}");
                }
            }
            Edit::Insert(i, s) => lines.insert(i % n, s.clone()),
        }
    }
    lines.join("\n")
}

#[test]
fn scenario_parser_and_validator_never_panic() {
    let texts: Vec<&str> = shipped::ALL.iter().map(|(_, t)| *t).collect();
    let strategy = (
        prop::sample::select(texts),
        prop::collection::vec(edit(), 0..6),
        prop::collection::vec(override_arg(), 0..3),
    );
    runner()
        .run(&strategy, |(text, edits, sets)| {
            let text = apply(text, &edits);
            let _ = Scenario::from_str(&text, "fuzz.toml", "fuzz", &sets);
            Ok(())
        })
        .unwrap();
    runner()
        .run(&"\\PC{0,400}", |text| {
            let _ = Scenario::from_str(&text, "fuzz.toml", "fuzz", &[]);
            Ok(())
        })
        .unwrap();
    assert_bounded_memory();
}

#[test]
fn set_overrides_never_panic() {
    let names: Vec<&str> = shipped::ALL.iter().map(|(n, _)| *n).collect();
    let strategy = (
        prop::sample::select(names),
        prop::collection::vec(override_arg(), 1..4),
    );
    runner()
        .run(&strategy, |(name, sets)| {
            let _ = piezogait::run::scenario::load(name, &sets);
            Ok(())
        })
        .unwrap();
    assert_bounded_memory();
}

/// A real `events.csv` row with some columns replaced.
fn event_row() -> impl Strategy<Value = String> {
    let base = prop::sample::select(vec![
        "1.000000000,1000000000,friction,0.3,0,0,0,0,0,0,1,1,0,0,0,0",
        "1.000000000,1000000000,payload,0,0.00002,0,0,0,0,0,1,1,0,0,0,0",
        "0.020000000,20000000,push,0,0,0,-0.0000001,0.0000002,0,0,1,1,0,0,0,0",
        "1.000000000,1000000000,friction,0.3,0,0,0,0,0,1,1,0,0,0,0",
        "0.020000000,20000000,push,0,0,-0.0000001,0.0000002,0,0,1,1,0,0,0,0",
        "1000000000,friction,0.3,0,0,0,0,0,1,1,0,0,0,0",
        "20000000,payload,0.00002,0,0,0,0,0,1,1,0,0,0,0",
        "1000000000,push,0,0,-0.0000001,0.0000002,0,0,1,1,0,0,0,0",
        "1000000000,joint,0,0,0,0,2,1,0.9,0.95,0,0,0,0",
        "1000000000,terrain-patch,0.9,0,0,0,0,0,1,1,-0.01,-0.02,0.05,0.02",
        "20000000,friction,0.3,0,0,0,0,0,1,1",
    ]);
    let column = prop_oneof![wild_number(), "[a-z\\-]{0,14}", "\\PC{0,8}"];
    (base, prop::collection::vec((any::<usize>(), column), 0..4)).prop_map(|(b, subs)| {
        let mut c: Vec<String> = b.split(',').map(str::to_owned).collect();
        for (i, v) in subs {
            let n = c.len();
            c[i % n] = v;
        }
        c.join(",")
    })
}

#[test]
fn event_rows_never_panic_and_round_trip() {
    let strategy = prop_oneof![event_row(), "\\PC{0,120}"];
    runner()
        .run(&strategy, |line| {
            // What parses and validates (finite values, so `==` is meaningful) is written
            // back as a row that parses to the same disturbance.
            if let Ok((t_ns, d)) = csv::parse_row(&line)
                && d.validate("", ipc_types::MAX_LEGS).is_ok()
            {
                let mut out = Vec::new();
                csv::write_row(&mut out, t_ns, &d).unwrap();
                let again = String::from_utf8(out).unwrap();
                prop_assert_eq!(csv::parse_row(again.trim_end()), Ok((t_ns, d)));
            }
            Ok(())
        })
        .unwrap();
    assert_bounded_memory();
}

fn inject_message() -> impl Strategy<Value = Inject> {
    let f = prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        -1e3..1e3f64,
        0.0..1.0f64
    ];
    (
        prop_oneof![Just(PROTOCOL_VERSION), any::<u32>()],
        prop_oneof![0u32..8, any::<u32>()],
        prop_oneof![0u32..40, any::<u32>()],
        prop_oneof![0u32..4, any::<u32>()],
        prop::array::uniform6(f),
    )
        .prop_map(|(protocol, kind, leg, joint, v)| Inject {
            header: Header {
                protocol,
                ..Header::at(0)
            },
            id: 0,
            kind,
            leg,
            joint,
            _reserved: 0,
            value: v[0],
            impulse_n_s: [v[1], v[2], v[3]],
            stiffness: v[4],
            gain: v[5],
        })
}

#[test]
fn inject_decoder_never_panics() {
    runner()
        .run(&inject_message(), |m| {
            if let Ok(d) = Disturbance::from_inject(&m) {
                let valid = d.validate("", 6).is_ok();
                // What decodes and validates is what the injector sends for it.
                if valid {
                    let back = Disturbance::from_inject(&d.to_inject(0)).unwrap();
                    prop_assert_eq!(back, d);
                }
            }
            Ok(())
        })
        .unwrap();
    assert_bounded_memory();
}

/// A finished run's directory to mutate: a robot scenario, a summary with a hash, a plant
/// report, and a valid event log.
fn run_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piezogait-fuzz-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let scenario = shipped::ALL
        .iter()
        .find(|(n, _)| *n == "hexapod-tripod-open-loop")
        .unwrap()
        .1;
    std::fs::write(d.join("scenario.toml"), scenario).unwrap();
    std::fs::write(
        d.join("summary.json"),
        r#"{"trajectory_hash": "0123456789abcdef0123456789abcdef"}"#,
    )
    .unwrap();
    d
}

#[test]
fn replay_reader_never_panics() {
    let d = run_dir("replay");
    let rows = prop::collection::vec(prop_oneof![4 => event_row(), 1 => "\\PC{0,40}"], 0..5);
    let header = prop_oneof![
        Just(csv::HEADER.to_owned()),
        Just(csv::HEADER_WITH_VALUE.to_owned()),
        Just(csv::HEADER_BEFORE_TIME_S.to_owned()),
        Just(String::new()),
        "\\PC{0,30}"
    ];
    let applied = prop_oneof![Just(None), (0usize..6).prop_map(Some)];
    runner()
        .run(&(header, rows, applied), |(header, rows, applied)| {
            let mut text = format!("{header}\n");
            for r in &rows {
                text.push_str(r);
                text.push('\n');
            }
            std::fs::write(d.join("events.csv"), text).unwrap();
            let plant = match applied {
                Some(n) => format!(
                    r#"{{"disturbances": [{}]}}"#,
                    vec!["[1.0, \"x\"]"; n].join(",")
                ),
                None => "{}".to_owned(),
            };
            std::fs::write(d.join("plant.json"), plant).unwrap();
            if let Ok(o) = read_original(&d) {
                prop_assert_eq!(Some(o.events.len()), applied.or(Some(o.events.len())));
            }
            Ok(())
        })
        .unwrap();
    std::fs::remove_dir_all(&d).unwrap();
    assert_bounded_memory();
}
