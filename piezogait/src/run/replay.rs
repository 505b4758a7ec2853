//! `piezogait replay RUN_DIR`: re-runs a finished run from its `scenario.toml` with every
//! disturbance its `events.csv` logged (scheduled or injected) scheduled at the rendezvous it
//! was applied at, and passes only if the trajectory hash is the original's.
//!
//! Everything is read and checked before anything runs or is written: the original's hash
//! (from its `summary.json`), the event log (a regular text file whose rows agree in number
//! with the disturbances `plant.json` says were applied), the scenario. The replay goes into
//! a new run directory beside the original (never into it), and is committed only if its
//! hash matches: a failed replay leaves nothing.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use plant_proc::disturbance::{ScheduledDisturbance, csv};

use crate::input::{self, MAX_RUN_FILE_BYTES, read_text};
use crate::run::launch::hosts::{OutDir, RunOptions};
use crate::run::launch::{RunResult, run_accepted};
use crate::run::scenario::Scenario;
use crate::say::sayln;

/// The flags of `piezogait replay`.
#[derive(Debug, Args)]
#[command(
    after_help = "Reads the original's scenario.toml, events.csv and summary.json, runs \
the scenario again with the logged disturbances scheduled at the simulation times they landed, \
and keeps the replay only if its trajectory hash equals the original's (otherwise it fails and \
writes nothing).\n\n\
Examples:\n  piezogait replay out/hexapod-disturbances/latest\n  \
piezogait replay out/hexapod-tripod-flat/<run-id> --out replays/try1"
)]
pub struct ReplayArgs {
    /// A finished run's output directory (its scenario.toml and events.csv are replayed).
    pub run_dir: PathBuf,
    /// Where to write the replay: directly into DIR (which must not be the original run
    /// directory or inside it). Default: a new run directory beside the original.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// What a replay read from the original run, before running anything.
#[derive(Debug, Clone)]
pub struct Original {
    /// The original run directory, resolved.
    pub dir: PathBuf,
    /// Its trajectory hash (32 hex digits).
    pub hash: String,
    /// The disturbances its `events.csv` logged, as a schedule.
    pub events: Vec<ScheduledDisturbance>,
    /// Its scenario with that schedule, injection off.
    pub scenario: Scenario,
}

/// `piezogait replay`: the replay, its verdict printed.
pub fn replay(a: &ReplayArgs) -> Result<()> {
    let original = read_original(&a.run_dir)?;
    let r = replay_run(&original, a.out.as_deref())?;
    sayln!(
        "replayed {} events: hash {} (identical to the original)",
        original.events.len(),
        r.trajectory_hash()
    );
    sayln!("results: {}", r.dir.join("summary.json").display());
    Ok(())
}

/// Runs the replay of `original` into `out` (default: a new run directory beside it);
/// fails, leaving nothing, unless the trajectory hash is the original's.
pub fn replay_run(original: &Original, out: Option<&Path>) -> Result<RunResult> {
    let out = match out {
        Some(o) => {
            let resolved = resolve(o);
            if resolved.starts_with(&original.dir) {
                bail!(
                    "--out {}: is the original run directory {} or inside it; allowed: a \
                     directory outside it (a replay never writes over the run it checks)",
                    o.display(),
                    original.dir.display()
                );
            }
            OutDir::Exactly(o.to_owned())
        }
        None => OutDir::NewRunIn {
            parent: original.dir.parent().unwrap_or(Path::new(".")).to_owned(),
            latest: false,
        },
    };
    let want = original.hash.clone();
    run_accepted(
        &original.scenario,
        &RunOptions {
            out,
            ..RunOptions::into_dir(PathBuf::new())
        },
        |s| {
            let got = s["trajectory_hash"].as_str().unwrap_or("");
            same_hash(got, &want, &original.dir.join("summary.json"))
        },
    )
}

/// Whether the replay's hash `got` is the original's `want` (read from `summary`): hex
/// digits compare without case (a summary edited to uppercase holds the same hash).
fn same_hash(got: &str, want: &str, summary: &Path) -> Result<()> {
    if got.eq_ignore_ascii_case(want) {
        return Ok(());
    }
    bail!(
        "replay hash {got} differs from the original {want} ({}); nothing was written",
        summary.display()
    )
}

/// Reads and checks everything the replay of run directory `dir` needs.
pub fn read_original(dir: &Path) -> Result<Original> {
    let meta = std::fs::metadata(dir)
        .with_context(|| format!("replay {}: not a run directory", dir.display()))?;
    if !meta.is_dir() {
        bail!("replay {}: not a run directory (a file)", dir.display());
    }
    let dir = std::fs::canonicalize(dir).with_context(|| format!("resolving {}", dir.display()))?;
    let summary = read_json(&dir.join("summary.json"))?;
    let hash = original_hash(&dir, &summary)?;
    let events = read_events(&dir)?;
    let scenario = Scenario {
        base_dir: original_base_dir(&summary),
        ..scenario_with(&dir.join("scenario.toml"), &events)?
    };
    Ok(Original {
        dir,
        hash,
        events,
        scenario,
    })
}

/// A JSON file of the run, parsed; errors name the path.
fn read_json(p: &Path) -> Result<serde_json::Value> {
    let text = read_text(p, MAX_RUN_FILE_BYTES)?;
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: not valid JSON ({e})", p.display()))
}

/// The run's `scenario.toml` with `events` as its schedule and injection off. Set in its
/// table, not through `--set`: the schedule of a long run (1500 disturbances: 80 kB) is
/// larger than a user's `--set` may be, and it is the run's own data.
fn scenario_with(path: &Path, events: &[ScheduledDisturbance]) -> Result<Scenario> {
    let shown = path.display().to_string();
    let text = read_text(path, MAX_RUN_FILE_BYTES)?;
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| anyhow!("{shown}: not valid TOML ({e})"))?;
    let schedule = toml::Value::try_from(events).context("writing the replayed schedule")?;
    fn section<'a>(t: &'a mut toml::Table, name: &str, shown: &str) -> Result<&'a mut toml::Table> {
        (t.entry(name).or_insert_with(|| toml::Table::new().into()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("{shown}: [{name}] is not a table"))
    }
    section(&mut table, "plant", &shown)?.insert("disturbances".into(), schedule);
    // A replay reproduces the log; nothing may be injected into it.
    section(&mut table, "run", &shown)?.insert("allow_inject".into(), false.into());
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let text = toml::to_string(&table).context("writing the replayed scenario")?;
    Ok(Scenario::from_str(
        &text,
        &shown,
        &stem.unwrap_or_default(),
        &[],
    )?)
}

/// Where the original run's relative paths (an external controller's command) started
/// from: its `summary.json`'s `scenario_dir`, not the run directory the replay reads the
/// scenario from. A run that did not record it (before issue 25): the working directory.
fn original_base_dir(summary: &serde_json::Value) -> Option<PathBuf> {
    summary["scenario_dir"].as_str().map(PathBuf::from)
}

fn original_hash(dir: &Path, s: &serde_json::Value) -> Result<String> {
    let p = dir.join("summary.json");
    let h = s["trajectory_hash"].as_str().unwrap_or("");
    if h.len() != 32 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
        bail!(
            "{}: has no trajectory_hash (32 hex digits); not the summary of a finished run",
            p.display()
        );
    }
    Ok(h.to_owned())
}

/// The event log as a schedule: no log means no event only if `plant.json` says none was
/// applied, and a log must hold exactly as many rows as were applied.
fn read_events(dir: &Path) -> Result<Vec<ScheduledDisturbance>> {
    let log = dir.join("events.csv");
    let plant = dir.join("plant.json");
    let applied = read_json(&plant)?["disturbances"].as_array().map(Vec::len);
    let mut events = Vec::new();
    if input::exists(&log) {
        let text = read_text(&log, MAX_RUN_FILE_BYTES)?;
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        // Logs of earlier versions too: one `value` column, before `time_s`, before terrain
        // patches (`csv::Layout`).
        if csv::Layout::of_header(header).is_none() {
            bail!(
                "{} line 1: {header:?} is not the events.csv header ({})",
                log.display(),
                csv::HEADER
            );
        }
        for (i, line) in lines.enumerate() {
            let (t_ns, what) = csv::parse_row(line)
                .map_err(|e| anyhow!("{} line {}: {e}", log.display(), i + 2))?;
            events.push(ScheduledDisturbance {
                t_s: t_ns as f64 * 1e-9,
                what,
            });
        }
    }
    if let Some(n) = applied
        && n != events.len()
    {
        let found = if input::exists(&log) {
            format!("has {} rows", events.len())
        } else {
            "is missing".to_owned()
        };
        bail!(
            "{} {found}, but the run applied {n} disturbances ({}): the log is not this run's",
            log.display(),
            plant.display()
        );
    }
    Ok(events)
}

/// `p` made absolute with its existing part resolved (symlinks, `..`), so two spellings of
/// one directory compare equal.
fn resolve(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_owned());
    let mut existing = abs.as_path();
    let mut rest = Vec::new();
    while std::fs::canonicalize(existing).is_err() {
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return abs,
        }
    }
    let mut out = std::fs::canonicalize(existing).unwrap_or_else(|_| existing.to_owned());
    out.extend(rest.iter().rev());
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant_proc::disturbance::Disturbance;
    use plant_proc::disturbance::kinds::friction::Friction;

    /// A finished run's directory as replay reads it: `scenario` as its `scenario.toml`,
    /// `events` logged and applied, `summary_extra` added to its `summary.json`.
    fn run_dir(
        name: &str,
        scenario: &str,
        events: &[(u64, Disturbance)],
        summary_extra: serde_json::Value,
    ) -> PathBuf {
        let dir = crate::staging::scratch_dir(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("scenario.toml"), scenario).unwrap();
        let mut log = format!("{}\n", csv::HEADER).into_bytes();
        for (t, d) in events {
            csv::write_row(&mut log, *t, d).unwrap();
        }
        std::fs::write(dir.join("events.csv"), log).unwrap();
        let applied: Vec<(f64, &str)> = events.iter().map(|(t, d)| (*t as f64, d.kind())).collect();
        let plant = serde_json::json!({ "disturbances": applied });
        std::fs::write(dir.join("plant.json"), plant.to_string()).unwrap();
        let mut summary =
            serde_json::json!({ "trajectory_hash": "0123456789abcdef0123456789abcdef" });
        if let (Some(s), Some(extra)) = (summary.as_object_mut(), summary_extra.as_object()) {
            s.extend(extra.clone());
        }
        std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
        dir
    }

    fn shipped(name: &str) -> &'static str {
        crate::run::scenario::shipped::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap()
            .1
    }

    /// Issue 25: an uppercase hash in the original's summary is the same hash.
    #[test]
    fn hashes_compare_without_case() {
        let p = Path::new("run/summary.json");
        let lower = "0123456789abcdef0123456789abcdef";
        assert!(same_hash(lower, &lower.to_ascii_uppercase(), p).is_ok());
        assert!(same_hash(lower, lower, p).is_ok());
        let e = same_hash(lower, "0123456789abcdef0123456789abcdee", p).unwrap_err();
        assert!(e.to_string().contains("differs from the original"), "{e}");
    }

    /// Issue 25: 1500 scheduled disturbances (an 80 kB schedule) are the run's own data, not
    /// a user's `--set` (whose 64 KiB bound refused them).
    #[test]
    fn a_long_schedule_replays_without_the_user_set_limit() {
        let events: Vec<(u64, Disturbance)> = (0..1500u64)
            .map(|k| {
                (
                    1_000_000 * (k + 1),
                    Disturbance::Friction(Friction {
                        value: 0.3 + (k % 7) as f64 * 0.01,
                    }),
                )
            })
            .collect();
        let dir = run_dir(
            "replay-long",
            shipped("hexapod-disturbances"),
            &events,
            serde_json::json!({}),
        );
        let o = read_original(&dir).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(o.events.len(), 1500);
        let d = &o.scenario.plant.disturbances;
        assert_eq!(d.len(), 1500);
        let last = ((d[1499].t_s * 1e9).round() as u64, d[1499].what);
        assert_eq!(last, events[1499]);
        assert!(!o.scenario.run.allow_inject);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Issue 25: a relative external command resolves against the directory the original
    /// run resolved it against (`summary.json`'s `scenario_dir`), not the run directory.
    #[test]
    fn a_relative_external_command_resolves_as_in_the_original_run() {
        let text = shipped("external-rust-mems").replace(
            "[\"piezogait-example-bang-bang\"]",
            "[\"./bin/my-controller\"]",
        );
        let dir = run_dir(
            "replay-relative",
            &text,
            &[],
            serde_json::json!({ "scenario_dir": "/home/me/experiments" }),
        );
        let o = read_original(&dir).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(
            o.scenario.base_dir.as_deref(),
            Some(Path::new("/home/me/experiments"))
        );
        // The summary of the replay records the same directory again.
        let recorded = crate::run::output::summary::scenario_dir(&o.scenario);
        assert_eq!(recorded.as_deref(), Some("/home/me/experiments"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A run directory of every earlier layout (one `value` column; before `time_s`, issue
    /// 17; before terrain patches) replays the same schedule as one written now.
    #[test]
    fn old_and_new_event_logs_read_the_same() {
        let dir = std::env::temp_dir().join(format!("replay-logs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("plant.json"), r#"{"disturbances": [1, 2, 3]}"#).unwrap();
        let logs = [
            (
                csv::Layout::WithValue,
                "2.000000001,2000000001,friction,0.3,0,0,0,0,0,1,1,0,0,0,0\n\
                 2.500000000,2500000000,payload,0.00002,0,0,0,0,0,1,1,0,0,0,0\n\
                 3.000000000,3000000000,joint,0,0,0,0,2,1,0.9,0.95,0,0,0,0\n",
            ),
            (
                csv::Layout::BeforeTimeS,
                "2000000001,friction,0.3,0,0,0,0,0,1,1,0,0,0,0\n\
                 2500000000,payload,0.00002,0,0,0,0,0,1,1,0,0,0,0\n\
                 3000000000,joint,0,0,0,0,2,1,0.9,0.95,0,0,0,0\n",
            ),
            (
                csv::Layout::BeforeTerrainPatches,
                "2000000001,friction,0.3,0,0,0,0,0,1,1\n\
                 2500000000,payload,0.00002,0,0,0,0,0,1,1\n\
                 3000000000,joint,0,0,0,0,2,1,0.9,0.95\n",
            ),
        ];
        let mut first = None;
        for (layout, rows) in logs {
            let old = format!("{}\n{rows}", layout.header());
            std::fs::write(dir.join("events.csv"), old).unwrap();
            let from_old = read_events(&dir).unwrap();
            let mut new = format!("{}\n", csv::HEADER).into_bytes();
            for e in &from_old {
                let t_ns = (e.t_s * 1e9).round() as u64;
                csv::write_row(&mut new, t_ns, &e.what).unwrap();
            }
            let new = String::from_utf8(new).unwrap();
            assert!(
                new.contains("\n2.000000001,2000000001,friction,0.3,0,"),
                "{new}"
            );
            assert!(
                new.contains("\n2.500000000,2500000000,payload,0,0.00002,"),
                "{new}"
            );
            std::fs::write(dir.join("events.csv"), new).unwrap();
            let from_new = read_events(&dir).unwrap();
            assert_eq!(from_old.len(), 3, "{layout:?}");
            for (a, b) in from_old.iter().zip(&from_new) {
                assert_eq!((a.t_s.to_bits(), &a.what), (b.t_s.to_bits(), &b.what));
            }
            let what: Vec<_> = from_new.iter().map(|e| e.what).collect();
            assert_eq!(
                first.get_or_insert_with(|| what.clone()),
                &what,
                "{layout:?}"
            );
        }
        std::fs::write(dir.join("events.csv"), "t_ns,kind,mu\n").unwrap();
        let e = read_events(&dir).unwrap_err().to_string();
        assert!(e.contains("is not the events.csv header"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
