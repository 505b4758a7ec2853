//! The monitor role: the energy ledger over the Chapter 2 power models of the `models` crate,
//! fed by the plant's power truth, and the proof that every message arrived. [`serve`] is the
//! whole role over already-built ports; the binary in `src/bin/` only creates the iceoryx2
//! ports for it, and `piezogait --in-process` the crossbeam ones.
//!
//! - [`config`]: the `[monitor]` section of a scenario ([`config::PowerConfig`]) and its
//!   validation.
//! - [`ledger`]: the energy ledger per leg, joint and component, and the `power` report.
//! - [`shell`]: drains the power and status streams into the ledger and counts what arrived
//!   ([`shell::run`]).
//! - [`host`]: what the monitor process is started with ([`host::MonitorHost`]) and what it
//!   writes (`monitor.json`, `power.csv`).
//! - [`live`]: the live view (`live.json`) the launcher draws.

pub mod config;
pub mod host;
pub mod ledger;
pub mod live;
pub mod shell;

use std::path::Path;

use ipc_types::record::WriteError;

use host::{MonitorHost, MonitorSummary};
use ipc_types::transport::WaitMode;
use ledger::Ledger;
use shell::{MonitorError, MonitorPorts};

/// Why [`serve`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Monitor(#[from] MonitorError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The monitor role over already-built `ports` (transport-agnostic): charges the run's power
/// truth to a [`Ledger`] with the live view in `out_dir/live.json`, writing `power.csv` into
/// `out_dir` as it goes, rings `ports.done` once everything is read, and writes `monitor.json`.
///
/// The monitor always sleeps between batches (it is off the lockstep's critical path), with a
/// timeout longer than the plant's, so a hung controller is reported by the plant (which
/// knows the leg) rather than by the monitor.
pub fn serve(
    host: &MonitorHost,
    ports: &mut MonitorPorts,
    out_dir: &Path,
) -> Result<MonitorSummary, ServeError> {
    let run = &host.run;
    let ledger = Ledger::new(host.power, run.legs, run.joints_per_leg);
    let timeout = run.follower_timeout();
    let mut live = live::LiveFile::new(out_dir);
    let mut view = |l: &Ledger, t: f64| live.update(l, t);
    let mut csv = host::PowerCsv::create(out_dir)?;
    let mut rows = |r: &[ledger::PowerRow]| csv.rows(r);
    let wait = WaitMode::Blocking;
    let outcome = shell::run(ledger, ports, wait, timeout, Some(&mut view), &mut rows)?;
    csv.finish()?;
    host::write_summary(out_dir, &outcome)?;
    Ok(host::summarize(&outcome))
}
