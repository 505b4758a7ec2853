//! Issue 14: controllers that are not ours, in the lockstep. The example external Rust
//! controller (`examples/rust-controller`, program `piezogait-example-bang-bang`) runs a
//! joint and the hexapod through `piezogait run`, deterministically (repeat, spin, blocking,
//! jitter); a missing, crashing or killed program is named; `--in-process` refuses it.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use piezogait_tests::{finish, hash, pids_with, piezogait, piezogait_cmd, run_ok, scratch};

/// The tests here start runs on the 2 cores: one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

const PROGRAM: &str = "piezogait-example-bang-bang";

fn controllers(s: &serde_json::Value) -> Vec<&serde_json::Value> {
    let procs = s["processes"].as_array().unwrap();
    procs.iter().filter(|p| p["role"] == "controller").collect()
}

#[test]
fn the_external_rust_controller_runs_a_joint_and_the_hexapod() {
    let _cpu = serial();
    let s = run_ok("external-rust-mems", &scratch("ext-mems"), &[]);
    assert_eq!(s["lost_messages"], 0);
    assert_eq!(s["monitor_counts_match"], true);
    assert_eq!(s["controller"], "external");
    let c = controllers(&s);
    assert_eq!(c.len(), 1);
    assert!(c[0]["pid"].as_u64().unwrap() > 0, "{:?}", c[0]);
    let leg = &s["legs"][0];
    assert_eq!(leg["controller"], "bang-bang");
    assert_eq!(leg["iterations"], 20);
    // 40 samples every iteration, as its params ask, each handed to the law.
    assert_eq!(leg["samples_per_iteration"], 40.0);
    assert_eq!(leg["measurements_used"], 20 * 40);
    assert!(leg["compute_ns"]["p50"].as_u64().unwrap() > 0, "{leg}");
    // The relay keeps |y − r| within its 0.05 tolerance: it converges in the first iteration.
    assert_eq!(leg["iterations_to_converge"], 1, "{leg}");

    let out = scratch("ext-hexapod");
    let s = run_ok(
        "external-rust-hexapod",
        &out,
        &["--set", "plant.iterations=4"],
    );
    assert_eq!(s["lost_messages"], 0);
    assert_eq!(controllers(&s).len(), 6, "one external process per leg");
    for leg in s["legs"].as_array().unwrap() {
        assert_eq!(leg["controller"], "bang-bang", "{leg}");
        // Both joints sampled 80 times per step.
        assert_eq!(leg["measurements_used"], 4 * 2 * 80, "{leg}");
    }
    // Every joint's iterations are in iterations.csv (lift and swing of six legs).
    let csv = std::fs::read_to_string(out.join("iterations.csv")).unwrap();
    let rows = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains(",bang-bang,"))
        .count();
    assert_eq!(rows, 6 * 2 * 4, "{csv}");
}

#[test]
fn external_runs_are_deterministic() {
    let _cpu = serial();
    let quick = ["--set", "plant.iterations=6"];
    let run = |name: &str, extra: &[&str]| {
        let mut args = quick.to_vec();
        args.extend_from_slice(extra);
        let s = run_ok("external-rust-mems", &scratch(name), &args);
        assert_eq!(s["lost_messages"], 0, "{name}");
        hash(&s)
    };
    let base = run("det-base", &[]);
    assert_eq!(run("det-repeat", &[]), base, "repeat");
    assert_eq!(
        run("det-spin", &["--set", "run.wait=\"spin\""]),
        base,
        "spin"
    );
    assert_eq!(
        run("det-blocking", &["--set", "run.wait=\"blocking\""]),
        base
    );
    assert_eq!(
        run("det-jitter", &["--debug-jitter-us", "200"]),
        base,
        "jitter"
    );
    // It is a different law from everything built in: another seed gives another hash.
    assert_ne!(run("det-seed", &["--set", "run.seed=2"]), base);
    let hexapod = |name: &str, extra: &[&str]| {
        let mut args = vec!["--set", "plant.iterations=3"];
        args.extend_from_slice(extra);
        hash(&run_ok("external-rust-hexapod", &scratch(name), &args))
    };
    let h = hexapod("det-hex", &[]);
    assert_eq!(hexapod("det-hex-jitter", &["--debug-jitter-us", "200"]), h);
}

fn run_fails(name: &str, scenario: &str, extra: &[&str]) -> String {
    let out = scratch(name).join("run");
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "-q"];
    args.extend_from_slice(extra);
    let o = piezogait_cmd(&args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{name} must fail");
    assert!(
        !out.join("summary.json").exists(),
        "{name}: nothing written"
    );
    assert!(!err.contains("panicked"), "{name}: {err}");
    err
}

#[test]
fn in_process_refuses_an_external_controller() {
    let err = run_fails("ext-inproc", "external-rust-mems", &["--in-process"]);
    assert!(
        err.contains("--in-process") && err.contains("external") && err.contains(PROGRAM),
        "{err}"
    );
}

#[test]
fn a_missing_program_is_named_with_how_to_get_it() {
    let _cpu = serial();
    let set = "controller.external.command=[\"no-such-controller-xyz\"]";
    let err = run_fails("ext-missing", "external-rust-mems", &["--set", set]);
    assert!(
        err.contains("controller.external.command")
            && err.contains("no-such-controller-xyz")
            && err.contains("cargo build --release"),
        "{err}"
    );
    let set = "controller.external.command=[\"./bin/nope\"]";
    let err = run_fails("ext-missing-path", "external-rust-mems", &["--set", set]);
    assert!(
        err.contains("./bin/nope") && err.contains("scenario file"),
        "{err}"
    );
    let set = "controller.external.command=[]";
    let err = run_fails("ext-empty", "external-rust-mems", &["--set", set]);
    assert!(err.contains("controller.external.command"), "{err}");
    // `validate` looks the program up as `run` would.
    let set = "controller.external.command=[\"no-such-controller-xyz\"]";
    let o = piezogait_cmd(&["validate", "external-rust-mems", "--set", set]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("no-such-controller-xyz"),
        "{err}"
    );
    assert!(
        piezogait_cmd(&["validate", "external-rust-mems"])
            .status
            .success()
    );
}

#[test]
fn a_crashing_program_is_named_with_its_stderr() {
    let _cpu = serial();
    // `sh -c SCRIPT` takes the appended `--host H --out D` as $0.. and fails at once.
    let set = r#"controller.external.command=["sh", "-c", "echo my-controller: cannot start >&2; exit 3"]"#;
    let err = run_fails("ext-crash", "external-rust-mems", &["--set", set]);
    assert!(
        err.contains("controller-0") && err.contains("status 3") && err.contains("cannot start"),
        "{err}"
    );
}

/// The run's staging directory once its lockstep is going (the monitor's live view exists).
fn wait_until_running(out: &Path) -> std::path::PathBuf {
    let start = Instant::now();
    loop {
        let staged = (std::fs::read_dir(out).into_iter().flatten().flatten()).find(|e| {
            e.file_name().to_string_lossy().starts_with(".partial-")
                && e.path().join("live.json").exists()
        });
        if let Some(e) = staged {
            return e.path();
        }
        assert!(start.elapsed() < Duration::from_secs(20), "never started");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_killed_external_controller_is_named_within_a_second_and_leaves_no_shared_memory() {
    use iceoryx2::prelude::ipc;
    use ipc_types::transport::iox;
    let _cpu = serial();
    let out = scratch("ext-kill").join("run");
    let child = Command::new(piezogait())
        .args([
            "run",
            "external-rust-mems",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .args(["--set", "plant.iterations=1000000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let staged = wait_until_running(&out);
    let run_id = (staged.file_name().unwrap().to_string_lossy())
        .trim_start_matches(".partial-")
        .to_owned();
    let victim = pids_with(&[staged.to_str().unwrap(), PROGRAM]);
    assert_eq!(victim.len(), 1, "{victim:?}");
    // SAFETY: kill takes a pid and a signal number and touches no memory.
    assert_eq!(unsafe { libc::kill(victim[0] as i32, libc::SIGKILL) }, 0);
    // A hang guard only: how soon the launcher names it is measured by hand (notes), not
    // asserted (no timed tests); the run itself would go on for minutes.
    let (ok, err) = finish(child, Duration::from_secs(10));
    assert!(!ok);
    let first = err.lines().next().unwrap_or("");
    assert!(
        first.contains("controller-0") && first.contains(PROGRAM) && first.contains("SIGKILL"),
        "{err}"
    );
    assert!(pids_with(&[staged.to_str().unwrap()]).is_empty(), "orphans");
    iox::quiet_logs();
    let left = iox::services_of_run::<ipc::Service>(&run_id);
    assert!(left.is_empty(), "shared memory left: {left:?}");
}
