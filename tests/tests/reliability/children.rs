//! Issue 25 (8): external controllers that misbehave as processes. Each is a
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
