//! The power monitor process: creates its iceoryx2 ports, waits for its peers and runs
//! [`monitor::serve`] over them. Started by `piezogait run`.
//!
//! Usage: `piezogait-monitor --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use iceoryx2::prelude::ipc;
use ipc_types::run::role_main;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use ipc_types::{ControllerStatus, EndOfRun, PowerBatch};
use monitor::host::MonitorHost;
use monitor::shell::MonitorPorts;

fn main() -> ExitCode {
    role_main("piezogait-monitor", serve)
}

fn serve(host: MonitorHost, out: PathBuf) -> Result<()> {
    let run = &host.run;
    iox::quiet_logs();
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let node = iox::create_node::<ipc::Service>("piezogait-monitor")?;
    let timeout = run.timeout();
    let mut power = iox::in_stream::<_, PowerBatch>(&node, &names.power(), StreamShape::BULK)?;
    let mut end = iox::in_stream::<_, EndOfRun>(&node, &names.end_of_run(), StreamShape::LOCKSTEP)?;
    let (mut statuses, mut factories) = (Vec::new(), Vec::new());
    for p in 0..run.controller_procs() {
        let s = iox::in_stream::<_, ControllerStatus>(&node, &names.status(p), StreamShape::BULK)?;
        factories.push(s.factory);
        statuses.push(s.stream);
    }
    let (f1, doorbell) = iox::doorbell(&node, &names.monitor_wake())?;
    let (f2, done) = iox::bell(&node, &names.monitor_done())?;
    // Connect every receiver once its sender exists, so a full buffer makes the sender wait.
    iox::wait_for_publishers(&power.factory, &names.power(), 1, timeout)?;
    power.stream.connect()?;
    iox::wait_for_publishers(&end.factory, &names.end_of_run(), 1, timeout)?;
    end.stream.connect()?;
    for (p, (f, s)) in factories.iter().zip(statuses.iter_mut()).enumerate() {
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
        done,
    };
    monitor::serve(&host, &mut ports, &out)?;
    drop(ports);
    drop((power.factory, end.factory, factories, f1, f2, f3));
    Ok(())
}
