//! `analyze energy --shard K/M` and the merge of its shards (issue 18): the plan's work items
//! are its (setting, seed) co-simulations in grid then seed order ([`super::grid::item`]);
//! a shard runs items K, K+M, … and `piezogait merge` rebuilds the one-machine report from
//! all of them, writing the same `energy.json` and plots.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::ValueEnum;
use serde_json::{Value, json};

use super::grid::SeedRun;
use super::{EnergyArgs, EnergyPlan, output, plan, report, run_items};
use crate::analyze::args::{Planned, sayln};
use crate::cluster::shard::{
    PlanKind, ShardFile, ShardRun, ShardSpec, require_total, results_in_item_order,
};
use crate::staging::Staging;

/// Every flag that changes the results, and the resolved scenario's hash.
fn plan_json(a: &EnergyArgs, p: &EnergyPlan) -> Value {
    json!({
        "controller": a.controller.name(),
        "scenario": p.name,
        "scenario_hash": format!("{:016x}", xxhash_rust::xxh3::xxh3_64(p.base.resolved_toml.as_bytes())),
        "rates_hz": a.rates_hz,
        "drive_at_sample_rate": a.drive_at_sample_rate,
        "switches": a.switches,
        "seeds": a.seeds,
        "iterations": a.iterations,
        "processes": a.processes,
    })
}

/// The flags a plan was made with (`--jobs`, `--out` do not change results).
fn args_of(plan: &Value) -> Result<EnergyArgs> {
    let bad = |k: &str| anyhow::anyhow!("shard.json: energy plan without a valid {k}");
    let controller = plan["controller"]
        .as_str()
        .and_then(|c| Planned::from_str(c, false).ok())
        .ok_or_else(|| bad("controller"))?;
    Ok(EnergyArgs {
        scenario: Some(
            plan["scenario"]
                .as_str()
                .ok_or_else(|| bad("scenario"))?
                .to_owned(),
        ),
        rates_hz: serde_json::from_value(plan["rates_hz"].clone()).map_err(|_| bad("rates_hz"))?,
        drive_at_sample_rate: plan["drive_at_sample_rate"].as_bool().unwrap_or(false),
        switches: serde_json::from_value(plan["switches"].clone()).map_err(|_| bad("switches"))?,
        seeds: plan["seeds"].as_u64().ok_or_else(|| bad("seeds"))?,
        iterations: plan["iterations"]
            .as_u64()
            .ok_or_else(|| bad("iterations"))?,
        processes: plan["processes"].as_bool().unwrap_or(false),
        ..EnergyArgs::new(controller)
    })
}

/// Runs shard `spec` (no file written).
pub fn run_shard(a: &EnergyArgs, spec: ShardSpec) -> Result<ShardFile> {
    let p = plan(a)?;
    let total = p.items(a.seeds);
    let items = spec.items(total);
    let runs = run_items(a, &p, &items)?;
    ShardFile::new(
        PlanKind::Energy,
        plan_json(a, &p),
        spec,
        total,
        items,
        &runs,
    )
}

/// `analyze energy --shard K/M`: one shard into `out/shard-K-of-M/`.
pub fn command(a: &EnergyArgs, spec: ShardSpec, out: &Path) -> Result<()> {
    plan(a)?;
    let run = ShardRun::start(out, spec)?;
    let path = run.finish(run_shard(a, spec))?;
    sayln!("shard {spec}: wrote {}", path.display());
    sayln!(
        "when every shard is there: piezogait merge {}",
        out.display()
    );
    Ok(())
}

/// The merge of checked energy shards into `out`: the one-machine files.
pub fn merge(shards: &[(PathBuf, ShardFile)], out: &Path) -> Result<()> {
    let f0 = &shards[0].1;
    let a = args_of(&f0.plan)?;
    let p = plan(&a)?;
    if plan_json(&a, &p) != f0.plan {
        bail!(
            "the scenario {} is not what the shards ran (its resolved text changed since)",
            p.name
        );
    }
    require_total(shards, p.items(a.seeds), "settings × seeds")?;
    let runs = results_in_item_order(shards, |d, item, run: &SeedRun| {
        let seed = super::grid::item(item, a.seeds).1;
        if run.seed != seed {
            bail!(
                "{}: item {item} holds seed {}, not {seed}",
                d.display(),
                run.seed
            );
        }
        Ok(())
    })?;
    let report = report(&a, &p, runs)?.json();
    let staging = Staging::beside(out)?;
    output::write(&staging, &report)?;
    staging.commit()?;
    sayln!(
        "merged {} shards of {} co-simulations",
        shards.len(),
        f0.total_items
    );
    output::print_table(&report);
    sayln!("wrote {}", out.join("energy.json").display());
    Ok(())
}
