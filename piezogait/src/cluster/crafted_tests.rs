//! Issue 25: shard files and markers crafted by hand (edited counts, plans, results and
//! pids), each refused naming what is wrong, or read for what it is.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::merge::{check, shard_dirs, sweep_report};
use super::shard::{PlanKind, ShardFile, ShardSpec, hostname};
use super::status::{ShardState, status};
use crate::analyze::sweep::{SeedResult, SweepReport};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "piezogait-unit-crafted-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A sweep plan of 4 seeds from seed 1 of a one-leg scenario, judged at 0.01.
fn plan() -> Value {
    json!({
        "scenario": "saa-mems", "scenario_hash": "0123456789abcdef", "seeds": 4,
        "first_seed": 1, "overrides": [], "tolerance": 0.01, "mode": "in-process",
        "first_within_on": "estimate", "output_unit": "rad", "legs": 1,
    })
}

fn leg(seed: u64) -> SeedResult {
    SeedResult {
        seed,
        leg: 0,
        iterations_to_converge: Some(4 + seed),
        first_within: Some(3),
        first_within_applied: Some(4),
        final_error: Some(0.001 * seed as f64),
        final_error_estimate: Some(0.002),
        end_within: true,
        measurements_used: 10 * seed,
        trajectory_hash: format!("{seed:016x}"),
    }
}

/// Shards 0/2 and 1/2 of [`plan`], as `sweep --shard` writes them, in `dir`.
fn two_shards(dir: &Path) {
    for k in 0..2 {
        let spec = ShardSpec { index: k, count: 2 };
        let items = spec.items(4);
        let results: Vec<Vec<SeedResult>> = items.iter().map(|i| vec![leg(i + 1)]).collect();
        let f = ShardFile::new(PlanKind::Sweep, plan(), spec, 4, items, &results).unwrap();
        let d = dir.join(spec.dir_name());
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("shard.json"), serde_json::to_vec_pretty(&f).unwrap()).unwrap();
    }
}

/// Edits shard K's `shard.json` in `dir`.
fn edit(dir: &Path, k: u64, f: impl FnOnce(&mut Value)) {
    let p = dir.join(format!("shard-{k}-of-2/shard.json"));
    let mut v: Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&p, v.to_string()).unwrap();
}

/// What `piezogait merge DIR` makes of the shards (before writing anything).
fn merged(dir: &Path) -> anyhow::Result<SweepReport> {
    let shards = check(&shard_dirs(&[dir.to_path_buf()])?)?;
    sweep_report(&shards)
}

/// A crafted case: its name, how it edits the shard directory, and what the refusal names.
type EditCase<'a> = (&'a str, &'a dyn Fn(&Path), &'a str);
/// A crafted case: its name, how it edits one shard's JSON, and what the refusal names.
type ShapeCase = (&'static str, fn(&mut Value), &'static str);

#[test]
fn untouched_shards_merge_into_every_seed() {
    let d = scratch("untouched");
    two_shards(&d);
    let r = merged(&d).unwrap();
    assert_eq!((r.seeds, r.runs.len()), (4, 4));
    assert_eq!(r.aggregate.median, Some(6.5));
    let _ = std::fs::remove_dir_all(&d);
}

/// Both shards made to hold half the seeds (total_items 2, one item each): the merged
/// result said 4 seeds with 2 runs.
fn both_halved(v: &mut Value) {
    let (k, first) = (v["shard"]["index"].clone(), v["results"][0].clone());
    v["total_items"] = json!(2);
    v["items"] = json!([k]);
    v["results"] = json!([first]);
}

#[test]
fn merge_refuses_shards_edited_to_another_item_count() {
    let cases: [EditCase; 3] = [
        (
            "both",
            &|d| {
                edit(d, 0, both_halved);
                edit(d, 1, both_halved);
            },
            "total_items 2, but its plan has 4 items",
        ),
        // One shard edited: seed 4 (item 3) silently dropped.
        ("one", &|d| edit(d, 1, both_halved), "total_items (4 vs 2)"),
        (
            "huge",
            &|d| {
                edit(d, 0, |v| v["total_items"] = json!(1_000_000_000_000u64));
                edit(d, 1, |v| v["total_items"] = json!(1_000_000_000_000u64));
            },
            "total_items 1000000000000: allowed 1..=100000 (the most items a sweep plan has)",
        ),
    ];
    for (name, spoil, says) in cases {
        let d = scratch(&format!("count-{name}"));
        two_shards(&d);
        spoil(&d);
        let e = format!("{:#}", merged(&d).map(|r| r.runs.len()).unwrap_err());
        assert!(e.contains(says), "{name}: {e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn merge_refuses_a_total_of_2_pow_64_minus_1_without_panicking() {
    let d = scratch("count-max");
    two_shards(&d);
    edit(&d, 0, |v| v["total_items"] = json!(u64::MAX));
    let e = format!("{:#}", merged(&d).unwrap_err());
    assert!(
        e.contains("total_items 18446744073709551615: allowed 1..=100000"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn merge_refuses_items_of_the_wrong_shape() {
    let cases: [ShapeCase; 4] = [
        // Seed 3's list emptied: it was dropped.
        (
            "emptied",
            |v| v["results"][1] = json!([]),
            "item 2 (seed 3): 0 legs, but the plan's scenario has 1",
        ),
        (
            "extra-leg",
            |v| {
                let mut extra = v["results"][0][0].clone();
                extra["leg"] = json!(1);
                v["results"][0].as_array_mut().unwrap().push(extra);
            },
            "item 0 (seed 1): 2 legs, but the plan's scenario has 1",
        ),
        (
            "leg-twice",
            |v| v["results"][1][0]["leg"] = json!(3),
            "item 2 (seed 3): result 0 is seed 3 leg 3, not seed 3 leg 0",
        ),
        (
            "end-within",
            |v| v["results"][0][0]["final_error"] = json!(0.3),
            "end_within true with final_error Some(0.3), but the plan's tolerance 0.01 says false",
        ),
    ];
    for (name, spoil, says) in cases {
        let d = scratch(&format!("shape-{name}"));
        two_shards(&d);
        edit(&d, 0, spoil);
        let e = format!("{:#}", merged(&d).map(|r| r.runs.len()).unwrap_err());
        assert!(e.contains(says), "{name}: {e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn merge_refuses_a_plan_edited_in_every_shard() {
    // The runs were judged at 0.01; the merged result claimed 0.5.
    let d = scratch("plan-edited");
    two_shards(&d);
    for k in 0..2 {
        edit(&d, k, |v| v["plan"]["tolerance"] = json!(0.5));
    }
    let e = format!("{:#}", merged(&d).map(|r| r.tolerance).unwrap_err());
    assert!(
        e.contains("is not that of the plan and binary it holds") && e.contains("edited"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn merge_refuses_counts_no_run_can_give() {
    // 2^64 − 1 iterations: the median of the other three and it wrapped to 4.
    let d = scratch("iterations-max");
    two_shards(&d);
    edit(&d, 1, |v| {
        v["results"][1][0]["iterations_to_converge"] = json!(u64::MAX)
    });
    let e = format!("{:#}", merged(&d).map(|r| r.aggregate.median).unwrap_err());
    assert!(
        e.contains("item 3 (seed 4): leg 0: iterations_to_converge 18446744073709551615: allowed 0..=1000000"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `status` of a directory holding one `.running` marker of shard 0/2 on this host.
fn marker_state(name: &str, marker: Value) -> ShardState {
    let d = scratch(&format!("marker-{name}"));
    std::fs::write(d.join("shard-0-of-2.running"), marker.to_string()).unwrap();
    let st = status(&d).unwrap();
    let _ = std::fs::remove_dir_all(&d);
    st.states[&0].clone()
}

fn marker(pid: u64, start_ticks: Option<u64>) -> Value {
    json!({"host": hostname(), "pid": pid, "start_ticks": start_ticks,
        "started_unix_s": 0, "slurm_job": null, "error": null})
}

#[test]
fn status_refuses_pids_no_process_has_and_sees_a_reused_pid() {
    let me = u64::from(std::process::id());
    let started = super::shard::start_ticks(std::process::id());
    // What a shard itself writes: running.
    let st = marker_state("self", marker(me, started));
    assert!(matches!(st, ShardState::Running { .. }), "{st:?}");
    for (name, m, says) in [
        ("zero", marker(0, None), "pid 0: allowed 1..=4194304"),
        (
            "max",
            marker(u64::from(u32::MAX), None),
            "pid 4294967295: allowed 1..=4194304",
        ),
        // This test's pid, as if the shard that wrote it had ended and the pid were reused.
        (
            "reused",
            marker(me, started.map(|t| t + 1)),
            "is now another process",
        ),
        // A marker without a start time whose pid runs no shard.
        ("old-marker", marker(me, None), "is now another process"),
    ] {
        let st = marker_state(name, m);
        match &st {
            ShardState::Failed { error, .. } => assert!(error.contains(says), "{name}: {error}"),
            _ => panic!("{name}: {st:?}"),
        }
    }
}

#[test]
fn status_refuses_an_array_of_more_tasks_than_shards() {
    let d = scratch("array-huge");
    std::fs::create_dir_all(d.join("slurm")).unwrap();
    let script = "#!/bin/bash\n#SBATCH --array=0-3000000000\nexec true\n";
    std::fs::write(d.join("slurm/shards.sbatch"), script).unwrap();
    let e = format!("{:#}", status(&d).unwrap_err());
    assert!(
        e.contains("#SBATCH --array=0-3000000000: allowed 0-N with N < 100000"),
        "{e}"
    );
    std::fs::write(d.join("slurm/shards.sbatch"), "#SBATCH --array=0-99999\n").unwrap();
    assert_eq!(status(&d).unwrap().shards, 100_000);
    let _ = std::fs::remove_dir_all(&d);
}
