//! Issue 2 acceptance: real processes, lossless lockstep, determinism, failure handling.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use piezogait_tests::{hash, pids_with, piezogait_cmd, run_ok, scratch, summary};

const SCENARIO: &str = "open-loop-mems";

/// Tests whose runs busy-wait (`run.wait = spin`) take this, and so does the SIGKILL test,
/// whose 1 s reaction bound must not compete with spinning processes for the 2 cores.
static CPU: std::sync::Mutex<()> = std::sync::Mutex::new(());
/// Two legs (two controller processes) with measurement noise, so determinism covers the
/// noise streams too.
const TWO_LEGS: [&str; 6] = [
    "--set",
    "plant.legs=2",
    "--set",
    "plant.noise_sigma=0.01",
    "--set",
    "plant.iterations=20",
];

#[test]
fn multi_process_run_has_distinct_processes_and_loses_nothing() {
    let d = scratch("distinct");
    let s = run_ok(SCENARIO, &d, &TWO_LEGS);
    assert_eq!(s["mode"], "multi-process");
    let procs = s["processes"].as_array().unwrap();
    let roles: Vec<&str> = procs.iter().map(|p| p["role"].as_str().unwrap()).collect();
    assert_eq!(roles.iter().filter(|r| **r == "controller").count(), 2);
    assert!(roles.contains(&"plant") && roles.contains(&"monitor"));
    let pids: BTreeSet<u64> = procs.iter().map(|p| p["pid"].as_u64().unwrap()).collect();
    assert_eq!(pids.len(), procs.len(), "every process has its own pid");
    assert!(!pids.contains(&u64::from(std::process::id())));
    assert_eq!(s["lost_messages"], 0);
    assert_eq!(s["monitor_counts_match"], true);
    assert_eq!(s["messages"]["power"], s["monitor_received"]["power"]);
    assert_eq!(s["messages"]["end"], 1);
    // 20 iterations × (start + 1 sample) + shutdown, per leg.
    assert_eq!(s["messages"]["leg/0/obs"], 41);
    assert_eq!(s["messages"]["leg/1/cmd"], 41);
    assert_eq!(s["schema_version"], 3);
}

/// The feedback path too: SAA's commands depend on every noisy measurement.
#[test]
fn closed_loop_hash_is_identical_across_modes_and_jitter() {
    let _cpu = CPU.lock().unwrap_or_else(|e| e.into_inner());
    let args = ["--set", "plant.legs=2", "--set", "plant.iterations=30"];
    let base = hash(&run_ok("saa-mems", &scratch("cl-base"), &args));
    let variants: [&[&str]; 3] = [
        &["--in-process"],
        &["--set", "run.wait=spin"],
        &["--debug-jitter-us", "200"],
    ];
    for (i, v) in variants.iter().enumerate() {
        let mut a = args.to_vec();
        a.extend_from_slice(v);
        assert_eq!(
            hash(&run_ok("saa-mems", &scratch(&format!("cl-{i}")), &a)),
            base,
            "{v:?}"
        );
    }
}

#[test]
fn hash_is_identical_across_repeats_modes_wait_strategies_and_jitter() {
    let _cpu = CPU.lock().unwrap_or_else(|e| e.into_inner());
    let base = {
        let d = scratch("hash-base");
        hash(&run_ok(SCENARIO, &d, &TWO_LEGS))
    };
    let variants: [&[&str]; 5] = [
        &[],
        &["--in-process"],
        &["--set", "run.wait=spin"],
        &["--debug-jitter-us", "200"],
        &["--set", "run.legs_per_process=2"],
    ];
    for (i, v) in variants.iter().enumerate() {
        let d = scratch(&format!("hash-{i}"));
        let mut args = TWO_LEGS.to_vec();
        args.extend_from_slice(v);
        let s = run_ok(SCENARIO, &d, &args);
        assert_eq!(hash(&s), base, "variant {v:?} changed the trajectory");
    }
    let d = scratch("hash-seed");
    let mut args = TWO_LEGS.to_vec();
    args.extend_from_slice(&["--set", "run.seed=2"]);
    assert_ne!(
        hash(&run_ok(SCENARIO, &d, &args)),
        base,
        "the seed must matter"
    );
}

#[test]
fn sigkill_of_a_controller_is_reported_by_name_and_the_next_run_is_clean() {
    let _cpu = CPU.lock().unwrap_or_else(|e| e.into_inner());
    let d = scratch("sigkill");
    let out = d.join("run");
    let mut child = std::process::Command::new(piezogait_tests::piezogait())
        .args([
            "run",
            SCENARIO,
            "--out",
            out.to_str().unwrap(),
            "--set",
            "plant.iterations=1000000",
        ])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let needle = format!("{}/.partial-", out.display());
    let start = Instant::now();
    let victim = loop {
        let found: Vec<u32> = pids_with(&[&needle])
            .into_iter()
            .filter(|p| {
                let cmd = std::fs::read(format!("/proc/{p}/cmdline")).unwrap_or_default();
                String::from_utf8_lossy(&cmd).contains("piezogait-controller")
            })
            .collect();
        if let Some(p) = found.first() {
            break *p;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "controller never started"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    std::thread::sleep(Duration::from_millis(300));
    let killed_at = Instant::now();
    unsafe_kill(victim);
    let status = child.wait().unwrap();
    let took = killed_at.elapsed();
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!status.success());
    assert!(
        took < Duration::from_secs(1),
        "launcher took {took:?} to notice"
    );
    assert!(
        err.contains("controller-0") && err.contains("SIGKILL"),
        "{err}"
    );
    assert!(!out.exists(), "no half-written output directory");
    assert!(
        pids_with(&[&needle]).is_empty(),
        "the other processes were stopped"
    );
    let d2 = scratch("after-sigkill");
    let s = run_ok(SCENARIO, &d2, &[]);
    assert_eq!(s["lost_messages"], 0);
}

fn unsafe_kill(pid: u32) {
    let ok = std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -9 {pid}");
}

#[test]
fn two_simultaneous_runs_both_succeed_with_their_own_results() {
    let (a, b) = (scratch("twin-a"), scratch("twin-b"));
    let ta = std::thread::spawn({
        let a = a.clone();
        move || run_ok(SCENARIO, &a, &TWO_LEGS)
    });
    let tb = std::thread::spawn({
        let b = b.clone();
        move || {
            run_ok(
                SCENARIO,
                &b,
                &[&TWO_LEGS[..], &["--set", "run.seed=5"]].concat(),
            )
        }
    });
    let (sa, sb) = (ta.join().unwrap(), tb.join().unwrap());
    assert_ne!(sa["run_id"], sb["run_id"]);
    let ra = run_ok(SCENARIO, &scratch("twin-ref-a"), &TWO_LEGS);
    assert_eq!(hash(&sa), hash(&ra), "run A is the same as A alone");
    assert_ne!(hash(&sa), hash(&sb));
    assert_eq!(summary(&b)["seed"], 5);
}

fn refused(extra: &[&str], must_name: &str) {
    let d = scratch("refused");
    let out = d.join("never");
    let mut args = vec!["run", SCENARIO, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = piezogait_cmd(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{extra:?} was accepted");
    assert!(
        err.contains(must_name),
        "error does not name {must_name}: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "output directory left behind for {extra:?}");
}

#[test]
fn bad_scenarios_are_refused_naming_the_key_and_leave_nothing() {
    refused(&["--set", "plant.bogus_key=1"], "bogus_key");
    refused(
        &["--set", "plant.step_period_s=-0.2"],
        "plant.step_period_s",
    );
    refused(&["--set", "plant.step_period_s=nan"], "plant.step_period_s");
    refused(
        &["--set", "controller.open_loop.toggles_s=[0.001, nan]"],
        "toggles_s",
    );
    refused(&["--set", "run.wait=sometimes"], "run.wait");
    let d = scratch("bad-file");
    let f = d.join("bad.toml");
    std::fs::write(&f, "[plant]\npreset = \"mems-leg\"\niterations = 2\nwobble = 3\n[controller]\nkind = \"open-loop\"\n").unwrap();
    let out = d.join("o");
    let o = piezogait_cmd(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("wobble"));
    assert!(!out.exists());
}
