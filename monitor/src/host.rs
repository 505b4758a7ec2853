//! What the monitor process is started with, and what it writes.

use std::io::Write;
use std::path::Path;

use ipc_types::run::RunParams;
use serde::{Deserialize, Serialize};

use crate::config::PowerConfig;
use crate::ledger::PowerRow;
use crate::shell::MonitorOutcome;
use ipc_types::record::{CsvFile, WriteError};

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
    pub statuses: u64,
    /// The monitor process's peak resident memory, KiB.
    #[serde(default)]
    pub peak_rss_kib: Option<u64>,
}

pub fn summarize(o: &MonitorOutcome) -> MonitorSummary {
    MonitorSummary {
        power: o.report.clone(),
        received: o.received.clone(),
        lost_messages: o.lost_messages,
        plant_trajectory_hash: ipc_types::hash::hex(o.end.hash_lo, o.end.hash_hi),
        statuses: o.statuses,
        peak_rss_kib: ipc_types::run::peak_rss_kib(),
    }
}

/// Writes `monitor.json`.
pub fn write_summary(dir: &Path, o: &MonitorOutcome) -> Result<(), WriteError> {
    let path = dir.join("monitor.json");
    let json = serde_json::to_vec_pretty(&summarize(o)).map_err(std::io::Error::other);
    json.and_then(|j| std::fs::write(&path, j))
        .map_err(|cause| WriteError { path, cause })
}

/// `power.csv`, written as the rows are made: energy per leg and component at each iteration
/// end.
pub struct PowerCsv(CsvFile);

impl PowerCsv {
    pub fn create(dir: &Path) -> Result<Self, WriteError> {
        let header = "time_s,leg,component,energy_j,avg_power_w";
        CsvFile::create(dir.join("power.csv"), header).map(PowerCsv)
    }

    pub fn rows(&mut self, rows: &[PowerRow]) -> Result<(), WriteError> {
        self.0.row(|f| {
            for r in rows {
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
            Ok(())
        })
    }

    pub fn finish(mut self) -> Result<(), WriteError> {
        self.0.finish()
    }
}
