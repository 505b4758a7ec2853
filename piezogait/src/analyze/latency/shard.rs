//! `analyze latency --shard K/M` and the merge of its shards (issue 18): the plan's items are
//! its (controller, latency, seed) co-simulations in line, latency then seed order
//! ([`grid::work`]); a shard runs items K, K+M, … and `piezogait merge` rebuilds the
//! one-machine report from all of them, writing the same `latency.json`, `latency.csv` and
//! plots.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::ValueEnum;
use serde_json::{Value, json};

use super::grid::{self, Line, SeedRun};
use super::{LatencyArgs, Timed, assemble, lines, output, run_items};
use crate::cluster::shard::{
    PlanKind, ShardFile, ShardRun, ShardSpec, require_total, results_in_item_order,
};
use crate::say::sayln;
use crate::staging::Staging;

/// Every flag that changes the results, and per line its resolved grid and the hash of its
/// resolved scenarios (a scenario edited between shards is another plan).
fn plan_json(a: &LatencyArgs, lines: &[Line]) -> Value {
    let lines: Vec<Value> = lines
        .iter()
        .map(|l| {
            let mut h = xxhash_rust::xxh3::Xxh3::new();
            for s in &l.scenarios {
                h.update(s.resolved_toml.as_bytes());
            }
            json!({
                "label": l.label,
                "scenario": l.scenario_name,
                "latencies_s": l.latencies_s,
                "scenarios_hash": format!("{:016x}", h.digest()),
            })
        })
        .collect();
    json!({
        "controller": a.controller.iter().map(|c| c.name()).collect::<Vec<_>>(),
        "scenario": a.scenario,
        "latencies_s": a.latencies_s,
        "seeds": a.seeds,
        "in_process": a.in_process,
        "lines": lines,
    })
}

/// The flags a plan was made with (`--jobs`, `--out` do not change results).
fn args_of(plan: &Value) -> Result<LatencyArgs> {
    let bad = |k: &str| anyhow::anyhow!("shard.json: latency plan without a valid {k}");
    let names: Vec<String> =
        serde_json::from_value(plan["controller"].clone()).map_err(|_| bad("controller"))?;
    let controller = (names.iter())
        .map(|n| Timed::from_str(n, false).map_err(|_| bad("controller")))
        .collect::<Result<_>>()?;
    Ok(LatencyArgs {
        controller,
        scenario: serde_json::from_value(plan["scenario"].clone()).map_err(|_| bad("scenario"))?,
        latencies_s: serde_json::from_value(plan["latencies_s"].clone())
            .map_err(|_| bad("latencies_s"))?,
        seeds: plan["seeds"].as_u64().ok_or_else(|| bad("seeds"))?,
        in_process: plan["in_process"]
            .as_bool()
            .ok_or_else(|| bad("in_process"))?,
        ..LatencyArgs::new()
    })
}

/// Runs shard `spec` (no file written).
pub fn run_shard(a: &LatencyArgs, spec: ShardSpec) -> Result<ShardFile> {
    let lines = lines(a)?;
    let total = grid::work(&lines, a.seeds).len() as u64;
    let items = spec.items(total);
    let runs = run_items(a, &lines, &items)?;
    let plan = plan_json(a, &lines);
    ShardFile::new(PlanKind::Latency, plan, spec, total, items, &runs)
}

/// `analyze latency --shard K/M`: one shard into `out/shard-K-of-M/`.
pub fn command(a: &LatencyArgs, spec: ShardSpec, out: &Path) -> Result<()> {
    let total = grid::work(&lines(a)?, a.seeds).len() as u64;
    let run = ShardRun::start(out, spec)?;
    let path = run.finish(run_shard(a, spec))?;
    sayln!(
        "shard {spec}: {} of {total} co-simulations; wrote {}",
        spec.items(total).len(),
        path.display()
    );
    sayln!(
        "when every shard is there: piezogait merge {}",
        out.display()
    );
    Ok(())
}

/// The merge of checked latency shards into `out`: the one-machine files.
pub fn merge(shards: &[(PathBuf, ShardFile)], out: &Path) -> Result<()> {
    let f0 = &shards[0].1;
    let a = args_of(&f0.plan)?;
    let lines = lines(&a)?;
    if plan_json(&a, &lines) != f0.plan {
        bail!(
            "the latency grid's scenarios are not what the shards ran (their resolved text changed since)"
        );
    }
    let work = grid::work(&lines, a.seeds);
    require_total(shards, work.len() as u64, "lines × latencies × seeds")?;
    let runs = results_in_item_order(shards, |d, item, run: &SeedRun| {
        let (i, g, seed) = work[item as usize];
        if run.seed != seed {
            bail!(
                "{}: item {item} ({} latency {} s) holds seed {}, not {seed}",
                d.display(),
                lines[i].label,
                lines[i].latencies_s[g],
                run.seed
            );
        }
        Ok(())
    })?;
    let report = assemble(&a, &lines, runs);
    let staging = Staging::beside(out)?;
    output::write(&staging, &report)?;
    staging.commit()?;
    sayln!(
        "merged {} shards of {} co-simulations",
        shards.len(),
        f0.total_items
    );
    output::print_table(&report);
    sayln!("wrote {}/: {}", out.display(), output::FILES.join(", "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_round_trips_through_its_json() {
        let a = LatencyArgs {
            controller: vec![Timed::Ha, Timed::Lqg],
            latencies_s: vec![1e-4, 0.125],
            seeds: 2,
            in_process: true,
            ..LatencyArgs::new()
        };
        let l = lines(&a).unwrap();
        let j = plan_json(&a, &l);
        let b = args_of(&j).unwrap();
        assert_eq!(format!("{:?}", b.controller), format!("{:?}", a.controller));
        assert_eq!(plan_json(&b, &lines(&b).unwrap()), j);
        // 2 lines × 3 latencies (0 added) × 2 seeds, line then latency then seed.
        let w = grid::work(&l, a.seeds);
        assert_eq!(w.len(), 12);
        assert_eq!(
            (w[0], w[1], w[2], w[11]),
            ((0, 0, 1), (0, 0, 2), (0, 1, 1), (1, 2, 2))
        );
        let c = LatencyArgs {
            seeds: 3,
            ..args_of(&j).unwrap()
        };
        assert_ne!(plan_json(&c, &lines(&c).unwrap()), j);
    }

    /// Runs as a grid gives them: every field set, timings included (which two executions
    /// never share, so only here can the merge be checked on them byte for byte).
    fn made_up_runs(l: &[Line], seeds: u64) -> Vec<SeedRun> {
        let w = grid::work(l, seeds);
        (w.iter().enumerate())
            .map(|(n, &(i, g, seed))| {
                let iterative = l[i].measure == super::super::verdict::Measure::Iterations;
                let n64 = n as u64;
                SeedRun {
                    seed,
                    trajectory_hash: format!("{:016x}", n64 * 7919),
                    iterations_to_converge: iterative.then_some(5 + g as u64 + seed % 2),
                    rms_error: (!iterative).then_some(0.01 * (1.0 + g as f64) / 3.0),
                    energy_to_converge_uj: Some(100.0 + n as f64 / 7.0),
                    final_error: Some(1e-3 / (1.0 + n as f64)),
                    speed_mm_s: None,
                    compute_p999_ns: Some(1000 + 37 * n64),
                    compute_max_ns: Some(2000 + 41 * n64),
                    round_trip_p999_ns: Some(50_000 + 13 * n64),
                }
            })
            .collect()
    }

    #[test]
    fn merged_shards_write_the_one_machine_files_byte_for_byte() {
        let a = LatencyArgs {
            controller: vec![Timed::Ha, Timed::Lqg],
            latencies_s: vec![1e-4, 2e-3],
            seeds: 2,
            ..LatencyArgs::new()
        };
        let l = lines(&a).unwrap();
        let runs = made_up_runs(&l, a.seeds);
        let d = std::env::temp_dir().join(format!(
            "piezogait-unit-latency-merge-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        let (one, sharded) = (d.join("one"), d.join("sharded"));
        let staging = Staging::beside(&one).unwrap();
        output::write(&staging, &assemble(&a, &l, runs.clone())).unwrap();
        staging.commit().unwrap();
        let total = runs.len() as u64;
        // Written as text and read back, as merge reads them.
        for k in 0..3 {
            let spec = ShardSpec { index: k, count: 3 };
            let items = spec.items(total);
            let mine: Vec<SeedRun> = items.iter().map(|&n| runs[n as usize].clone()).collect();
            let f = ShardFile::new(
                PlanKind::Latency,
                plan_json(&a, &l),
                spec,
                total,
                items,
                &mine,
            )
            .unwrap();
            let dir = sharded.join(spec.dir_name());
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(
                dir.join("shard.json"),
                serde_json::to_vec_pretty(&f).unwrap(),
            )
            .unwrap();
        }
        let dirs = crate::cluster::merge::shard_dirs(std::slice::from_ref(&sharded)).unwrap();
        let shards = crate::cluster::merge::check(&dirs).unwrap();
        merge(&shards, &sharded).unwrap();
        for f in ["latency.json", "latency.csv", "latency.png", "latency.svg"] {
            let (x, y) = (
                std::fs::read(one.join(f)).unwrap(),
                std::fs::read(sharded.join(f)).unwrap(),
            );
            assert!(x == y, "{f} differs");
        }
        // The timings are in what was compared.
        let csv = std::fs::read_to_string(one.join("latency.csv")).unwrap();
        assert!(csv.contains(",1037,2041,50013,"), "{csv}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_shard_with_another_seed_in_an_item_is_refused() {
        let a = LatencyArgs {
            controller: vec![Timed::Lqg],
            latencies_s: vec![1e-4],
            seeds: 1,
            ..LatencyArgs::new()
        };
        let l = lines(&a).unwrap();
        let mut runs = made_up_runs(&l, a.seeds);
        runs[1].seed = 9;
        let spec = ShardSpec { index: 0, count: 1 };
        let f = ShardFile::new(
            PlanKind::Latency,
            plan_json(&a, &l),
            spec,
            2,
            vec![0, 1],
            &runs,
        )
        .unwrap();
        let d = std::env::temp_dir().join(format!(
            "piezogait-unit-latency-seed-{}",
            std::process::id()
        ));
        let e = merge(&[(d.clone(), f)], &d).unwrap_err().to_string();
        assert!(
            e.contains("item 1 (lqg latency 0.0001 s) holds seed 9, not 1"),
            "{e}"
        );
        assert!(!d.exists(), "a refused merge writes nothing");
    }
}
