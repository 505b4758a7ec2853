//! Issue 18: sweeps split into shards (`sweep --shard K/M`), merged (`piezogait merge`) into
//! exactly the files one machine writes, refused when shards do not make one plan; the
//! Slurm scripts (`piezogait slurm sweep`); `piezogait status`; and, where `sbatch` is on
//! PATH, real job arrays (a sweep's and a compare's). Compare and latency shards:
//! `cluster_kinds.rs`. Issue 17: `sweep.json` validates against its shipped schema.

use std::io::Write as _;
use std::path::Path;

use piezogait_tests::{piezogait_cmd, root, scratch};

/// A short plan: 8 seeds of 30 SAA motions.
const PLAN: [&str; 5] = ["saa-mems", "--seeds", "8", "--set", "plant.iterations=30"];

fn ok(args: &[&str]) -> String {
    piezogait_tests::ok_stdout(args)
}

/// `piezogait ARGS` must fail; returns its stderr.
fn fails(args: &[&str]) -> String {
    let o = piezogait_cmd(args);
    assert!(!o.status.success(), "piezogait {args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn sweep(plan: &[&str], out: &Path, extra: &[&str]) -> String {
    let mut a = vec!["sweep"];
    a.extend_from_slice(plan);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    a.extend_from_slice(extra);
    ok(&a)
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(p)).unwrap()
}

/// The merged files equal the one-machine run's byte for byte (sweep.json has no wall-clock
/// field to remove), and the sweep is not trivial: every seed ran, with its own trajectory.
fn assert_same_sweep(one: &Path, merged: &Path, seeds: usize) {
    for f in ["sweep.json", "sweep.csv", "sweep-cdf.svg", "sweep-cdf.png"] {
        assert!(
            read(&one.join(f)) == read(&merged.join(f)),
            "{f} differs between {} and {}",
            one.display(),
            merged.display()
        );
    }
    let s = json(&one.join("sweep.json"));
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), seeds);
    let mut hashes: Vec<&str> = runs
        .iter()
        .map(|r| r["trajectory_hash"].as_str().unwrap())
        .collect();
    hashes.sort_unstable();
    hashes.dedup();
    assert_eq!(hashes.len(), seeds, "every seed is its own run");
}

#[test]
fn four_shards_merge_into_the_one_machine_sweep_byte_for_byte() {
    let d = scratch("cluster-merge");
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    sweep(&PLAN, &one, &[]);
    for k in 0..4 {
        let out = sweep(&PLAN, &sharded, &["--shard", &format!("{k}/4")]);
        assert!(out.contains(&format!("shard {k}/4: 2 of 8 seeds")), "{out}");
    }
    // Each shard holds its own seeds only: K, K+4.
    let s1 = json(&sharded.join("shard-1-of-4/shard.json"));
    assert_eq!(s1["items"], serde_json::json!([1, 5]));
    assert!(!sharded.join("sweep.json").exists());
    let out = ok(&["merge", sharded.to_str().unwrap()]);
    assert!(out.contains("merged 4 shards of 8 seeds"), "{out}");
    assert_same_sweep(&one, &sharded, 8);
    let st = ok(&["status", sharded.to_str().unwrap()]);
    assert!(
        st.contains("4 done, 0 running, 0 failed, 0 pending; merged: yes"),
        "{st}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn energy_planning_shards_merge_into_the_one_machine_files() {
    let d = scratch("cluster-energy");
    let plan = [
        "analyze",
        "energy",
        "--controller",
        "saa",
        "--switches",
        "1,2",
        "--seeds",
        "2",
        "--iterations",
        "20",
    ];
    let (one, sharded) = (d.join("one"), d.join("sharded"));
    let with = |out: &Path, extra: &[&str]| {
        let mut a = plan.to_vec();
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        a.extend_from_slice(extra);
        ok(&a)
    };
    with(&one, &[]);
    for k in 0..3 {
        with(&sharded, &["--shard", &format!("{k}/3")]);
    }
    // 2 settings × 2 seeds = 4 items over 3 shards: shard 0 runs items 0 and 3.
    let s0 = json(&sharded.join("shard-0-of-3/shard.json"));
    assert_eq!(s0["items"], serde_json::json!([0, 3]));
    let out = ok(&["merge", sharded.to_str().unwrap()]);
    assert!(out.contains("merged 3 shards of 4 co-simulations"), "{out}");
    for f in [
        "energy.json",
        "energy.png",
        "energy.svg",
        "energy-evolution.png",
        "energy-evolution.svg",
    ] {
        assert!(read(&one.join(f)) == read(&sharded.join(f)), "{f} differs");
    }
    let e = json(&one.join("energy.json"));
    assert_eq!(e["settings"].as_array().unwrap().len(), 2);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn merging_refuses_missing_duplicate_and_foreign_shards() {
    let d = scratch("cluster-refuse");
    let plan = ["saa-mems", "--seeds", "4", "--set", "plant.iterations=10"];
    let other = ["saa-mems", "--seeds", "4", "--set", "plant.iterations=11"];
    let (b, c, dup) = (d.join("b"), d.join("c"), d.join("dup"));
    sweep(&plan, &b, &["--shard", "0/2", "--jobs", "1"]);
    sweep(&other, &c, &["--shard", "1/2", "--jobs", "1"]);
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let b0 = s(&b.join("shard-0-of-2"));

    let e = fails(&["merge", &s(&b)]);
    assert!(e.contains("shard 1/2 of the plan missing"), "{e}");
    let e = fails(&["merge", &b0, &s(&c.join("shard-1-of-2"))]);
    assert!(
        e.contains("different plans") && e.contains("overrides"),
        "{e}"
    );
    std::fs::create_dir_all(dup.join("shard-0-of-2")).unwrap();
    std::fs::copy(
        b.join("shard-0-of-2/shard.json"),
        dup.join("shard-0-of-2/shard.json"),
    )
    .unwrap();
    let e = fails(&["merge", &b0, &s(&dup.join("shard-0-of-2"))]);
    assert!(e.contains("shard 0/2 is given twice"), "{e}");
    // Nothing was written by the refused merges.
    assert!(!b.join("sweep.json").exists() && !d.join("sweep.json").exists());

    // Status: shard 0 done, shard 1 pending; then a task that died without a word.
    let st = ok(&["status", &s(&b)]);
    assert!(
        st.contains("shard 1/2: pending") && st.contains("1 done"),
        "{st}"
    );
    let gone = std::process::Command::new("true").spawn().unwrap();
    let pid = gone.id();
    let _ = gone.wait_with_output();
    let host = String::from_utf8(
        std::process::Command::new("hostname")
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let marker = serde_json::json!({"host": host.trim(), "pid": pid, "started_unix_s": 0,
        "slurm_job": null, "error": null});
    std::fs::write(b.join("shard-1-of-2.running"), marker.to_string()).unwrap();
    let st = ok(&["status", &s(&b)]);
    assert!(
        st.contains("shard 1/2: FAILED") && st.contains("1 failed"),
        "{st}"
    );
    // Re-running the failed shard alone completes the plan.
    sweep(&plan, &b, &["--shard", "1/2", "--jobs", "1"]);
    assert!(!b.join("shard-1-of-2.running").exists());
    ok(&["merge", &s(&b)]);
    let one = d.join("one");
    sweep(&plan, &one, &["--jobs", "1"]);
    assert_same_sweep(&one, &b, 4);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_json_matches_its_schema_and_first_within_is_on_the_estimate() {
    let d = scratch("cluster-schema");
    let plan = ["saa-mems", "--seeds", "3", "--set", "plant.iterations=20"];
    sweep(&plan, &d, &[]);
    let text = std::fs::read_to_string(root().join("schemas/sweep.schema.json")).unwrap();
    let schema: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v = jsonschema::draft202012::new(&schema).expect("a valid draft 2020-12 schema");
    let s = json(&d.join("sweep.json"));
    let errors: Vec<String> = v
        .iter_errors(&s)
        .map(|e| format!("{e} at {}", e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert_eq!(s["first_within_on"], "estimate");
    assert_eq!(s["output_unit"], "rad", "saa-mems runs on mems-leg");
    every_number_states_its_unit(&schema, &schema);
    // The schema is strict: an undescribed field fails it.
    let mut extra = s.clone();
    extra["runs"][0]["surprise"] = serde_json::json!(1);
    assert!(!v.is_valid(&extra));
    // sweep.csv: one row per seed, a header naming the same fields.
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4);
    assert!(lines[0].starts_with("seed,leg,iterations_to_converge,first_within,"));
    assert!(
        lines[0].contains(",final_error_rad,final_error_estimate_rad,"),
        "{}",
        lines[0]
    );
    assert!(lines.iter().all(|l| l.split(',').count() == 10));
    let _ = std::fs::remove_dir_all(&d);
}

/// Every numeric property of the schema (directly or through a `$defs` entry) says its unit
/// in its description: `output_unit`, or that it is a count, an index or dimensionless.
fn every_number_states_its_unit(schema: &serde_json::Value, node: &serde_json::Value) {
    let Some(props) = node["properties"].as_object() else {
        return;
    };
    for (name, p) in props {
        let def = (p["$ref"].as_str())
            .and_then(|r| r.strip_prefix("#/$defs/"))
            .map(|d| &schema["$defs"][d]);
        let ty = def.unwrap_or(p)["type"].to_string();
        if ty.contains("number") || ty.contains("integer") {
            let text = format!(
                "{} {}",
                p["description"],
                def.map_or("".into(), |d| d["description"].to_string())
            );
            assert!(
                ["output_unit", "count", "no unit", "dimensionless"]
                    .iter()
                    .any(|w| text.contains(w)),
                "{name}: {text}"
            );
        }
        every_number_states_its_unit(schema, p);
        every_number_states_its_unit(schema, &p["items"]);
    }
}

#[test]
fn slurm_dry_run_writes_and_prints_an_array_and_a_merge_job() {
    let d = scratch("cluster-dry");
    let mut a = vec!["slurm", "sweep"];
    a.extend_from_slice(&PLAN);
    let out = d.join("o");
    a.extend_from_slice(&["--array", "4", "--time", "00:05:00", "--dry-run"]);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let printed = ok(&a);
    let shards = std::fs::read_to_string(out.join("slurm/shards.sbatch")).unwrap();
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(printed.contains(&shards) && printed.contains(&merge));
    assert!(shards.contains("#SBATCH --array=0-3\n") && shards.contains("#SBATCH --time=00:05:00"));
    assert!(
        shards.contains("--shard \"${SLURM_ARRAY_TASK_ID}/4\""),
        "{shards}"
    );
    assert!(merge.contains("' merge '"), "{merge}");
    // Nothing ran, and `status` (which the script's comment points to) reads the array's
    // four tasks as pending.
    assert!(!out.join("shard-0-of-4").exists());
    let st = ok(&["status", out.to_str().unwrap()]);
    assert!(
        st.contains("shard 3/4: pending")
            && st.contains("4 shards: 0 done, 0 running, 0 failed, 4 pending"),
        "{st}"
    );
    let e = fails(&[
        "slurm",
        "sweep",
        "saa-mems",
        "--seeds",
        "3",
        "--array",
        "4",
        "--dry-run",
    ]);
    assert!(e.contains("--array 4: allowed 1..=3"), "{e}");
    // analyze energy: its (setting, seed) runs are the items.
    let eout = d.join("e");
    ok(&[
        "slurm",
        "energy",
        "--controller",
        "saa",
        "--switches",
        "1,2",
        "--seeds",
        "3",
        "--array",
        "6",
        "--dry-run",
        "--out",
        eout.to_str().unwrap(),
    ]);
    let shards = std::fs::read_to_string(eout.join("slurm/shards.sbatch")).unwrap();
    assert!(shards.contains("#SBATCH --array=0-5\n"), "{shards}");
    assert!(
        shards.contains("'analyze' 'energy' '--controller' 'saa'"),
        "{shards}"
    );
    assert!(shards.contains("'--switches' '1,2'"), "{shards}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Says something in the test log even when libtest captures output (CI must show whether
/// this test ran or skipped).
fn announce(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

fn on_path(cmd: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(cmd).is_file()))
}

#[test]
fn a_sweep_and_a_compare_array_on_a_real_slurm_equal_the_one_machine_files() {
    if !on_path("sbatch") {
        assert!(
            std::env::var_os("PIEZOGAIT_REQUIRE_SLURM").is_none(),
            "PIEZOGAIT_REQUIRE_SLURM is set but sbatch is not on PATH"
        );
        announce(
            "SKIPPED a_sweep_and_a_compare_array_on_a_real_slurm...: sbatch is not on PATH (ci/slurm-up.sh starts one)",
        );
        return;
    }
    let d = scratch("cluster-slurm");
    let (one, arr) = (d.join("one"), d.join("array"));
    let mut a = vec!["slurm", "sweep"];
    a.extend_from_slice(&PLAN);
    a.extend_from_slice(&["--array", "4", "--time", "00:10:00", "--wait"]);
    a.extend_from_slice(&["--out", arr.to_str().unwrap()]);
    // Built first, so the time announced below is Slurm's and the runs', not cargo's.
    piezogait_tests::piezogait();
    let started = std::time::Instant::now();
    let out = ok(&a);
    assert!(
        out.contains("submitted job array") && out.contains("merge job"),
        "{out}"
    );
    sweep(&PLAN, &one, &[]);
    assert_same_sweep(&one, &arr, 8);
    let st = ok(&["status", arr.to_str().unwrap()]);
    assert!(st.contains("4 done") && st.contains("merged: yes"), "{st}");
    for k in 0..4 {
        assert!(arr.join(format!("slurm/shard-{k}.log")).is_file());
    }
    let sweep_s = started.elapsed().as_secs_f64();
    // compare: its three co-simulations as a 2-task array (one task runs two of them).
    let (cone, carr) = (d.join("compare-one"), d.join("compare-array"));
    let started = std::time::Instant::now();
    let out = ok(&[
        "slurm",
        "compare",
        "macro-testbed",
        "--array",
        "2",
        "--time",
        "00:10:00",
        "--wait",
        "--out",
        carr.to_str().unwrap(),
    ]);
    assert!(out.contains("submitted job array"), "{out}");
    ok(&["compare", "macro-testbed", "--out", cone.to_str().unwrap()]);
    for ext in ["md", "csv", "json", "svg", "png"] {
        let f = format!("compare-macro-testbed.{ext}");
        assert!(read(&cone.join(&f)) == read(&carr.join(&f)), "{f} differs");
    }
    let st = ok(&["status", carr.to_str().unwrap()]);
    assert!(st.contains("2 done") && st.contains("merged: yes"), "{st}");
    announce(&format!(
        "RAN a_sweep_and_a_compare_array_on_a_real_slurm: 4-task sweep array + merge job in {sweep_s:.0} s, \
         2-task compare array + merge job in {:.0} s; the merged files equal the one-machine ones",
        started.elapsed().as_secs_f64()
    ));
    let _ = std::fs::remove_dir_all(&d);
}
