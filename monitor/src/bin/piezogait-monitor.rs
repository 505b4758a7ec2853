//! The power monitor process: wires iceoryx2 to [`monitor::shell::monitor`]. Started by
//! `piezogait run`.
//!
//! Usage: `piezogait-monitor --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use iceoryx2::prelude::ipc;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use ipc_types::{ControllerStatus, EndOfRun, PowerBatch};
use monitor::host::{MonitorHost, run_monitor, write_outcome};
use monitor::ledger::Ledger;
use monitor::shell::MonitorPorts;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("piezogait-monitor: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn arg(args: &[String], flag: &str) -> Result<PathBuf> {
    args.windows(2)
        .find(|w| w[0] == flag)
        .map(|w| PathBuf::from(&w[1]))
        .with_context(|| format!("missing {flag}"))
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let host_path = arg(&args, "--host")?;
    let out = arg(&args, "--out")?;
    let host: MonitorHost = serde_json::from_str(
        &std::fs::read_to_string(&host_path).with_context(|| format!("reading {host_path:?}"))?,
    )?;
    let run = &host.run;
    iox::quiet_logs();
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let node = iox::create_node::<ipc::Service>("piezogait-monitor")?;
    let timeout = run.timeout();
    let mut power = iox::in_stream::<_, PowerBatch>(&node, &names.power(), StreamShape::BULK)?;
    let mut end = iox::in_stream::<_, EndOfRun>(&node, &names.end_of_run(), StreamShape::LOCKSTEP)?;
    let mut statuses = Vec::new();
    let mut keep = Vec::new();
    for p in 0..run.controller_procs() {
        let s = iox::in_stream::<_, ControllerStatus>(&node, &names.status(p), StreamShape::BULK)?;
        keep.push(s.factory);
        statuses.push(s.stream);
    }
    let (f1, doorbell) = iox::doorbell(&node, &names.monitor_wake())?;
    let (f2, mut done) = iox::bell(&node, &names.monitor_done())?;
    // Connect every receiver once its sender exists, so a full buffer makes the sender wait.
    iox::wait_for_publishers(&power.factory, &names.power(), 1, timeout)?;
    power.stream.connect()?;
    iox::wait_for_publishers(&end.factory, &names.end_of_run(), 1, timeout)?;
    end.stream.connect()?;
    for (p, (f, s)) in keep.iter().zip(statuses.iter_mut()).enumerate() {
        iox::wait_for_publishers(f, &names.status(p), 1, timeout)?;
        s.connect()?;
    }
    // Created last: the plant starts once this bell (and every controller's) exists.
    let (f3, _plant_bell) = iox::bell(&node, &names.plant_wake())?;
    let mut ports = MonitorPorts {
        power: power.stream,
        end: end.stream,
        statuses,
        doorbell,
    };
    let ledger = Ledger::new(host.power, run.legs, run.joints_per_leg);
    let outcome = run_monitor(ledger, &mut ports, run.timeout(), &out)?;
    // Everything is read: the publishers may go (their unread samples would go with them).
    done.ring().map_err(anyhow::Error::msg)?;
    write_outcome(&out, &outcome).context("writing the monitor's results")?;
    drop((power.factory, end.factory, keep, f1, f2, f3));
    Ok(())
}
