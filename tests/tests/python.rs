//! Issue 14, the Python side: the package `python/piezogait` mirrors the Rust messages
//! exactly (its unit tests, given the Rust layout written here), and the HA law written in
//! plain Python runs `ha-macro` as an external controller process: the built-in HA's
//! iterations to converge (indeed its very trajectory), identical hashes in a repeat, spinning
//! and with jitter.
//!
//! Python is optional for the workspace's tests: the layout test needs a `python3`, the run
//! one with the `iceoryx2` 0.10 bindings (`$PIEZOGAIT_PYTHON`, else `.venv/bin/python3` as
//! `.ci/run` makes it, else `python3` on PATH). Without them each test says on stderr that
//! it skipped, and passes; `.ci/run` installs the venv so CI always runs them.

use std::io::Write;
use std::mem::{align_of, offset_of, size_of};
use std::path::PathBuf;
use std::process::Command;

use ipc_types::{Command as Cmd, ControllerStatus, Header, JointProgram, Observation};
use piezogait_tests::{hash, piezogait, root, run_ok, scratch};

/// Says plainly that a test skipped, past cargo's output capture (which only takes the
/// print macros).
fn skipped(what: &str) {
    let _ = writeln!(std::io::stderr(), "SKIPPED {what}");
}

/// A python that imports `module`, if any.
fn python_with(module: &str) -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("PIEZOGAIT_PYTHON").map(PathBuf::from),
        Some(root().join(".venv/bin/python3")),
        Some(PathBuf::from("python3")),
    ];
    candidates.into_iter().flatten().find(|p| {
        Command::new(p)
            .args(["-c", &format!("import {module}")])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

macro_rules! layout {
    ($t:ty, $name:literal, [$($f:ident),* $(,)?]) => {{
        let mut fields = serde_json::Map::new();
        $(fields.insert(stringify!($f).to_owned(), offset_of!($t, $f).into());)*
        serde_json::json!({
            "size": size_of::<$t>(),
            "align": align_of::<$t>(),
            "type_name": concat!("piezogait::", $name),
            "fields": fields,
        })
    }};
}

/// The Rust layout of every message a controller process exchanges.
fn rust_layout() -> serde_json::Value {
    use ipc_types::messages::{ObservationKind as K, ProgramAction as A};
    serde_json::json!({
        "protocol_version": ipc_types::PROTOCOL_VERSION,
        "max_joints_per_leg": ipc_types::MAX_JOINTS_PER_LEG,
        "max_toggles": ipc_types::MAX_TOGGLES,
        "observation_kinds": {"IterationStart": K::IterationStart as u32, "Sample": K::Sample as u32,
                              "Shutdown": K::Shutdown as u32, "Tick": K::Tick as u32},
        "program_actions": {"Keep": A::Keep as u32, "OnOff": A::OnOff as u32, "Analog": A::Analog as u32},
        "inject": {"Applied": ipc_types::InjectOutcome::Applied as u32,
                   "Refused": ipc_types::InjectOutcome::Refused as u32,
                   "reason_bytes": ipc_types::INJECT_REASON_BYTES},
        "messages": {
            "Header": layout!(Header, "Header", [protocol, _reserved, t_ns, seq]),
            "Observation": layout!(Observation, "Observation",
                [header, leg, kind, iteration, offset_ns, sample_index, n_joints, y]),
            "JointProgram": layout!(JointProgram, "JointProgram",
                [action, initial_on, n_toggles, _reserved, volts, toggles_s]),
            "Command": layout!(Cmd, "Command", [header, leg, n_joints, answers_seq, sample_first_ns,
                sample_period_ns, sample_count, sample_measure, joints]),
            "ControllerStatus": layout!(ControllerStatus, "ControllerStatus", [header, leg, joint,
                iteration, cost, error, sensing_on, converged, measurements, is_final, sent]),
            "Inject": layout!(ipc_types::Inject, "InjectRequest", [header, id, kind, leg, joint,
                _reserved, value, impulse_n_s, stiffness, gain]),
            "InjectReply": layout!(ipc_types::InjectReply, "InjectReply", [header, id, outcome,
                reason_len, rendezvous, reason]),
        },
    })
}

#[test]
fn the_python_package_mirrors_the_rust_messages() {
    let Some(python) = python_with("ctypes") else {
        skipped("the Python package's tests: no python3 found");
        return;
    };
    let dir = scratch("python-layout");
    let path = dir.join("layout.json");
    std::fs::write(&path, rust_layout().to_string()).unwrap();
    let o = Command::new(&python)
        .current_dir(root().join("python"))
        .args(["-m", "unittest", "discover", "-s", "tests", "-v"])
        .env("PIEZOGAIT_RUST_LAYOUT", &path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The layout tests ran, not skipped.
    assert!(
        err.contains("test_every_message_has_the_rust_layout") && !err.contains("skipped"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn python_ha_on_ha_macro_is_the_built_in_ha() {
    let Some(python) = python_with("iceoryx2") else {
        skipped("the Python HA run: no python3 with the iceoryx2 bindings (see .ci/run)");
        return;
    };
    let scenario = root().join("python/scenarios/external-python-ha-macro.toml");
    let scenario = scenario.to_str().unwrap();
    let bin = python.parent().unwrap_or(std::path::Path::new(""));
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let run = |name: &str, extra: &[&str]| {
        let out = scratch(name);
        let o = Command::new(piezogait())
            .current_dir(root())
            .args(["run", scenario, "--out", out.to_str().unwrap(), "-q"])
            .args(extra)
            .env("PATH", &path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        piezogait_tests::summary(&out)
    };
    let py = run("python-ha", &[]);
    assert_eq!(py["lost_messages"], 0);
    let leg = &py["legs"][0];
    assert_eq!(leg["controller"], "python-ha");
    assert!(leg["compute_ns"]["p50"].as_u64().unwrap() > 0, "{leg}");
    let procs = py["processes"].as_array().unwrap();
    let ctl: Vec<_> = procs.iter().filter(|p| p["role"] == "controller").collect();
    assert!(
        ctl.len() == 1 && ctl[0]["pid"].as_u64().unwrap() > 0,
        "{procs:?}"
    );
    let builtin_dir = scratch("python-ha-builtin");
    let builtin = run_ok("ha-macro", &builtin_dir, &[]);
    // The per-iteration CSVs are the Rust host's byte for byte (but the controller's name).
    let py_dir =
        std::env::temp_dir().join(format!("piezogait-test-{}-python-ha", std::process::id()));
    for f in ["iterations.csv", "instants.csv", "measured.csv"] {
        let read = |d: &std::path::Path| std::fs::read_to_string(d.join(f)).unwrap();
        let (py_csv, rust_csv) = (read(&py_dir), read(&builtin_dir));
        assert!(rust_csv.lines().count() > 1, "{f}: {rust_csv}");
        assert_eq!(py_csv.replace(",python-ha,", ",ha,"), rust_csv, "{f}");
    }
    let converged = &builtin["legs"][0]["iterations_to_converge"];
    assert!(converged.as_u64().is_some(), "the built-in HA converges");
    assert_eq!(&leg["iterations_to_converge"], converged);
    // Every floating-point step is the built-in's, so the trajectory is too.
    assert_eq!(hash(&py), hash(&builtin));
    assert_eq!(hash(&run("python-ha-repeat", &[])), hash(&py));
    let spin = run("python-ha-spin", &["--set", "run.wait=\"spin\""]);
    assert_eq!(hash(&spin), hash(&py), "spin");
    let jitter = run("python-ha-jitter", &["--debug-jitter-us", "200"]);
    assert_eq!(hash(&jitter), hash(&py), "jitter");
}
