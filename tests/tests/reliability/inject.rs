//! `piezogait inject`: opt-in per run, refused plainly, and a run of another user.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use piezogait_tests::{pids_with, scratch};

use crate::common::*;

/// Starts a paced hexapod run (about 10 s of wall time) into `out`; returns it and its run
/// id, read from its plant's command line once the plant is up.
// The child is returned to the caller, which waits for it (or killed and waited for here).
#[allow(clippy::zombie_processes)]
fn paced_run(out: &Path, extra: &[&str]) -> (std::process::Child, String) {
    let mut args = vec![
        "run",
        "hexapod-tripod-open-loop",
        "--out",
        out.to_str().unwrap(),
        "--realtime",
        "0.2",
        "--set",
        "plant.iterations=100",
    ];
    args.extend_from_slice(extra);
    let mut child = Command::new(bin())
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let needle = format!("{}/.partial-", out.display());
    let start = Instant::now();
    loop {
        for pid in pids_with(&[&needle]) {
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let cmd = String::from_utf8_lossy(&cmd).into_owned();
            if cmd.contains("piezogait-plant") {
                let id = cmd
                    .split(".partial-")
                    .nth(1)
                    .unwrap()
                    .split('/')
                    .next()
                    .unwrap();
                // The plant opens its services once started; give it a moment.
                std::thread::sleep(Duration::from_millis(500));
                return (child, id.to_owned());
            }
        }
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the run never started");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Issue 16 (15): injection is opt-in per run and refused plainly without it.
#[test]
fn injection_is_opt_in_and_refused_plainly() {
    let _robot = robot_lock();
    let d = scratch("inject");
    let (mut run, id) = paced_run(&d.join("closed"), &["--set", "run.allow_inject=false"]);
    let o = pz(&["inject", "--run", &id, "friction", "0.3"]);
    assert!(run.wait().unwrap().success());
    refused(&o, &[&id, "does not allow injection", "run.allow_inject"]);
    assert!(
        !d.join("closed/events.csv").exists(),
        "a refused injection was applied"
    );
    // The shipped robot scenarios allow it.
    let scenario = std::fs::read_to_string(
        piezogait_tests::root().join("scenarios/hexapod-tripod-open-loop.toml"),
    )
    .unwrap();
    assert!(scenario.contains("allow_inject = true"));
}

/// Issue 16 (21): a run of another user is said to exist but not be accessible, not to
/// be missing.
#[test]
fn inject_into_another_users_run_says_so() {
    let _robot = robot_lock();
    let d = scratch("inject-user");
    let (mut run, id) = paced_run(&d.join("open"), &[]);
    let nobody = Command::new("setpriv")
        .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
        .arg(bin())
        .args(["inject", "--run", &id, "friction", "0.3"])
        .current_dir("/")
        .output()
        .unwrap();
    let owner = pz(&["inject", "--run", &id, "friction", "0.3"]);
    assert!(run.wait().unwrap().success());
    refused(&nobody, &[&id, "not accessible"]);
    ok(&owner);
    assert!(d.join("open/events.csv").exists());
}

/// Issue 25 (13): a run without injection that ends while `inject` waits for its service
/// is still said not to allow injection (it was said to be missing: "did not appear within
/// 5 s").
#[test]
fn a_closed_run_that_ends_during_the_wait_is_said_to_refuse_injection() {
    let _robot = robot_lock();
    let d = scratch("inject-short");
    // About 2 s of wall time: over before inject's 5 s wait for the service is up.
    let (mut run, id) = paced_run(
        &d.join("closed"),
        &[
            "--set",
            "run.allow_inject=false",
            "--set",
            "plant.iterations=20",
        ],
    );
    let o = pz(&["inject", "--run", &id, "friction", "0.3"]);
    assert!(run.wait().unwrap().success());
    refused(&o, &[&id, "does not allow injection", "run.allow_inject"]);
    assert!(!stderr(&o).contains("did not appear"), "{}", stderr(&o));
}

/// Issue 25 (13): `run.allow_inject = true` on a plant of independent joints is refused when
/// the scenario is read, naming the key and why (every injection would be refused: such a
/// plant has no body).
#[test]
fn allow_inject_on_a_plant_without_a_body_is_refused() {
    for cmd in ["validate", "run"] {
        let d = scratch("inject-joint");
        let out = d.join("out");
        let mut args = vec![cmd, "saa-mems", "--set", "run.allow_inject=true"];
        if cmd == "run" {
            args.extend(["--out", out.to_str().unwrap()]);
        }
        let o = pz(&args);
        refused(
            &o,
            &["run.allow_inject", "no body", "plant.model = \"robot\""],
        );
        assert!(!out.exists(), "{cmd} wrote {out:?}");
    }
    // The robot scenarios keep it.
    ok(&pz(&[
        "validate",
        "hexapod-tripod-flat",
        "--set",
        "run.allow_inject=true",
    ]));
}

/// Issue 23 (5): 20 injections at once into one run each hear their own answer from the
/// plant (applied: the rendezvous and time it landed at, as logged; refused: why, naming
/// its own leg), none fails for another injector's port, and `replay` reproduces the run.
#[test]
fn twenty_concurrent_injections_each_hear_their_own_answer() {
    let _robot = robot_lock();
    let d = scratch("inject-twenty");
    let out = d.join("open");
    let (mut run, id) = paced_run(&out, &[]);
    // 15 frictions of distinct values, 5 joints of legs the hexapod does not have.
    let args: Vec<Vec<String>> = (0..20)
        .map(|i| {
            let what: Vec<String> = if i % 4 == 3 {
                vec![
                    "joint".into(),
                    format!("{}", 10 + i),
                    "0".into(),
                    "1".into(),
                    "1".into(),
                ]
            } else {
                vec!["friction".into(), format!("0.{}7", 10 + i)]
            };
            [vec!["inject".to_owned(), "--run".into(), id.clone()], what].concat()
        })
        .collect();
    let children: Vec<std::process::Child> = args
        .iter()
        .map(|a| {
            Command::new(bin())
                .args(a)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let answers: Vec<(u32, std::process::Output)> = children
        .into_iter()
        .map(|c| (c.id(), c.wait_with_output().unwrap()))
        .collect();
    assert!(run.wait().unwrap().success());
    let log = std::fs::read_to_string(out.join("events.csv")).unwrap();
    for (i, (pid, o)) in answers.iter().enumerate() {
        let (so, se) = (stdout(o), stderr(o));
        assert!(!se.contains("another process"), "injector {i}: {se}");
        if i % 4 == 3 {
            refused(o, &[&id, &format!("leg: is {}", 10 + i), "has 6 legs"]);
            continue;
        }
        ok(o);
        let value = format!("0.{}7", 10 + i);
        assert!(
            so.contains(&format!("(injection {pid})")) && so.contains("applied at rendezvous"),
            "injector {i}: {so}"
        );
        // The time it says it landed at is its own row's in events.csv.
        let said: f64 = so
            .split("simulation time ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("no time in {so:?}"));
        let row = log
            .lines()
            .find(|l| l.contains(&format!(",friction,{value},")))
            .unwrap_or_else(|| panic!("friction {value} is not in events.csv: {log}"));
        let t_ns: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
        assert!((said - t_ns * 1e-9).abs() < 1e-6, "{said} vs {row}");
    }
    assert_eq!(log.lines().count(), 1 + 15, "{log}");
    let o = pz(&["replay", out.to_str().unwrap()]);
    ok(&o);
    assert!(
        stdout(&o).contains("identical to the original"),
        "{}",
        stdout(&o)
    );
}
