//! What the tests share: the launcher under test, running it with a deadline, and checks
//! of a clean refusal.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use piezogait_tests::root;

/// The launcher under test.
pub fn bin() -> PathBuf {
    piezogait_tests::under_test()
}

/// Robot runs take this: two at once on 2 shared cores would make the paced ones overrun.
static ROBOT: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub fn robot_lock() -> std::sync::MutexGuard<'static, ()> {
    ROBOT.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `piezogait ARGS` in `dir`, killed after `limit` (then `None`: it hung or ran on).
pub fn run_in(dir: &Path, args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = Command::new(bin())
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting piezogait");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("waiting").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `piezogait ARGS` from the workspace root within a minute; its output.
pub fn pz(args: &[&str]) -> Output {
    run_in(&root(), args, Duration::from_secs(60))
        .unwrap_or_else(|| panic!("piezogait {args:?} did not finish within 60 s"))
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `o` failed cleanly (exit 1, or 2 for a flag the parser refused; no panic, no abort)
/// with an error containing every needle.
pub fn refused(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "status {:?}: {e}",
        o.status
    );
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "the error lacks {n:?}: {e}");
    }
}

pub fn ok(o: &Output) {
    assert!(o.status.success(), "status {:?}: {}", o.status, stderr(o));
}

pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().into_string().unwrap())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The shipped scenario `name` with `from` replaced by `to`, written to `path`.
pub fn edited(name: &str, from: &str, to: &str, path: &Path) {
    let text = std::fs::read_to_string(root().join(format!("scenarios/{name}.toml"))).unwrap();
    assert!(text.contains(from), "{name} has no {from:?}");
    std::fs::write(path, text.replace(from, to)).unwrap();
}
