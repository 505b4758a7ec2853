//! What the monitor process is started with, and what it writes.

use std::io::Write;
use std::path::Path;

use ipc_types::run::RunParams;
use serde::{Deserialize, Serialize};

use crate::config::PowerConfig;
use crate::shell::MonitorOutcome;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MonitorHost {
    pub power: PowerConfig,
    pub run: RunParams,
}

/// The monitor's part of the run's results (`monitor.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MonitorSummary {
    pub power: crate::ledger::PowerReport,
    pub received: std::collections::BTreeMap<String, u64>,
    pub lost_messages: u64,
    /// The trajectory hash the plant announced at the end (hex).
    pub plant_trajectory_hash: String,
    pub statuses: usize,
}

pub fn summarize(o: &MonitorOutcome) -> MonitorSummary {
    MonitorSummary {
        power: o.report.clone(),
        received: o.received.clone(),
        lost_messages: o.lost_messages,
        plant_trajectory_hash: ipc_types::hash::hex(o.end.hash_lo, o.end.hash_hi),
        statuses: o.statuses.len(),
    }
}

/// Writes `monitor.json` and `power.csv`.
pub fn write_outcome(dir: &Path, o: &MonitorOutcome) -> std::io::Result<()> {
    let json = serde_json::to_vec_pretty(&summarize(o)).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("monitor.json"), json)?;
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("power.csv"))?);
    writeln!(f, "time_s,leg,component,energy_j,avg_power_w")?;
    for r in &o.rows {
        writeln!(
            f,
            "{:.9},{},{},{:.12e},{:.12e}",
            r.time_s,
            r.leg,
            r.component.as_str(),
            r.energy_j,
            r.avg_power_w
        )?;
    }
    f.flush()
}

/// Runs the monitor side of a run as both the process and `--in-process` do: always sleeping
/// between batches (it is off the lockstep's critical path), with a timeout longer than the
/// plant's so a hung controller is reported by the plant (which knows the leg) rather than by
/// the monitor, and with the live view written to `dir/live.json`.
pub fn run_monitor(
    ledger: crate::ledger::Ledger,
    ports: &mut crate::shell::MonitorPorts,
    run_timeout: std::time::Duration,
    dir: &Path,
) -> Result<MonitorOutcome, crate::shell::MonitorError> {
    let timeout = run_timeout * 2 + std::time::Duration::from_secs(1);
    let mut live = LiveFile::new(dir);
    let mut view = |l: &crate::ledger::Ledger, t: f64| live.update(l, t);
    crate::shell::monitor(
        ledger,
        ports,
        ipc_types::transport::WaitMode::Blocking,
        timeout,
        Some(&mut view),
    )
}

/// The live view the launcher draws: written atomically to `live.json` at most every
/// `every` of wall time (display only; never part of a result).
pub struct LiveFile {
    path: std::path::PathBuf,
    every: std::time::Duration,
    last: Option<std::time::Instant>,
}

impl LiveFile {
    pub fn new(dir: &Path) -> Self {
        LiveFile {
            path: dir.join("live.json"),
            every: std::time::Duration::from_millis(200),
            last: None,
        }
    }

    pub fn update(&mut self, ledger: &crate::ledger::Ledger, sim_time_s: f64) {
        if self.last.is_some_and(|t| t.elapsed() < self.every) {
            return;
        }
        self.last = Some(std::time::Instant::now());
        let rows = ledger.snapshot(sim_time_s);
        let legs: Vec<serde_json::Value> = rows
            .chunks(4)
            .map(|c| {
                let mut m = serde_json::Map::new();
                m.insert("leg".into(), c[0].leg.into());
                for r in c {
                    m.insert(
                        format!("{}_uw", r.component.as_str()),
                        (r.avg_power_w * 1e6).into(),
                    );
                }
                serde_json::Value::Object(m)
            })
            .collect();
        let v = serde_json::json!({ "sim_time_s": sim_time_s, "legs": legs });
        let tmp = self.path.with_extension("json.tmp");
        if std::fs::write(&tmp, v.to_string()).is_ok() {
            let _ = std::fs::rename(&tmp, &self.path);
        }
    }
}
