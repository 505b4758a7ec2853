//! `piezogait merge DIR...`: shards back into what one machine writes. Every shard must carry
//! the same fingerprint (plan and binary), every shard K of M must be there exactly once, and
//! so must every item of the plan; then the kind's own writer ([`PlanKind`]: a sweep's
//! [`SweepReport::write`], energy's, compare's or latency's merge) writes the same files a
//! one-machine run of the plan writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use plant_proc::config::keys::MAX_ITERATIONS;

use super::shard::{self, PlanKind, ShardFile, ShardSpec};
use crate::analyze::sweep::{SeedResult, SweepPlan, SweepReport};
use crate::say::sayln;

/// The flags of `piezogait merge`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Each DIR is a shard directory (holding shard.json) or a directory holding \
shard-K-of-M/ directories (the --out of `sweep --shard`, `analyze energy --shard`, `compare \
--shard` or `analyze latency --shard`); the kind of plan in shard.json says which files to \
write. Fails, writing nothing, naming the cause if the shards belong to different plans, \
kinds or binaries, if a shard or an item is missing or given twice.\n\nExamples:\n  piezogait merge out/sweep-saa-mems\n  piezogait merge \
a/shard-0-of-2 b/shard-1-of-2 --out merged"
)]
pub struct MergeArgs {
    /// Shard directories, or directories holding them.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory (default: the directory holding the first shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The shard directories named by `dirs`: each one itself if it holds `shard.json`, else its
/// `shard-K-of-M/` subdirectories.
pub fn shard_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for d in dirs {
        if d.join("shard.json").is_file() {
            out.push(d.clone());
            continue;
        }
        let entries = std::fs::read_dir(d).with_context(|| format!("{}", d.display()))?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                ShardSpec::from_dir_name(&name).is_some() && e.path().join("shard.json").is_file()
            })
            .map(|e| e.path())
            .collect();
        if found.is_empty() {
            bail!(
                "{}: no shard here (neither DIR/shard.json nor DIR/shard-K-of-M/shard.json)",
                d.display()
            );
        }
        found.sort();
        out.append(&mut found);
    }
    Ok(out)
}

/// The fields in which two plans differ (top-level keys, and the binary).
fn differences(a: &ShardFile, b: &ShardFile) -> Vec<String> {
    let mut out = Vec::new();
    if a.kind != b.kind {
        out.push(format!("kind ({} vs {})", a.kind, b.kind));
    }
    if let (Some(pa), Some(pb)) = (a.plan.as_object(), b.plan.as_object()) {
        for (k, va) in pa {
            let vb = pb.get(k).cloned().unwrap_or_default();
            if *va != vb {
                out.push(format!("{k} ({va} vs {vb})"));
            }
        }
    }
    if a.binary != b.binary {
        out.push(format!(
            "binary (version {} build {} vs version {} build {})",
            a.binary.version, a.binary.build, b.binary.version, b.binary.build
        ));
    }
    if a.total_items != b.total_items {
        out.push(format!(
            "total_items ({} vs {})",
            a.total_items, b.total_items
        ));
    }
    if a.shard.count != b.shard.count {
        out.push(format!(
            "shard count ({} vs {})",
            a.shard.count, b.shard.count
        ));
    }
    out
}

/// Reads and checks the shards: each one whole ([`shard::read`]), one plan, each shard K of M
/// once, each item once.
pub fn check(dirs: &[PathBuf]) -> Result<Vec<(PathBuf, ShardFile)>> {
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.clone(), shard::read(d)?));
    }
    let (d0, f0) = &shards[0];
    for (d, f) in &shards[1..] {
        let diff = differences(f0, f);
        if f.fingerprint != f0.fingerprint || !diff.is_empty() {
            bail!(
                "{} and {} are shards of different plans (fingerprints {} and {}): they differ in {}",
                d0.display(),
                d.display(),
                f0.fingerprint,
                f.fingerprint,
                if diff.is_empty() {
                    "their fingerprints only".to_owned()
                } else {
                    diff.join(", ")
                }
            );
        }
    }
    let m = f0.shard.count;
    let mut by_index: BTreeMap<u64, &Path> = BTreeMap::new();
    for (d, f) in &shards {
        if let Some(other) = by_index.insert(f.shard.index, d) {
            bail!(
                "shard {} is given twice: {} and {}",
                f.shard,
                other.display(),
                d.display()
            );
        }
        // Each shard's items are those of its K/M ([`ShardFile::validate`]), so every item
        // is there exactly once when every K is.
    }
    let missing: Vec<String> = (0..m)
        .filter(|k| !by_index.contains_key(k))
        .map(|k| format!("{k}/{m}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "shard{} {} of the plan missing (have {}); re-run with --shard K/M and merge again",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
            by_index
                .keys()
                .map(|k| format!("{k}/{m}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(shards)
}

/// The one-machine report of a sweep's checked shards: the plan's seed count, every item
/// its seed's legs (as many as the plan's scenario has, each once), every count within
/// what a run can give and `end_within` what the plan's tolerance says of `final_error`.
pub fn sweep_report(shards: &[(PathBuf, ShardFile)]) -> Result<SweepReport> {
    let f0 = &shards[0].1;
    let plan: SweepPlan =
        serde_json::from_value(f0.plan.clone()).context("shard.json: not a sweep plan")?;
    shard::require_total(shards, plan.seeds, "a sweep's seeds")?;
    let mut runs = Vec::new();
    for (d, f) in shards {
        for (pos, item) in f.items.iter().enumerate() {
            let legs: Vec<SeedResult> = f.result(d, pos)?;
            let seed = plan.first_seed + item;
            let at = |what: String| format!("{}: item {item} (seed {seed}): {what}", d.display());
            if legs.len() as u64 != plan.legs {
                bail!(at(format!(
                    "{} legs, but the plan's scenario has {}",
                    legs.len(),
                    plan.legs
                )));
            }
            for (n, leg) in legs.iter().enumerate() {
                if leg.seed != seed || leg.leg != n as u64 {
                    bail!(at(format!(
                        "result {n} is seed {} leg {}, not seed {seed} leg {n}",
                        leg.seed, leg.leg
                    )));
                }
                check_leg(&plan, leg).map_err(|e| anyhow::anyhow!(at(format!("leg {n}: {e}"))))?;
            }
            runs.extend(legs);
        }
    }
    Ok(SweepReport::from_plan(&plan, runs))
}

/// One leg's figures within what a run of `plan` gives.
fn check_leg(plan: &SweepPlan, r: &SeedResult) -> Result<(), String> {
    let most = MAX_ITERATIONS as u64;
    for (name, v) in [
        ("iterations_to_converge", r.iterations_to_converge),
        ("first_within", r.first_within),
        ("first_within_applied", r.first_within_applied),
    ] {
        if let Some(v) = v.filter(|&v| v > most) {
            return Err(format!(
                "{name} {v}: allowed 0..={most} (plant.iterations is at most {most})"
            ));
        }
    }
    for (name, v) in [
        ("final_error", r.final_error),
        ("final_error_estimate", r.final_error_estimate),
    ] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!("{name} {v}: allowed a finite error >= 0"));
        }
    }
    let within = r.final_error.is_some_and(|e| e <= plan.tolerance);
    if r.end_within != within {
        return Err(format!(
            "end_within {} with final_error {:?}, but the plan's tolerance {} says {within}",
            r.end_within, r.final_error, plan.tolerance
        ));
    }
    Ok(())
}

/// `piezogait merge`.
pub fn command(a: &MergeArgs) -> Result<()> {
    let dirs = shard_dirs(&a.dirs)?;
    let shards = check(&dirs)?;
    let kind = shards[0].1.kind;
    let out = match &a.out {
        Some(o) => o.clone(),
        None => match shards[0].0.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        },
    };
    match kind {
        PlanKind::Sweep => {
            let report = sweep_report(&shards)?;
            let path = report.write(&out)?;
            sayln!("merged {} shards of {} seeds", shards.len(), report.seeds);
            sayln!("{}", report.headline());
            let dir = path.parent().unwrap_or(&out);
            let files = crate::analyze::sweep::output::FILES;
            sayln!("wrote {}/: {}", dir.display(), files.join(", "));
        }
        PlanKind::Energy => crate::analyze::energy::shard::merge(&shards, &out)?,
        PlanKind::Compare => crate::analyze::compare::shard::merge(&shards, &out)?,
        PlanKind::Latency => crate::analyze::latency::shard::merge(&shards, &out)?,
    }
    Ok(())
}
