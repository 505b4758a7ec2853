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
