//! Helpers for piezogait's integration tests: they run the real `piezogait` binary, which
//! starts real processes over real iceoryx2 services.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// The launcher a defect test runs: `PIEZOGAIT_UNDER_TEST` if set (to show the test fails on
/// a build from before the fix), else [`piezogait`].
pub fn under_test() -> PathBuf {
    std::env::var_os("PIEZOGAIT_UNDER_TEST")
        .map(PathBuf::from)
        .unwrap_or_else(piezogait)
}

/// Builds (once per test binary) and returns the release `piezogait` launcher; its process
/// binaries sit next to it.
pub fn piezogait() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(cargo)
            .current_dir(root())
            .args([
                "build",
                "--release",
                "--quiet",
                "-p",
                "piezogait",
                "-p",
                "plant-proc",
                "-p",
                "controller-proc",
                "-p",
                "monitor",
                // The shipped external-rust-* scenarios' controller program.
                "-p",
                "piezogait-example-bang-bang",
                "--bins",
            ])
            .status()
            .expect("running cargo build");
        assert!(status.success(), "building the piezogait binaries failed");
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| root().join("target"));
        target.join("release").join("piezogait")
    })
    .clone()
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piezogait-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `piezogait ARGS`.
pub fn piezogait_cmd(args: &[&str]) -> Output {
    Command::new(piezogait())
        .current_dir(root())
        .args(args)
        .output()
        .expect("running piezogait")
}

/// Runs `piezogait run SCENARIO --out OUT EXTRA...`, asserts success, returns summary.json.
pub fn run_ok(scenario: &str, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = piezogait_cmd(&args);
    assert!(
        o.status.success(),
        "piezogait {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    summary(out)
}

pub fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// Trajectory hash of a summary.
pub fn hash(s: &serde_json::Value) -> String {
    s["trajectory_hash"]
        .as_str()
        .expect("trajectory_hash")
        .to_owned()
}

/// Waits for a spawned launcher (stderr piped) at most `limit` — a hang guard, not a timing
/// check: past it the launcher is killed and the test fails. Returns its success and stderr.
pub fn finish(mut child: Child, limit: Duration) -> (bool, String) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the launcher did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut err = String::new();
    use std::io::Read;
    if let Some(mut e) = child.stderr.take() {
        e.read_to_string(&mut err).unwrap();
    }
    (child.wait().unwrap().success(), err)
}

/// `piezogait ARGS` must succeed; returns its stdout.
pub fn ok_stdout(args: &[&str]) -> String {
    let o = piezogait_cmd(args);
    assert!(
        o.status.success(),
        "piezogait {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The cells of column `name` of a CSV text, row by row (panics naming the column if the
/// header lacks it: the file's layout is what the test checks).
pub fn csv_column<'a>(text: &'a str, name: &str) -> Vec<&'a str> {
    let header = text.lines().next().unwrap_or("");
    let col = (header.split(',').position(|h| h == name))
        .unwrap_or_else(|| panic!("no column {name:?} in {header:?}"));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap_or(""))
        .collect()
}

/// Pids of live processes whose command line contains every one of `needles` (how the tests
/// find a run's children: by the staged run directory and the role in their arguments).
pub fn pids_with(needles: &[&str]) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        let cmd = String::from_utf8_lossy(&cmd);
        if needles.iter().all(|n| cmd.contains(n)) {
            out.push(pid);
        }
    }
    out
}
