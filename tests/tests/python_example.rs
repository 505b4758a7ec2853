//! Issue 17, point 5: `python/examples/load_run.py` loads a fresh run and a 3-seed sweep with
//! one `pandas.read_csv` per file and writes its figure. The frames it read have the row counts
//! the run fixes: one iterations row per iteration, 2·Q instants rows per iteration (applied and
//! estimate, Q switching instants), one measured row per measurement used.
//!
//! Needs a python with pandas and matplotlib (`$PIEZOGAIT_PYTHON`, else `.venv/bin/python3`,
//! else `python3`; `pip install -r python/requirements.txt`). Without one the test says
//! SKIPPED and passes — unless `$PIEZOGAIT_PYTHON` is set, as `.ci/run` sets it: then that
//! python must have them, so CI always runs the example.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

use piezogait_tests::{piezogait_cmd, root, run_ok, scratch};

fn has_pandas(p: &PathBuf) -> bool {
    Command::new(p)
        .args(["-c", "import pandas, matplotlib"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn python_with_pandas() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("PIEZOGAIT_PYTHON").map(PathBuf::from) {
        assert!(
            has_pandas(&p),
            "PIEZOGAIT_PYTHON={p:?} lacks pandas or matplotlib (python/requirements.txt)"
        );
        return Some(p);
    }
    [root().join(".venv/bin/python3"), PathBuf::from("python3")]
        .into_iter()
        .find(has_pandas)
}

#[test]
fn the_pandas_example_loads_a_run_and_a_sweep() {
    let Some(python) = python_with_pandas() else {
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED the pandas example: no python3 with pandas and matplotlib"
        );
        return;
    };
    let (run_dir, sweep_dir) = (scratch("pandas-run"), scratch("pandas-sweep"));
    let iterations = 20u64;
    let set = format!("plant.iterations={iterations}");
    let s = run_ok("saa-mems", &run_dir, &["--set", &set]);
    let o = piezogait_cmd(&[
        "sweep",
        "saa-mems",
        "--seeds",
        "3",
        "--set",
        &set,
        "--in-process",
        "--out",
        sweep_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = run_dir.join("figure.png");
    let o = Command::new(&python)
        .arg(root().join("python/examples/load_run.py"))
        .args([&run_dir, &sweep_dir])
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = |file: &str| -> u64 {
        let line = out.lines().find(|l| l.starts_with(&format!("{file} ")));
        let n = line.and_then(|l| l.split(' ').nth(1)).map(str::parse);
        n.unwrap_or_else(|| panic!("no {file} in {out}")).unwrap()
    };
    let leg = &s["legs"][0];
    let q = leg["switches_per_iteration"].as_f64().unwrap() as u64;
    assert!(q > 0, "{leg}");
    assert_eq!(rows("iterations.csv"), iterations);
    assert_eq!(rows("truth.csv"), iterations);
    assert_eq!(rows("instants.csv"), 2 * q * iterations);
    assert_eq!(
        rows("measured.csv"),
        leg["measurements_used"].as_u64().unwrap()
    );
    assert_eq!(rows("sweep.csv"), 3);
    let head = std::fs::read(&png).unwrap();
    assert!(head.starts_with(b"\x89PNG"), "{png:?} is not a PNG");
    let _ = std::fs::remove_dir_all(&run_dir);
    let _ = std::fs::remove_dir_all(&sweep_dir);
}
