//! Issue 25's output defects, on the release binaries (`PIEZOGAIT_UNDER_TEST=/path/to/piezogait`
//! runs them against another build, e.g. the one before the fix): `bench ipc`'s table and
//! host record, `body.csv`'s rows, and the repository's scripts naming no machine's paths.

use std::path::PathBuf;
use std::process::{Command, Output};

use piezogait_tests::{root, scratch};

fn bin() -> PathBuf {
    piezogait_tests::under_test()
}

fn piezogait(args: &[&str]) -> Output {
    let o = Command::new(bin())
        .current_dir(root())
        .args(args)
        .output()
        .expect("running piezogait");
    assert!(
        o.status.success(),
        "piezogait {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Issue 25 (14): `bench ipc` printed no column header, its inner runs' progress lines landed
/// in the table, and its JSON said nothing about the host.
#[test]
fn bench_ipc_prints_a_table_with_a_header_and_records_the_host() {
    let d = scratch("bench-ipc");
    let out = d.join("ipc.json");
    let o = piezogait(&[
        "bench",
        "ipc",
        "--rounds",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(
        lines[0].starts_with("layout") && lines[0].contains("p50 µs"),
        "no header: {stdout}"
    );
    let layouts = ["default ", "pinned ", "pinned+fifo "];
    for l in &lines[1..lines.len() - 1] {
        assert!(
            layouts.iter().any(|p| l.starts_with(p)),
            "a line that is not a row of the table: {l:?} in\n{stdout}"
        );
    }
    assert!(lines[lines.len() - 1].starts_with("wrote "), "{stdout}");
    // The inner runs' progress goes nowhere (on a terminal it landed between the rows).
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("piezogait: sim"), "{stderr}");
    let rows = lines
        .iter()
        .filter(|l| l.contains(" bare ") || l.contains(" lock "))
        .count();
    assert!(rows >= 4, "{stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let host = &report["host"];
    assert!(host["cores"].as_u64().is_some_and(|c| c >= 1), "{report}");
    assert!(
        host["kernel"].as_str().is_some_and(|k| !k.is_empty()),
        "{report}"
    );
    assert!(host.get("cpu_model").is_some(), "{report}");
    for k in ["load_average_start", "load_average_end"] {
        let l = host[k]
            .as_array()
            .unwrap_or_else(|| panic!("no host.{k}: {report}"));
        assert_eq!(l.len(), 3, "{report}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 25 (15): `body.csv` repeated its t = 0 row (a sample at t = 0 makes a second
/// rendezvous at the iteration start's instant).
#[test]
fn body_csv_has_no_repeated_row() {
    let d = scratch("body-rows");
    let mut args = vec![
        "run",
        "hexapod-tripod-open-loop",
        "--set",
        // 4 steps of 20 ms after the gait's 10 ms offset: 0.09 s, which `t_ns × 1e-9` printed
        // as 0.09000000000000001 (issue 25, 15).
        "plant.iterations=4",
    ];
    for set in [
        "joint_controller.0.open_loop.sample_count=1",
        "joint_controller.0.open_loop.sample_first_ns=0",
        "joint_controller.1.open_loop.sample_count=1",
        "joint_controller.1.open_loop.sample_first_ns=0",
    ] {
        args.extend(["--set", set]);
    }
    args.extend(["--out", d.to_str().unwrap(), "-q"]);
    piezogait(&args);
    let text = std::fs::read_to_string(d.join("body.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows.len() > 3, "{text}");
    for w in rows.windows(2) {
        assert_ne!(w[0], w[1], "a repeated body.csv row");
    }
    assert!(rows[0].starts_with("0.000000000,"), "{}", rows[0]);
    assert!(!rows[1].starts_with("0.000000000,"), "{}", rows[1]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    for t in [&summary["sim_time_s"], &summary["power"]["sim_time_s"]] {
        let text = t.to_string();
        let decimals = text.split('.').nth(1).map_or(0, str::len);
        assert!(
            decimals <= 9,
            "sim_time_s printed as {text}: more digits than its ns"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 25 (15): `ci/slurm-up.sh` named an absolute path of the machine it was written on.
#[test]
fn ci_scripts_name_no_absolute_path_of_a_machine() {
    for entry in std::fs::read_dir(root().join("ci")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for bad in ["/work/", "/home/", "/Users/"] {
            assert!(
                !text.contains(bad),
                "{} names {bad}…: a path of one machine",
                path.display()
            );
        }
    }
}
