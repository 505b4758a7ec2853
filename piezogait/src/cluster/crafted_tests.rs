//! Issue 25: shard files and scripts crafted by hand (counts no plan has), each refused
//! naming what is wrong.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::merge::{check, shard_dirs, sweep_report};
use super::shard::{PlanKind, ShardFile, ShardSpec};
use super::status::status;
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
