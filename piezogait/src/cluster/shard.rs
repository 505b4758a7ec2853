//! A shard of a plan: which items it runs, what it writes, and the fingerprint that keeps
//! shards of different plans (or of different binaries) from ever being merged.
//!
//! Layout of a sharded output directory `OUT`:
//! * `OUT/shard-K-of-M/shard.json`: a finished shard ([`ShardFile`]), committed whole;
//! * `OUT/shard-K-of-M.running`: written when the shard starts, removed when it ends;
//! * `OUT/shard-K-of-M.failed`: written when it fails, with the error (removed by a re-run).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::staging::Staging;

/// Layout version of `shard.json`.
pub const SHARD_FORMAT: u32 = 1;

/// `--shard K/M`: shard K (0-based, as `$SLURM_ARRAY_TASK_ID`) of M.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    pub index: u64,
    pub count: u64,
}

/// The most shards a plan may be split into (Slurm's default MaxArraySize is 1001).
pub const MAX_SHARDS: u64 = 100_000;

impl FromStr for ShardSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: allowed K/M with 1 <= M <= {MAX_SHARDS} and 0 <= K < M");
        let (k, m) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<u64>().map_err(|_| bad())?,
            m.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(bad());
        }
        Ok(ShardSpec { index, count })
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl ShardSpec {
    /// The items of a plan of `total` items this shard runs: K, K+M, K+2M, …
    pub fn items(&self, total: u64) -> Vec<u64> {
        (self.index..total).step_by(self.count as usize).collect()
    }

    /// How many items of a plan of `total` items this shard runs (what [`Self::items`]
    /// holds, without building it).
    pub fn item_count(&self, total: u64) -> u64 {
        if self.index >= total {
            0
        } else {
            (total - self.index - 1) / self.count + 1
        }
    }

    /// Whether K/M is a valid split (what `--shard` accepts; a file may hold anything).
    pub fn is_valid(&self) -> bool {
        (1..=MAX_SHARDS).contains(&self.count) && self.index < self.count
    }

    /// The shard's directory name, `shard-K-of-M`.
    pub fn dir_name(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// Parses a `shard-K-of-M` name (a directory or the stem of a marker file).
    pub fn from_dir_name(name: &str) -> Option<Self> {
        let rest = name.strip_prefix("shard-")?;
        let (k, m) = rest.split_once("-of-")?;
        format!("{k}/{m}").parse().ok()
    }
}

/// The binary that ran a shard: results of two builds are not assumed equal.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Binary {
    /// The crate version.
    pub version: String,
    /// xxh3-64 of the launcher executable's bytes (hex).
    pub build: String,
}

impl Binary {
    /// This process's binary.
    pub fn current() -> Result<Self> {
        let exe = std::env::current_exe().context("locating the piezogait executable")?;
        let bytes = std::fs::read(&exe).with_context(|| format!("reading {}", exe.display()))?;
        Ok(Binary {
            version: env!("CARGO_PKG_VERSION").to_owned(),
            build: format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&bytes)),
        })
    }
}

/// What a plan is a plan of: the commands that shard (a closed set: `merge` writes each
/// kind's own files). Spelled in `shard.json` as its command name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanKind {
    /// `piezogait sweep`: one item per seed.
    Sweep,
    /// `piezogait analyze energy`: one item per (setting, seed) run.
    Energy,
    /// `piezogait compare`: one item per controller's co-simulation.
    Compare,
    /// `piezogait analyze latency`: one item per (controller, latency, seed) run.
    Latency,
}

impl PlanKind {
    pub const ALL: [PlanKind; 4] = [
        PlanKind::Sweep,
        PlanKind::Energy,
        PlanKind::Compare,
        PlanKind::Latency,
    ];

    /// The name in `shard.json` (and in the fingerprint).
    pub fn name(self) -> &'static str {
        match self {
            PlanKind::Sweep => "sweep",
            PlanKind::Energy => "energy",
            PlanKind::Compare => "compare",
            PlanKind::Latency => "latency",
        }
    }

    /// The command whose `--shard K/M` makes such shards (what a failed shard re-runs).
    pub fn command(self) -> &'static str {
        match self {
            PlanKind::Sweep => "sweep",
            PlanKind::Energy => "analyze energy",
            PlanKind::Compare => "compare",
            PlanKind::Latency => "analyze latency",
        }
    }

    /// The most items a plan of this kind can have (its command's own bounds), so that no
    /// `total_items` read from a file sizes anything beyond what a real plan needs.
    pub fn max_items(self) -> u64 {
        match self {
            PlanKind::Sweep => crate::analyze::sweep::MAX_SEEDS,
            // settings × seeds × --iterations (at least 2) is bounded.
            PlanKind::Energy => crate::analyze::energy::MAX_RUN_ITERATIONS / 2,
            // `ComparePlan::scenarios` is a `[&str; 3]`.
            PlanKind::Compare => 3,
            PlanKind::Latency => crate::analyze::latency::MAX_RUNS as u64,
        }
    }

    /// Every kind's name, for an error message.
    pub fn names() -> String {
        let n: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
        n.join(", ")
    }
}

impl std::fmt::Display for PlanKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The fingerprint of a plan: xxh3-64 (hex) over its kind, its plan and the binary.
pub fn fingerprint(kind: PlanKind, plan: &serde_json::Value, binary: &Binary) -> String {
    let doc = serde_json::json!({ "kind": kind.name(), "plan": plan, "binary": binary });
    format!(
        "{:016x}",
        xxhash_rust::xxh3::xxh3_64(doc.to_string().as_bytes())
    )
}

/// `shard.json`: one shard's items and their full results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile {
    pub shard_format: u32,
    /// What was sharded.
    pub kind: PlanKind,
    pub fingerprint: String,
    /// The whole plan (every flag that changes results), as the one-machine command has it.
    pub plan: serde_json::Value,
    pub binary: Binary,
    pub shard: ShardSpec,
    /// Total items of the plan (a sweep: seeds).
    pub total_items: u64,
    /// The plan's items this shard ran (0-based).
    pub items: Vec<u64>,
    /// Per item, in `items` order: its results (a sweep: the seed's legs).
    pub results: Vec<serde_json::Value>,
    /// Wall time of the shard (not part of any merged result).
    pub wall_time_s: f64,
}

impl ShardFile {
    /// Shard `spec` of a `kind` plan of `total_items` items: the `items` it ran and their
    /// `results` (in `items` order), fingerprinted with this binary.
    pub fn new<R: Serialize>(
        kind: PlanKind,
        plan: serde_json::Value,
        spec: ShardSpec,
        total_items: u64,
        items: Vec<u64>,
        results: &[R],
    ) -> Result<Self> {
        let binary = Binary::current()?;
        Ok(ShardFile {
            shard_format: SHARD_FORMAT,
            kind,
            fingerprint: fingerprint(kind, &plan, &binary),
            plan,
            binary,
            shard: spec,
            total_items,
            items,
            results: results
                .iter()
                .map(serde_json::to_value)
                .collect::<Result<_, _>>()?,
            wall_time_s: 0.0,
        })
    }

    /// What must hold of any shard file, whatever its kind, before anything is sized by its
    /// counts: a valid split, `total_items` within what a plan of its kind can have, its
    /// fingerprint that of its own plan and binary (an edited plan is not the plan that
    /// ran), and exactly the items shard K of M of `total_items` runs, one result each.
    pub fn validate(&self) -> Result<()> {
        let spec = self.shard;
        if !spec.is_valid() {
            bail!(
                "shard {}/{}: allowed K/M with 1 <= M <= {MAX_SHARDS} and 0 <= K < M",
                spec.index,
                spec.count
            );
        }
        let most = self.kind.max_items();
        if !(1..=most).contains(&self.total_items) {
            bail!(
                "total_items {}: allowed 1..={most} (the most items a {} plan has)",
                self.total_items,
                self.kind
            );
        }
        let own = fingerprint(self.kind, &self.plan, &self.binary);
        if self.fingerprint != own {
            bail!(
                "fingerprint {} is not that of the plan and binary it holds ({own}): the file \
                 was edited or is damaged",
                self.fingerprint
            );
        }
        let want = spec.item_count(self.total_items);
        let nth = |pos: usize| (spec.count.checked_mul(pos as u64))?.checked_add(spec.index);
        let first_wrong = (self.items.iter().enumerate()).find(|&(pos, &i)| Some(i) != nth(pos));
        if self.items.len() as u64 != want || first_wrong.is_some() {
            bail!(
                "holds {} items{}, but shard {spec} of a {}-item plan runs {want}: {}, {}+{}, …",
                self.items.len(),
                first_wrong.map_or(String::new(), |(pos, i)| format!(" (item {i} at {pos})")),
                self.total_items,
                spec.index,
                spec.index,
                spec.count
            );
        }
        if self.results.len() != self.items.len() {
            bail!(
                "holds {} results for its {} items",
                self.results.len(),
                self.items.len()
            );
        }
        Ok(())
    }

    /// Item `item`'s result (at `pos` in this shard) as `T`, or an error naming the shard.
    pub fn result<T: serde::de::DeserializeOwned>(&self, dir: &Path, pos: usize) -> Result<T> {
        let item = self.items[pos];
        serde_json::from_value(self.results[pos].clone()).with_context(|| {
            format!(
                "{}: item {item}: not a result of a {} shard",
                dir.display(),
                self.kind
            )
        })
    }
}

/// Every item's result of checked `shards` as `T`, in item order (the order one machine runs
/// them), each first passed to `check(shard dir, item, &result)`, which may refuse it.
pub fn results_in_item_order<T: serde::de::DeserializeOwned>(
    shards: &[(PathBuf, ShardFile)],
    mut check: impl FnMut(&Path, u64, &T) -> Result<()>,
) -> Result<Vec<T>> {
    let mut all: Vec<(u64, T)> = Vec::new();
    for (d, f) in shards {
        for (pos, &item) in f.items.iter().enumerate() {
            let r: T = f.result(d, pos)?;
            check(d, item, &r)?;
            all.push((item, r));
        }
    }
    all.sort_by_key(|(i, _)| *i);
    Ok(all.into_iter().map(|(_, r)| r).collect())
}

/// The marker files beside the shard directories.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Running,
    Failed,
}

impl Marker {
    pub fn ext(self) -> &'static str {
        match self {
            Marker::Running => "running",
            Marker::Failed => "failed",
        }
    }
    pub fn path(self, out: &Path, spec: &ShardSpec) -> PathBuf {
        out.join(format!("{}.{}", spec.dir_name(), self.ext()))
    }
}

/// What a marker says: where and since when the shard ran, and why it failed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MarkerInfo {
    pub host: String,
    pub pid: u32,
    /// The process's start time (clock ticks after boot, `/proc/PID/stat` field 22): a pid
    /// now held by another process has another. Absent in markers of older piezogaits.
    #[serde(default)]
    pub start_ticks: Option<u64>,
    pub started_unix_s: u64,
    pub slurm_job: Option<String>,
    pub error: Option<String>,
}

/// The start time of process `pid` (clock ticks after boot, field 22 of `/proc/PID/stat`),
/// or `None` if there is no such process (or no /proc).
pub fn start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Field 2, the command name, is in parentheses and may hold spaces and ')': the fields
    // after its last ')' are 3, 4, …
    let (_, rest) = stat.rsplit_once(')')?;
    rest.split_whitespace().nth(22 - 3)?.parse().ok()
}

/// This machine's host name.
pub fn hostname() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates on success.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return "unknown".to_owned();
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// A shard in progress: marks itself running in `out`, and on [`ShardRun::finish`] commits
/// its directory (or marks itself failed).
pub struct ShardRun {
    out: PathBuf,
    spec: ShardSpec,
    info: MarkerInfo,
    started: std::time::Instant,
}

impl ShardRun {
    /// Marks shard `spec` of `out` running (creating `out`), clearing an earlier failure.
    pub fn start(out: &Path, spec: ShardSpec) -> Result<Self> {
        std::fs::create_dir_all(out).with_context(|| format!("--out {}", out.display()))?;
        let info = MarkerInfo {
            host: hostname(),
            pid: std::process::id(),
            start_ticks: start_ticks(std::process::id()),
            started_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            slurm_job: std::env::var("SLURM_JOB_ID").ok(),
            error: None,
        };
        let _ = std::fs::remove_file(Marker::Failed.path(out, &spec));
        write_atomic(
            &Marker::Running.path(out, &spec),
            &serde_json::to_vec_pretty(&info)?,
        )?;
        Ok(ShardRun {
            out: out.to_owned(),
            spec,
            info,
            started: std::time::Instant::now(),
        })
    }

    /// Ends the shard: commits `OUT/shard-K-of-M/shard.json` from `file` (its wall time
    /// filled in here), or writes the failure marker. Either way the running marker goes.
    pub fn finish(self, file: Result<ShardFile>) -> Result<PathBuf> {
        let committed = file.and_then(|mut f| {
            f.wall_time_s = self.started.elapsed().as_secs_f64();
            let staging = Staging::beside(&self.out.join(self.spec.dir_name()))?;
            staging.write("shard.json", &serde_json::to_vec_pretty(&f)?)?;
            staging.commit()
        });
        let _ = std::fs::remove_file(Marker::Running.path(&self.out, &self.spec));
        match committed {
            Ok(dir) => Ok(dir.join("shard.json")),
            Err(e) => {
                let info = MarkerInfo {
                    error: Some(format!("{e:#}")),
                    ..self.info
                };
                let marker = Marker::Failed.path(&self.out, &self.spec);
                if let Ok(bytes) = serde_json::to_vec_pretty(&info) {
                    let _ = write_atomic(&marker, &bytes);
                }
                Err(e)
            }
        }
    }
}

/// Reads `dir/shard.json`.
pub fn read(dir: &Path) -> Result<ShardFile> {
    let path = dir.join("shard.json");
    let text = crate::input::read_text(&path, crate::input::MAX_RUN_FILE_BYTES)?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not a shard", path.display()))?;
    // The format and the kind first, so a newer piezogait's shard is named as such.
    let format = v["shard_format"].as_u64();
    if format != Some(u64::from(SHARD_FORMAT)) {
        bail!(
            "{}: shard_format {} (this piezogait reads {SHARD_FORMAT})",
            path.display(),
            v["shard_format"]
        );
    }
    let kind = v["kind"].clone();
    if serde_json::from_value::<PlanKind>(kind.clone()).is_err() {
        bail!(
            "{}: shards of kind {kind}: this piezogait merges {}",
            path.display(),
            PlanKind::names()
        );
    }
    let f: ShardFile =
        serde_json::from_value(v).with_context(|| format!("{}: not a shard", path.display()))?;
    f.validate()
        .with_context(|| format!("{}", path.display()))?;
    Ok(f)
}

/// Refuses checked `shards` whose `total_items` is not `total`, the item count of the plan
/// they hold as its command computes it (a count edited in every shard still fits them all).
pub fn require_total(shards: &[(PathBuf, ShardFile)], total: u64, items: &str) -> Result<()> {
    for (d, f) in shards {
        if f.total_items != total {
            bail!(
                "{}: total_items {}, but its plan has {total} items ({items})",
                d.display(),
                f.total_items
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_items() {
        let m = 4;
        let mut all: Vec<u64> = (0..m)
            .flat_map(|k| ShardSpec { index: k, count: m }.items(10))
            .collect();
        assert_eq!(ShardSpec { index: 1, count: 4 }.items(10), vec![1, 5, 9]);
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        // More shards than items: the extra shards are empty.
        assert!(ShardSpec { index: 5, count: 8 }.items(3).is_empty());
    }

    #[test]
    fn shard_flag_is_checked() {
        assert_eq!("2/4".parse(), Ok(ShardSpec { index: 2, count: 4 }));
        for bad in ["4/4", "1/0", "x/2", "3", "-1/2", "1/100001"] {
            let e = bad.parse::<ShardSpec>().unwrap_err();
            assert!(
                e.contains("--shard") && e.contains("0 <= K < M"),
                "{bad}: {e}"
            );
        }
        let s = ShardSpec { index: 3, count: 7 };
        assert_eq!(ShardSpec::from_dir_name(&s.dir_name()), Some(s));
        assert_eq!(ShardSpec::from_dir_name("shard-7-of-7"), None);
    }

    #[test]
    fn fingerprints_differ_with_plan_and_build() {
        let b = Binary {
            version: "1".into(),
            build: "a".into(),
        };
        let p = serde_json::json!({"seeds": 8});
        let f = fingerprint(PlanKind::Sweep, &p, &b);
        assert_eq!(f, fingerprint(PlanKind::Sweep, &p, &b));
        assert_ne!(
            f,
            fingerprint(PlanKind::Sweep, &serde_json::json!({"seeds": 9}), &b)
        );
        assert_ne!(f, fingerprint(PlanKind::Compare, &p, &b));
        let b2 = Binary {
            build: "b".into(),
            ..b.clone()
        };
        assert_ne!(f, fingerprint(PlanKind::Sweep, &p, &b2));
    }

    #[test]
    fn plan_kinds_are_spelled_as_their_names_in_shard_json() {
        for k in PlanKind::ALL {
            let v = serde_json::to_value(k).unwrap();
            assert_eq!(v, serde_json::json!(k.name()));
            assert_eq!(serde_json::from_value::<PlanKind>(v).unwrap(), k);
        }
        assert!(serde_json::from_value::<PlanKind>(serde_json::json!("bench")).is_err());
    }
}
