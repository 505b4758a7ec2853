//! Issue 16 (reliability), the lockstep-liveness and memory part (the launcher's part is
//! `tests/reliability/`): each test fails on the code
//! before the fix. A stopped controller is named (defect 5), a foreign subscriber is refused
//! (defects 5, 15), signals to the launcher leave no orphans (defect 4), a full disk is
//! reported with the file that failed and never as a panic (defect 7), memory does not grow
//! with the run's length (defect 6), and `bench ipc --rounds` is bounded (defect 12).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use piezogait_tests::{finish, pids_with, piezogait, run_ok, scratch};

/// The tests here start long runs on the 2 cores: one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: kill takes a pid and a signal number and touches no memory.
    assert_eq!(
        unsafe { libc::kill(pid as i32, sig) },
        0,
        "kill {sig} {pid}"
    );
}

/// A long 2-leg run into `out`, started in the background.
fn start_long_run(out: &Path, extra: &[&str]) -> Child {
    Command::new(piezogait())
        .args([
            "run",
            "open-loop-mems",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .args(["--set", "plant.legs=2", "--set", "plant.iterations=1000000"])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The run's staging directory once its lockstep is going (the monitor's live view exists).
fn wait_until_running(out: &Path) -> PathBuf {
    let start = Instant::now();
    loop {
        let staged = std::fs::read_dir(out)
            .into_iter()
            .flatten()
            .flatten()
            .find(|e| {
                e.file_name().to_string_lossy().starts_with(".partial-")
                    && e.path().join("live.json").exists()
            });
        if let Some(e) = staged {
            return e.path();
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Defect 5: SIGSTOP controller-0 of a 2-leg run. The plant (which knows whom it waits for)
/// must name controller-0; before, the healthy controller-1 was blamed for timing out.
#[test]
fn a_stopped_controller_is_named_not_its_healthy_peer() {
    let _cpu = serial();
    let out = scratch("sigstop").join("run");
    let child = start_long_run(&out, &["--set", "run.timeout_s=2"]);
    let staged = wait_until_running(&out);
    let staged = staged.to_str().unwrap();
    let victim = pids_with(&[staged, "piezogait-controller", "controller-0.host.json"]);
    assert_eq!(victim.len(), 1, "{victim:?}");
    signal(victim[0], libc::SIGSTOP);
    let (ok, err) = finish(child, Duration::from_secs(20));
    assert!(!ok);
    let first = err.lines().next().unwrap_or("");
    assert!(
        first.contains("controller-0") && !first.contains("controller-1"),
        "{err}"
    );
    assert!(pids_with(&[staged]).is_empty(), "every process was stopped");
}

/// Defects 5 and 15: a process that subscribes to a running run's `leg/0/obs` (and would
/// never read) is refused, and the run finishes; before, it was accepted and the run failed
/// after ~11 s blaming controller-0.
#[test]
fn a_foreign_subscriber_is_refused_and_the_run_goes_on() {
    use iceoryx2::prelude::ipc;
    use ipc_types::transport::iox::{self, IoxReceiver, StreamShape};
    let _cpu = serial();
    let out = scratch("foreign").join("run");
    let child = Command::new(piezogait())
        .args([
            "run",
            "open-loop-mems",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .args(["--set", "plant.legs=2", "--set", "plant.iterations=20000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let staged = wait_until_running(&out);
    let name = staged.file_name().unwrap().to_string_lossy().into_owned();
    let run_id = name.trim_start_matches(".partial-");
    let names = ipc_types::services::RunServices::new(run_id).unwrap();
    iox::quiet_logs();
    let node = iox::create_node::<ipc::Service>("foreign-subscriber").unwrap();
    let obs = names.observations(0);
    let f = iox::open_stream::<_, ipc_types::Observation>(&node, &obs, StreamShape::LOCKSTEP);
    let refused = f.and_then(|f| IoxReceiver::new(&f, &obs).map(|_| ()));
    let e = refused.expect_err("a second subscriber must be refused");
    assert!(e.to_string().contains("refused"), "{e}");
    drop(node);
    let (ok, err) = finish(child, Duration::from_secs(120));
    assert!(ok, "the run must go on: {err}");
}

/// Defect 4: SIGINT and SIGTERM to the launcher stop its children (it says so) and leave no
/// staging directory; before, the children ran on to the end.
#[test]
fn sigint_and_sigterm_to_the_launcher_stop_its_children() {
    let _cpu = serial();
    for (sig, name) in [(libc::SIGTERM, "SIGTERM"), (libc::SIGINT, "SIGINT")] {
        let out = scratch(&format!("signal-{sig}")).join("run");
        let child = start_long_run(&out, &[]);
        let staged = wait_until_running(&out);
        let pid = child.id();
        signal(pid, sig);
        let (ok, err) = finish(child, Duration::from_secs(10));
        assert!(!ok, "{name}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(
            pids_with(&[staged.to_str().unwrap()]).is_empty(),
            "{name}: orphans"
        );
        assert!(!staged.exists(), "{name}: the staging directory is left");
    }
}

/// Defect 4: a SIGKILLed launcher cannot clean up, but its children notice on their own
/// (PR_SET_PDEATHSIG) and die at once.
#[test]
fn a_sigkilled_launcher_leaves_no_orphans() {
    let _cpu = serial();
    let out = scratch("launcher-sigkill").join("run");
    let mut child = start_long_run(&out, &[]);
    let staged = wait_until_running(&out);
    let staged = staged.to_str().unwrap().to_owned();
    assert_eq!(
        pids_with(&[&staged]).len(),
        4,
        "plant, two controllers, monitor"
    );
    signal(child.id(), libc::SIGKILL);
    let _ = child.wait();
    let start = Instant::now();
    // A hang guard, not a timing: children that outlive the launcher never go.
    while !pids_with(&[&staged]).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "orphans: {:?}",
            pids_with(&[&staged])
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // The next run removes what they left in shared memory and succeeds.
    let s = run_ok("open-loop-mems", &scratch("after-launcher-sigkill"), &[]);
    assert_eq!(s["lost_messages"], 0);
}

/// Defect 7: a role whose stderr cannot be written (a full disk under its `.stderr` file)
/// reports failure by its exit status, 1; before, its final error print panicked (101).
#[test]
fn a_role_with_a_full_stderr_exits_1_not_101() {
    let bin = piezogait().parent().unwrap().to_owned();
    for role in [
        "piezogait-plant",
        "piezogait-controller",
        "piezogait-monitor",
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let status = Command::new(bin.join(role))
            .arg("--no-such-flag")
            .stderr(full)
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(1), "{role}: {status}");
    }
}

/// Defect 7: a run into a full file system fails naming the file and the cause (ENOSPC), not
/// "status 101 (no output on stderr)". A 1 MiB tmpfs needs root; as another user this test
/// only checks that it may not mount.
#[test]
fn a_full_disk_is_reported_with_the_file_that_failed() {
    let _cpu = serial();
    let mnt = scratch("tiny-tmpfs");
    let mounted = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=1m",
            "tmpfs",
            mnt.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    // SAFETY: geteuid has no preconditions.
    if !mounted {
        assert_ne!(
            unsafe { libc::geteuid() },
            0,
            "root could not mount a tmpfs"
        );
        return;
    }
    let o = Command::new(piezogait())
        .args([
            "run",
            "saa-mems",
            "--out",
            mnt.join("run").to_str().unwrap(),
            "-q",
        ])
        .args([
            "--set",
            "plant.iterations=20000",
            "--set",
            "plant.truth_probe_s=0.002",
        ])
        .output()
        .unwrap();
    let _ = Command::new("umount").arg(&mnt).status();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("No space left on device"), "{err}");
    assert!(
        err.contains(".csv") || err.contains(".json"),
        "names the file: {err}"
    );
    assert!(
        !err.contains("status 101") && !err.contains("no output on stderr"),
        "{err}"
    );
}

/// Peak resident memory (KiB) per role of a 2-leg saa-mems run of `iterations`.
fn peak_rss(iterations: u64, extra: &[&str]) -> Vec<(String, u64)> {
    let d = scratch(&format!("rss-{iterations}-{}", extra.len()));
    let it = format!("plant.iterations={iterations}");
    let mut args = vec!["--set", "plant.legs=2", "--set", &it];
    args.extend_from_slice(extra);
    let s = run_ok("saa-mems", &d, &args);
    let _ = std::fs::remove_dir_all(&d);
    let procs = s["processes"].as_array().unwrap();
    let rss = |p: &serde_json::Value| p["peak_rss_kib"].as_u64().expect("peak_rss_kib");
    let name = |p: &serde_json::Value| format!("{} {}", p["role"], p["legs"]);
    procs.iter().map(|p| (name(p), rss(p))).collect()
}

/// Defect 6: memory does not grow with the run's length. Twenty times the iterations (30 000
/// per leg) must stay within 3 MiB of the short run in every process; before, the records kept
/// in memory grew every process by ≈ 175–880 B per leg-iteration (≈ 10–50 MiB here).
#[test]
fn memory_does_not_grow_with_the_run_length() {
    let _cpu = serial();
    for extra in [&[][..], &["--in-process"][..]] {
        let (short, long) = (peak_rss(1_500, extra), peak_rss(30_000, extra));
        println!("{extra:?} 1500 iterations: {short:?}; 30000: {long:?}");
        for ((role, a), (_, b)) in short.iter().zip(&long) {
            assert!(
                *b <= a + 3 * 1024,
                "{extra:?} {role}: {a} KiB → {b} KiB over 20× the iterations"
            );
        }
    }
}

/// Defect 12: `bench ipc --rounds` has a range; an absurd count is refused at once, naming
/// the flag and the range (before, `--rounds 1000000000000` ran for ever).
#[test]
fn bench_ipc_rounds_are_bounded() {
    let mut child = Command::new(piezogait())
        .args(["bench", "ipc", "--rounds", "1000000000000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("bench ipc --rounds 1e12 was accepted and ran");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--rounds") && err.contains("10000000"),
        "{err}"
    );
}
