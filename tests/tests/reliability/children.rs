//! Issue 25 (8, 9, 10, 15): external controllers that misbehave as processes. Each is a
//! `sh -c SCRIPT` controller (`sh` takes the appended `--host H --out D` as `$0 $1 $2 $3`)
//! on the shipped `external-rust-mems`; the ones that must finish exec the shipped example
//! program after their misdeed. Limits on how long a run may take are hang guards, not
//! timings: the misdeeds would hold the run for 60 s or more.

use std::path::{Path, PathBuf};
use std::time::Duration;

use piezogait_tests::scratch;

use crate::common::*;

/// The shipped example controller program beside the launcher under test.
fn bang_bang() -> PathBuf {
    bin().with_file_name("piezogait-example-bang-bang")
}

/// `--set` of `controller.external.command` to `sh -c script`.
fn sh_controller(script: &str) -> String {
    let command = serde_json::to_string(&["sh", "-c", script]).unwrap();
    format!("controller.external.command={command}")
}

/// `piezogait run external-rust-mems --out OUT -q --set SETS...` within `limit`.
fn run_external(out: &Path, sets: &[String], limit: Duration) -> Option<std::process::Output> {
    let mut args = vec![
        "run".to_owned(),
        "external-rust-mems".to_owned(),
        "--out".to_owned(),
        out.display().to_string(),
        "-q".to_owned(),
    ];
    for s in sets {
        args.extend(["--set".to_owned(), s.clone()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run_in(&piezogait_tests::root(), &args, limit)
}

/// Whether process `pid` still runs as `comm` (a zombie has ended; a reused pid is another).
fn alive(pid: u32, comm: &str) -> bool {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let state = stat
        .rsplit(')')
        .next()
        .and_then(|r| r.split_whitespace().next());
    stat.contains(&format!("({comm})")) && !matches!(state, Some("Z" | "X") | None)
}

/// The run id in a controller's `--host DIR/.partial-<run id>/controller-0.host.json`.
fn run_id_of_host(host: &str) -> String {
    let dir = Path::new(host).parent().unwrap().file_name().unwrap();
    let dir = dir.to_string_lossy();
    dir.strip_prefix(".partial-").unwrap_or(&dir).to_owned()
}

/// Nothing of run `run_id` is left: no process, no iceoryx2 service.
fn nothing_left(run_id: &str, sleep_pid: u32) {
    use iceoryx2::prelude::ipc;
    use ipc_types::transport::iox;
    assert!(
        !alive(sleep_pid, "sleep"),
        "the background sleep {sleep_pid} lives on"
    );
    assert!(
        piezogait_tests::pids_with(&[run_id]).is_empty(),
        "processes of the run are left"
    );
    iox::quiet_logs();
    let left = iox::services_of_run::<ipc::Service>(run_id);
    assert!(left.is_empty(), "shared memory left: {left:?}");
}

/// Best effort: a test that failed must not leave its sleep behind.
fn reap_sleep(pid: u32) {
    if alive(pid, "sleep") {
        // SAFETY: kill takes a pid and a signal number and touches no memory.
        unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    }
}

/// Defect 8: a controller that leaves `sleep 60 &` behind (holding its stderr) and then runs
/// the example program: the 20-iteration run finishes (before, the launcher waited 60 s for
/// the pipe the sleep held) and the sleep is stopped with its group.
#[test]
fn a_background_child_of_a_finished_controller_neither_holds_the_run_nor_survives_it() {
    let _cpu = robot_lock();
    let d = scratch("bg-exec");
    let info = d.join("sleep.pid");
    let script = format!(
        "sleep 60 & echo $! > '{}'; exec '{}' \"$0\" \"$@\"",
        info.display(),
        bang_bang().display()
    );
    let out = d.join("run");
    let o = run_external(&out, &[sh_controller(&script)], Duration::from_secs(30));
    let pid: u32 = (std::fs::read_to_string(&info).unwrap().trim().parse()).unwrap();
    reap_sleep_after(pid, || {
        let o = o.expect("the run did not finish within 30 s (the sleep holds it)");
        ok(&o);
        let s = piezogait_tests::summary(&out);
        assert_eq!(s["lost_messages"], 0);
        nothing_left(s["run_id"].as_str().unwrap(), pid);
    });
}

/// Defect 8: the same controller exits 1 instead: it is named at once (before, after 60 s,
/// the plant was blamed for timing out) and nothing of the run is left.
#[test]
fn a_controller_that_exits_leaving_a_background_child_is_named() {
    let _cpu = robot_lock();
    let d = scratch("bg-exit");
    let info = d.join("sleep.pid");
    let script = format!(
        "sleep 60 & echo $! \"$1\" > '{}'; echo my-controller: giving up >&2; exit 1",
        info.display()
    );
    let o = run_external(
        &d.join("run"),
        &[sh_controller(&script)],
        Duration::from_secs(30),
    );
    let text = std::fs::read_to_string(&info).unwrap();
    let (pid, host) = text.trim().split_once(' ').unwrap();
    let pid: u32 = pid.parse().unwrap();
    reap_sleep_after(pid, || {
        let o = o.expect("the run did not fail within 30 s (the sleep holds it)");
        refused(&o, &["status 1", "my-controller: giving up"]);
        let e = stderr(&o);
        let first = e.lines().next().unwrap_or("");
        assert!(
            first.contains("controller-0") && !first.contains("plant"),
            "the controller is to blame: {e}"
        );
        nothing_left(&run_id_of_host(host), pid);
    });
}

/// Runs `check`, then kills the sleep `pid` if it is still there (a failed check leaves it).
fn reap_sleep_after(pid: u32, check: impl FnOnce() + std::panic::UnwindSafe) {
    let r = std::panic::catch_unwind(check);
    reap_sleep(pid);
    if let Err(e) = r {
        std::panic::resume_unwind(e);
    }
}

/// Runs `piezogait ARGS` (stderr into `err`) within `limit`; its exit status and the
/// launcher's own peak resident memory in KiB. The peak is `/proc/PID/status`'s VmHWM,
/// sampled while the launcher lives: `wait4`'s `ru_maxrss` cannot be used, because Linux
/// carries the forking parent's (this test's) resident size into a child across `exec`, so
/// it measured this test process as much as the launcher.
fn run_measured(args: &[&str], err: &Path, limit: Duration) -> (bool, u64) {
    use std::process::{Command, Stdio};
    let mut child = Command::new(bin())
        .current_dir(piezogait_tests::root())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(err).unwrap())
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    let start = std::time::Instant::now();
    let mut peak = 0;
    loop {
        // A zombie has no VmHWM line: the last sample before the exit stands.
        let hwm = std::fs::read_to_string(&status_file).ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_owned();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        });
        peak = peak.max(hwm.unwrap_or(0));
        if let Some(status) = child.try_wait().unwrap() {
            return (status.success(), peak);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("piezogait {args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A controller that writes `mib` MiB of `x` without a newline to stderr, then runs the
/// example program (`then = "exec"`) or exits 1 (`then = "exit"`).
fn flooding(mib: u64, then: &str) -> String {
    let flood = format!("head -c {} /dev/zero | tr '\\0' x >&2", mib << 20);
    match then {
        "exec" => format!("{flood}; exec '{}' \"$0\" \"$@\"", bang_bang().display()),
        _ => format!("{flood}; exit 1"),
    }
}

/// Defect 9: 20 MiB of stderr without a newline is bounded on disk: `controller-0.stderr` keeps the bound (default 1 MiB; `run.stderr_limit_bytes`) and a line
/// counting what it dropped (before, all 20 MiB), and a failing flood still names the child.
#[test]
fn a_flood_of_stderr_is_bounded_in_memory_and_on_disk() {
    let _cpu = robot_lock();
    let d = scratch("flood");
    let args = |out: &Path, sets: &[String]| -> Vec<String> {
        let mut a = ["run", "external-rust-mems", "--out"]
            .map(String::from)
            .to_vec();
        a.extend([out.display().to_string(), "-q".into()]);
        for s in sets {
            a.extend(["--set".to_owned(), s.clone()]);
        }
        a
    };
    let measured = |name: &str, sets: &[String]| {
        let out = d.join(name);
        let a = args(&out, sets);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let err = d.join(format!("{name}.err"));
        let (ok, rss) = run_measured(&a, &err, Duration::from_secs(60));
        (ok, rss, out, std::fs::read_to_string(&err).unwrap())
    };
    let (ok_quiet, quiet, _, e) = measured("quiet", &[]);
    assert!(ok_quiet, "{e}");
    let (ok, flood, out, e) = measured("flood", &[sh_controller(&flooding(20, "exec"))]);
    assert!(ok, "{e}");
    println!("launcher peak RSS: quiet run {quiet} KiB, 20 MiB flood {flood} KiB");
    // The launcher keeps a bounded head, tail and last lines (at most ~2 MiB at the default
    // limit); before the bound it held the whole flood (a 1.5 GB flood: 1.48 GB peak). 8 MiB
    // of slack is far below the 20 MiB a kept flood adds and far above allocator noise.
    assert!(
        flood <= quiet + 8 * 1024,
        "the launcher's peak grew from {quiet} KiB to {flood} KiB with a 20 MiB flood"
    );
    let check_file = |out: &Path, limit: u64| {
        let f = std::fs::read(out.join("controller-0.stderr")).unwrap();
        assert!(
            f.len() as u64 <= limit + 64,
            "{} bytes kept of a {limit} limit",
            f.len()
        );
        let text = String::from_utf8_lossy(&f);
        let dropped: u64 = (text.split("[piezogait: ").nth(1))
            .and_then(|r| r.split(" bytes dropped]").next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no dropped-bytes line in {}", text.len()));
        assert!(dropped >= (20 << 20) - limit, "{dropped}");
        assert!(text.starts_with("xxx"), "the first bytes are kept");
    };
    check_file(&out, 1 << 20);
    let limit = "run.stderr_limit_bytes=65536".to_owned();
    let (ok, _, out, e) = measured(
        "small",
        &[limit.clone(), sh_controller(&flooding(20, "exec"))],
    );
    assert!(ok, "{e}");
    check_file(&out, 65536);
    let o = run_external(
        &d.join("fail"),
        &[limit, sh_controller(&flooding(20, "exit"))],
        Duration::from_secs(60),
    )
    .expect("the failing flood did not finish within 60 s");
    refused(&o, &["controller-0", "status 1"]);
    assert!(
        stderr(&o).len() < 16 << 10,
        "{} bytes of error",
        stderr(&o).len()
    );
    // The key is checked like every [run] key.
    let o = run_external(
        &d.join("bad"),
        &["run.stderr_limit_bytes=10".to_owned()],
        Duration::from_secs(60),
    )
    .unwrap();
    refused(&o, &["run.stderr_limit_bytes", "4096..=1073741824"]);
}

/// Defect 10: a controller that exits with status 0 at once, never joining the run, is named
/// as having left early (before, the plant was blamed after `run.timeout_s`).
#[test]
fn a_controller_that_exits_0_at_once_is_named() {
    let _cpu = robot_lock();
    let d = scratch("exit0");
    let sets = [sh_controller("exit 0"), "run.timeout_s=1".to_owned()];
    let o = run_external(&d.join("run"), &sets, Duration::from_secs(30)).unwrap();
    refused(&o, &["before the run ended", "controller-0.json"]);
    let e = stderr(&o);
    let first = e.lines().next().unwrap_or("");
    assert!(
        first.contains("controller-0") && first.contains("status 0") && !first.contains("plant"),
        "{e}"
    );
}

/// Defect 10: a controller that runs but never opens its services is named when the plant
/// times out waiting for it (before, the plant was blamed).
#[test]
fn a_controller_that_never_connects_is_named() {
    let _cpu = robot_lock();
    let d = scratch("never");
    let info = d.join("sleep.pid");
    let script = format!("sleep 600 & echo $! > '{}'; wait", info.display());
    let sets = [sh_controller(&script), "run.timeout_s=1".to_owned()];
    let o = run_external(&d.join("run"), &sets, Duration::from_secs(30));
    let pid: u32 = (std::fs::read_to_string(&info).unwrap().trim().parse()).unwrap();
    reap_sleep_after(pid, || {
        let o = o.expect("the run did not fail within 30 s");
        refused(&o, &["never connected"]);
        let e = stderr(&o);
        let first = e.lines().next().unwrap_or("");
        assert!(
            first.starts_with("error: controller-0") || first.starts_with("controller-0"),
            "{e}"
        );
        assert!(!alive(pid, "sleep"), "the sleep lives on");
    });
}

/// Defect 15: a child's stderr echoed to the terminal has its control characters escaped
/// (before, `ESC[2J` cleared the user's screen).
#[test]
fn a_childs_escape_sequences_are_not_echoed_raw() {
    let _cpu = robot_lock();
    let d = scratch("escape-seq");
    let script = "printf 'boom\\033[2J\\r\\n' >&2; exit 1";
    let o = run_external(
        &d.join("run"),
        &[sh_controller(script)],
        Duration::from_secs(30),
    )
    .unwrap();
    refused(&o, &["controller-0", "status 1", "boom\\x1b[2J"]);
    let e = stderr(&o);
    assert!(!e.contains('\x1b') && !e.contains('\r'), "{e:?}");
}
