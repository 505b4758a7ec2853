//! `piezogait status DIR`: how far a sharded run is, read from the files its shards wrote
//! (`shard-K-of-M/shard.json`, `.running` and `.failed` markers; see [`super::shard`]). A
//! running marker whose process is gone (on this host) counts as failed: Slurm kills a task
//! at its time limit without letting it write anything.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use super::shard::{self, MarkerInfo, PlanKind, ShardSpec};
use crate::say::sayln;

/// The flags of `piezogait status`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  piezogait status out/sweep-saa-mems")]
pub struct StatusArgs {
    /// A sharded run's output directory (`--out` of `sweep|compare|analyze energy|analyze
    /// latency --shard`, or of `slurm ...`).
    pub dir: PathBuf,
    /// Print the status as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One shard's state.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "state")]
pub enum ShardState {
    Done {
        wall_time_s: f64,
    },
    Running {
        host: String,
        pid: u32,
        since_unix_s: u64,
    },
    Failed {
        host: String,
        error: String,
    },
    Pending,
}

/// Every shard of the directory, by index, and the shard count.
#[derive(Debug, Clone, Serialize)]
pub struct Status {
    pub shards: u64,
    pub states: BTreeMap<u64, ShardState>,
    /// Whether the merged result (`sweep.json`, `energy.json`, `compare-<case>.json` or
    /// `latency.json`, by the kind of plan of its finished shards) is there.
    pub merged: bool,
}

impl Status {
    pub fn count(&self, f: fn(&ShardState) -> bool) -> usize {
        self.states.values().filter(|s| f(s)).count()
    }
}

/// Linux's largest pid (`PID_MAX_LIMIT`; `/proc/sys/kernel/pid_max` is at most this).
const PID_MAX: u32 = 1 << 22;

/// Whether a running marker's process is still that shard's run: `None` on another host
/// (which this one cannot see), else `Ok` or why it is not. A pid outside 1..=[`PID_MAX`]
/// is no process (0 and 2^32−1 would ask `kill` about a group or every process); a pid that
/// is alive but started at another time than the marker says was reused, and one from an
/// older marker (no start time) is the shard's only if it runs a `--shard`.
fn alive_here(info: &MarkerInfo) -> Option<Result<(), String>> {
    if info.host != shard::hostname() {
        return None;
    }
    let (pid, host) = (info.pid, &info.host);
    if !(1..=PID_MAX).contains(&pid) {
        return Some(Err(format!(
            "its marker says pid {pid}: allowed 1..={PID_MAX} (a Linux pid)"
        )));
    }
    let gone = format!("process {pid} on {host} is gone without finishing");
    let Some(now) = shard::start_ticks(pid) else {
        return Some(Err(gone));
    };
    let same = match info.start_ticks {
        Some(t) => t == now,
        None => std::fs::read(format!("/proc/{pid}/cmdline"))
            .is_ok_and(|c| c.split(|&b| b == 0).any(|w| w == b"--shard")),
    };
    Some(if same {
        Ok(())
    } else {
        Err(format!("{gone} (pid {pid} is now another process)"))
    })
}

fn read_marker(p: &Path) -> Option<MarkerInfo> {
    let text = crate::input::read_text(p, 1 << 20).ok()?;
    serde_json::from_str(&text).ok()
}

/// The file a merge of `f`'s plan writes first among its results.
fn result_file(f: &shard::ShardFile) -> Option<String> {
    Some(match f.kind {
        PlanKind::Sweep => "sweep.json".to_owned(),
        PlanKind::Energy => "energy.json".to_owned(),
        PlanKind::Compare => format!("{}.json", crate::analyze::compare::shard::stem(&f.plan)?),
        PlanKind::Latency => "latency.json".to_owned(),
    })
}

/// The status of `dir`.
pub fn status(dir: &Path) -> Result<Status> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("{}", dir.display()))?;
    let mut counts = std::collections::BTreeSet::new();
    let mut seen: Vec<(ShardSpec, ShardState)> = Vec::new();
    // A finished shard's plan says which file its merge writes.
    let mut merged_file: Option<PathBuf> = None;
    for e in entries.filter_map(|e| e.ok()) {
        let name = e.file_name().to_string_lossy().into_owned();
        let (stem, ext) = name.rsplit_once('.').unwrap_or((&name, ""));
        let (Some(spec), path) = (ShardSpec::from_dir_name(stem), e.path()) else {
            continue;
        };
        let state = match ext {
            "" if path.join("shard.json").is_file() => match shard::read(&path) {
                Ok(f) => {
                    merged_file = merged_file.or_else(|| result_file(&f).map(|n| dir.join(n)));
                    ShardState::Done {
                        wall_time_s: f.wall_time_s,
                    }
                }
                Err(err) => ShardState::Failed {
                    host: String::new(),
                    error: format!("{err:#}"),
                },
            },
            "running" => {
                let Some(i) = read_marker(&path) else {
                    continue;
                };
                match alive_here(&i) {
                    Some(Err(error)) => ShardState::Failed {
                        error,
                        host: i.host,
                    },
                    _ => ShardState::Running {
                        host: i.host,
                        pid: i.pid,
                        since_unix_s: i.started_unix_s,
                    },
                }
            }
            "failed" => {
                let i = read_marker(&path);
                ShardState::Failed {
                    host: i.as_ref().map_or_else(String::new, |i| i.host.clone()),
                    error: i.and_then(|i| i.error).unwrap_or_default(),
                }
            }
            _ => continue,
        };
        counts.insert(spec.count);
        seen.push((spec, state));
    }
    if counts.len() > 1 {
        bail!(
            "{}: shards of different splits ({} shards): one directory per plan",
            dir.display(),
            counts
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(" and ")
        );
    }
    let submitted = match counts.iter().next() {
        Some(_) => None,
        None => submitted_array(dir)?,
    };
    let Some(m) = counts.iter().next().copied().or(submitted) else {
        bail!("{}: no shard has written anything here", dir.display());
    };
    let mut states: BTreeMap<u64, ShardState> = (0..m).map(|k| (k, ShardState::Pending)).collect();
    // A finished shard outranks a stale marker; a live run outranks an earlier failure.
    let rank = |s: &ShardState| match s {
        ShardState::Done { .. } => 3,
        ShardState::Running { .. } => 2,
        ShardState::Failed { .. } => 1,
        ShardState::Pending => 0,
    };
    for (spec, st) in seen {
        let slot = states.entry(spec.index).or_insert(ShardState::Pending);
        if rank(&st) > rank(slot) {
            *slot = st;
        }
    }
    Ok(Status {
        shards: m,
        states,
        merged: merged_file.is_some_and(|f| f.is_file()),
    })
}

/// The shard count of a Slurm array `piezogait slurm` wrote into `dir` (`#SBATCH
/// --array=0-N` of `slurm/shards.sbatch`), so that a submitted array whose tasks have not
/// started yet reads as that many pending shards; `None` without such a script, an error
/// naming the line if N + 1 is more shards than a plan may have.
fn submitted_array(dir: &Path) -> Result<Option<u64>> {
    let path = dir.join("slurm").join("shards.sbatch");
    let Ok(script) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let directive = super::slurm::ARRAY_DIRECTIVE;
    let Some(range) = script.lines().find_map(|l| l.strip_prefix(directive)) else {
        return Ok(None);
    };
    let digits = range
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap_or("");
    match digits.parse::<u64>() {
        Ok(last) if last < shard::MAX_SHARDS => Ok(Some(last + 1)),
        Err(_) if digits.is_empty() => Ok(None),
        _ => bail!(
            "{}: {directive}{digits}: allowed 0-N with N < {} (at most {} shards)",
            path.display(),
            shard::MAX_SHARDS,
            shard::MAX_SHARDS
        ),
    }
}

/// `piezogait status`.
pub fn command(a: &StatusArgs) -> Result<()> {
    let s = status(&a.dir)?;
    if a.json {
        sayln!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(());
    }
    let m = s.shards;
    for (k, st) in &s.states {
        let line = match st {
            ShardState::Done { wall_time_s } => format!("done     ({wall_time_s:.1} s)"),
            ShardState::Running { host, pid, .. } => format!("running  (pid {pid} on {host})"),
            ShardState::Failed { host, error } => format!("FAILED   on {host}: {error}"),
            ShardState::Pending => "pending".to_owned(),
        };
        sayln!("shard {k}/{m}: {line}");
    }
    sayln!(
        "{}: {} shards: {} done, {} running, {} failed, {} pending; merged: {}",
        a.dir.display(),
        m,
        s.count(|x| matches!(x, ShardState::Done { .. })),
        s.count(|x| matches!(x, ShardState::Running { .. })),
        s.count(|x| matches!(x, ShardState::Failed { .. })),
        s.count(|x| matches!(x, ShardState::Pending)),
        if s.merged { "yes" } else { "no" }
    );
    let failed: Vec<u64> = s
        .states
        .iter()
        .filter(|(_, x)| matches!(x, ShardState::Failed { .. }))
        .map(|(k, _)| *k)
        .collect();
    if !failed.is_empty() {
        sayln!(
            "re-run a failed shard alone with the same command and --shard K/{m} (K in {}), then \
             piezogait merge {}",
            failed
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            a.dir.display()
        );
    }
    Ok(())
}
