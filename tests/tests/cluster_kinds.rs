//! Issue 18 for the other grid-shaped commands: `compare --shard K/M` and `analyze latency
//! --shard K/M` merged by `piezogait merge` into the files one machine writes; mixed kinds
//! and missing shards refused, writing nothing; `piezogait slurm compare|latency` scripts.
//! (The real-Slurm array of `compare` is in `cluster.rs`, beside the sweep's.)

use std::path::Path;

use piezogait_tests::{piezogait_cmd, scratch};

fn ok(args: &[&str]) -> String {
    piezogait_tests::ok_stdout(args)
}

/// `piezogait ARGS` must fail; returns its stderr.
fn fails(args: &[&str]) -> String {
    let o = piezogait_cmd(args);
    assert!(!o.status.success(), "piezogait {args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(p)).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The smallest compare: Table 5.1's three runs of 20 motions.
const COMPARE: [&str; 2] = ["compare", "macro-testbed"];

/// A small latency grid: HA (iterations) and LQG (RMS error), latencies 0, 0.1 ms, 2 ms, one
/// seed: 6 co-simulations.
const LATENCY: [&str; 8] = [
    "analyze",
    "latency",
    "--controller",
    "ha,lqg",
    "--seeds",
    "1",
    "--latencies-s",
    "1e-4,2e-3",
];

fn with(plan: &[&str], out: &Path, extra: &[&str]) -> String {
    let mut a = plan.to_vec();
    a.extend_from_slice(&["--out", s(out)]);
    a.extend_from_slice(extra);
    ok(&a)
}

#[test]
fn compare_shards_merge_into_the_one_machine_table_byte_for_byte() {
    let d = scratch("kinds-compare");
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    with(&COMPARE, &one, &[]);
    for k in 0..2 {
        with(&COMPARE, &sharded, &["--shard", &format!("{k}/2")]);
    }
    // Two shards of three runs: shard 0 runs LQG and HA, shard 1 PWM.
    let s0 = json(&sharded.join("shard-0-of-2/shard.json"));
    assert_eq!(s0["kind"], "compare");
    assert_eq!(s0["items"], serde_json::json!([0, 2]));
    assert!(!sharded.join("compare-macro-testbed.json").exists());
    let out = ok(&["merge", s(&sharded)]);
    assert!(out.contains("merged 2 shards of 3 co-simulations"), "{out}");
    assert!(out.contains("analogue of Table 5.1"), "{out}");
    for ext in ["md", "csv", "json", "svg", "png"] {
        let f = format!("compare-macro-testbed.{ext}");
        assert!(
            read(&one.join(&f)) == read(&sharded.join(&f)),
            "{f} differs"
        );
    }
    // Not trivial: the three controllers in table order, each its own run.
    let rows = json(&one.join("compare-macro-testbed.json"));
    let names: Vec<&str> = (rows.as_array().unwrap().iter())
        .map(|r| r["controller"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["lqg", "pwm", "ha"]);
    let st = ok(&["status", s(&sharded)]);
    assert!(st.contains("2 done") && st.contains("merged: yes"), "{st}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The fields of `latency.json` measured on the wall clock (compute and round-trip tails,
/// and the budget verdict built on them): two executions never share them, so they are
/// taken out before the comparison (the unit test `merged_shards_write_the_one_machine_
/// files_byte_for_byte` checks the merge on them). Returns how many were taken out.
fn without_timings(v: &mut serde_json::Value) -> usize {
    const TIMED: [&str; 4] = [
        "compute_p999_ns",
        "compute_max_ns",
        "round_trip_p999_ns",
        "fits",
    ];
    match v {
        serde_json::Value::Object(m) => {
            let n = TIMED.iter().filter(|k| m.remove(**k).is_some()).count();
            n + m.values_mut().map(without_timings).sum::<usize>()
        }
        serde_json::Value::Array(a) => a.iter_mut().map(without_timings).sum(),
        _ => 0,
    }
}

/// `latency.csv` with the timing columns (found by their header names) emptied.
fn csv_without_timings(p: &Path) -> Vec<String> {
    let text = String::from_utf8(read(p)).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timed = piezogait::csv_columns::Header::of(&text)
        .require_all(
            "latency.csv",
            ["compute_p999_ns", "compute_max_ns", "round_trip_p999_ns"],
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let mut out = vec![head.join(",")];
    for l in lines {
        let mut f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), head.len(), "{l}");
        for &i in &timed {
            assert!(!f[i].is_empty(), "a run without its timing: {l}");
            f[i] = "";
        }
        out.push(f.join(","));
    }
    out
}

#[test]
fn latency_shards_merge_into_the_one_machine_files() {
    let d = scratch("kinds-latency");
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    with(&LATENCY, &one, &[]);
    for k in 0..2 {
        let out = with(&LATENCY, &sharded, &["--shard", &format!("{k}/3")]);
        assert!(
            out.contains(&format!("shard {k}/3: 2 of 6 co-simulations")),
            "{out}"
        );
    }
    // A shard missing: refused, nothing written.
    let e = fails(&["merge", s(&sharded)]);
    assert!(e.contains("shard 2/3 of the plan missing"), "{e}");
    assert!(!sharded.join("latency.json").exists());
    with(&LATENCY, &sharded, &["--shard", "2/3"]);
    let out = ok(&["merge", s(&sharded)]);
    assert!(out.contains("merged 3 shards of 6 co-simulations"), "{out}");
    // The plots are drawn from the trajectories only: byte for byte.
    for f in ["latency.png", "latency.svg"] {
        assert!(read(&one.join(f)) == read(&sharded.join(f)), "{f} differs");
    }
    let (mut a, mut b) = (
        json(&one.join("latency.json")),
        json(&sharded.join("latency.json")),
    );
    // Per line: a budget (4 timed fields) and 3 runs (3 each).
    assert_eq!(without_timings(&mut a), 2 * (4 + 3 * 3));
    without_timings(&mut b);
    assert_eq!(a, b);
    let (ca, cb) = (
        csv_without_timings(&one.join("latency.csv")),
        csv_without_timings(&sharded.join("latency.csv")),
    );
    assert_eq!(ca.len(), 7);
    assert_eq!(ca, cb);
    // Not trivial: LQG's RMS error over its closed-loop iteration grows with latency.
    let lqg = &a["lines"][1];
    assert_eq!(lqg["label"], "lqg");
    let rms: Vec<f64> = (lqg["cells"].as_array().unwrap().iter())
        .map(|c| c["mean_rms_error"].as_f64().unwrap())
        .collect();
    assert!(rms[0] < rms[2], "{rms:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn merging_a_compare_shard_with_a_latency_shard_is_refused() {
    let d = scratch("kinds-mixed");
    let (c, l) = (d.join("c"), d.join("l"));
    with(&COMPARE, &c, &["--shard", "1/2"]);
    let mut grid = LATENCY.to_vec();
    grid[3] = "lqg";
    with(&grid, &l, &["--shard", "0/2"]);
    let out = d.join("merged");
    let e = fails(&[
        "merge",
        s(&l.join("shard-0-of-2")),
        s(&c.join("shard-1-of-2")),
        "--out",
        s(&out),
    ]);
    assert!(
        e.contains("different plans") && e.contains("kind (latency vs compare)"),
        "{e}"
    );
    assert!(!out.exists(), "a refused merge writes nothing");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn slurm_compare_and_latency_dry_runs_write_their_arrays() {
    let d = scratch("kinds-slurm");
    let cout = d.join("c");
    let mut a = vec!["slurm", "compare", "mems-leg", "--set", "run.seed=3"];
    a.extend_from_slice(&["--array", "3", "--dry-run", "--out", s(&cout)]);
    ok(&a);
    let shards = std::fs::read_to_string(cout.join("slurm/shards.sbatch")).unwrap();
    assert!(shards.contains("#SBATCH --array=0-2\n"), "{shards}");
    assert!(
        shards.contains("'compare' 'mems-leg' '--set' 'run.seed=3' --out")
            && shards.contains("--shard \"${SLURM_ARRAY_TASK_ID}/3\""),
        "{shards}"
    );
    // Three co-simulations: at most three tasks.
    let e = fails(&["slurm", "compare", "mems-leg", "--array", "4", "--dry-run"]);
    assert!(e.contains("--array 4: allowed 1..=3"), "{e}");
    let lout = d.join("l");
    let mut a = vec!["slurm", "latency"];
    a.extend_from_slice(&LATENCY[2..]);
    a.extend_from_slice(&["--array", "6", "--dry-run", "--out", s(&lout)]);
    ok(&a);
    let shards = std::fs::read_to_string(lout.join("slurm/shards.sbatch")).unwrap();
    assert!(shards.contains("#SBATCH --array=0-5\n"), "{shards}");
    assert!(
        shards.contains(
            "'analyze' 'latency' '--controller' 'ha,lqg' '--latencies-s' '0.0001,0.002' \
             '--seeds' '1' --out"
        ),
        "{shards}"
    );
    // Nothing ran.
    assert!(!lout.join("shard-0-of-6").exists());
    let _ = std::fs::remove_dir_all(&d);
}
