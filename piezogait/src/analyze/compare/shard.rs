//! `piezogait compare CASE --shard K/M` and the merge of its shards (issue 18): the plan's
//! items are its three co-simulations (0 LQG, 1 PWM, 2 HA or SAA); a shard runs items K,
//! K+M, … and `piezogait merge` rebuilds the one-machine table from all of them, writing the
//! same `compare-<case>.{md,csv,json,svg,png}`.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::ValueEnum;
use serde_json::{Value, json};

use crate::analyze::compare::row::Row;
use crate::analyze::compare::table::{
    Case, CompareArgs, ComparePlan, CompareReport, plan, run_items,
};
use crate::cluster::shard::{
    PlanKind, ShardFile, ShardRun, ShardSpec, require_total, results_in_item_order,
};
use crate::say::{say, sayln};
use crate::staging::Staging;

/// Every flag that changes the results, and each resolved scenario's hash (a shipped
/// scenario edited between shards is another plan).
fn plan_json(a: &CompareArgs, p: &ComparePlan) -> Result<Value> {
    let mut sets = a.sets.clone();
    sets.push(format!("plant.iterations={}", p.iterations));
    let mut hashes = Vec::new();
    for s in p.scenarios {
        let sc = crate::run::scenario::load(s, &sets)?;
        hashes.push(format!(
            "{:016x}",
            xxhash_rust::xxh3::xxh3_64(sc.resolved_toml.as_bytes())
        ));
    }
    Ok(json!({
        "case": p.name,
        "sets": a.sets,
        "iterations": p.iterations,
        "scenarios": p.scenarios,
        "scenario_hashes": hashes,
    }))
}

/// The flags a plan was made with (`--jobs`, `--out` do not change results).
fn args_of(plan: &Value) -> Result<CompareArgs> {
    let bad = |k: &str| anyhow::anyhow!("shard.json: compare plan without a valid {k}");
    let case = plan["case"]
        .as_str()
        .and_then(|c| Case::from_str(c, false).ok())
        .ok_or_else(|| bad("case"))?;
    let sets: Vec<String> =
        serde_json::from_value(plan["sets"].clone()).map_err(|_| bad("sets"))?;
    Ok(CompareArgs {
        sets,
        ..CompareArgs::new(case)
    })
}

/// The stem of the files a merge of `plan` writes (`compare-<case>`).
pub fn stem(plan: &Value) -> Option<String> {
    Some(format!("compare-{}", plan["case"].as_str()?))
}

/// Runs shard `spec` (no file written).
pub fn run_shard(a: &CompareArgs, spec: ShardSpec) -> Result<ShardFile> {
    let p = plan(a)?;
    let total = p.scenarios.len() as u64;
    let items = spec.items(total);
    let rows = run_items(a, &p, &items)?;
    ShardFile::new(
        PlanKind::Compare,
        plan_json(a, &p)?,
        spec,
        total,
        items,
        &rows,
    )
}

/// `compare CASE --shard K/M`: one shard into `OUT/shard-K-of-M/`.
pub fn command(a: &CompareArgs, spec: ShardSpec) -> Result<()> {
    let p = plan(a)?;
    let total = p.scenarios.len() as u64;
    let run = ShardRun::start(&a.out, spec)?;
    let path = run.finish(run_shard(a, spec))?;
    let names: Vec<&str> = (spec.items(total).iter())
        .map(|&i| p.scenarios[i as usize])
        .collect();
    sayln!(
        "shard {spec}: {}; wrote {}",
        names.join(", "),
        path.display()
    );
    sayln!(
        "when every shard is there: piezogait merge {}",
        a.out.display()
    );
    Ok(())
}

/// The one-machine table of checked compare shards.
fn report(shards: &[(PathBuf, ShardFile)]) -> Result<CompareReport> {
    let f0 = &shards[0].1;
    let a = args_of(&f0.plan)?;
    let p = plan(&a)?;
    if plan_json(&a, &p)? != f0.plan {
        bail!(
            "the scenarios of compare {} are not what the shards ran (their resolved text \
             changed since)",
            p.name
        );
    }
    require_total(shards, p.scenarios.len() as u64, "its co-simulations")?;
    let rows = results_in_item_order(shards, |d, item, row: &Row| {
        if row.scenario != p.scenarios[item as usize] {
            bail!(
                "{}: item {item} holds a run of {}, not of {}",
                d.display(),
                row.scenario,
                p.scenarios[item as usize]
            );
        }
        Ok(())
    })?;
    Ok(p.report(rows))
}

/// The merge of checked compare shards into `out`: the one-machine files.
pub fn merge(shards: &[(PathBuf, ShardFile)], out: &Path) -> Result<()> {
    let report = report(shards)?;
    let staging = Staging::beside(out)?;
    let stem = report.write_staged(&staging)?;
    let dir = staging.commit()?;
    sayln!(
        "merged {} shards of {} co-simulations",
        shards.len(),
        report.rows.len()
    );
    say(&report.markdown());
    sayln!("wrote {}.{{md,csv,json,svg,png}}", dir.join(stem).display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_round_trips_through_its_json() {
        let mut a = CompareArgs::new(Case::MacroTestbed);
        a.sets = vec!["run.seed=3".into()];
        let p = plan(&a).unwrap();
        let j = plan_json(&a, &p).unwrap();
        let b = args_of(&j).unwrap();
        assert_eq!(plan(&b).unwrap(), p);
        assert_eq!(plan_json(&b, &p).unwrap(), j);
        assert_eq!(stem(&j).as_deref(), Some("compare-macro-testbed"));
        // Another seed is another plan.
        a.sets = vec!["run.seed=4".into()];
        assert_ne!(plan_json(&a, &p).unwrap(), j);
    }

    #[test]
    fn a_row_with_nan_round_trips_to_the_same_csv_cells() {
        let row = Row {
            controller: "lqg".into(),
            scenario: "lqg-mems".into(),
            sample_period_ms: f64::NAN,
            switches_per_iteration: 0.1 + 0.2,
            position_error: -0.0,
            sensing_uw: 1e-300,
            sensing_while_on_uw: 3.0,
            driving_uw: 4.0,
            actuator_uw: 5.0,
            total_uw: 6.0,
            energy_uj: 7.0,
            iterations: 100,
            trajectory_hash: "ab".into(),
        };
        let v = serde_json::to_value(&row).unwrap();
        assert!(v["sample_period_ms"].is_null());
        let back: Row = serde_json::from_value(v).unwrap();
        assert!(back.sample_period_ms.is_nan());
        for (x, y) in [
            (row.switches_per_iteration, back.switches_per_iteration),
            (row.position_error, back.position_error),
            (row.sensing_uw, back.sensing_uw),
        ] {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }
}
