//! A controller process over iceoryx2: creates the ports of the legs it hosts in the order
//! its peers expect, waits for them, and runs the role over those ports. Shared by the
//! built-in binary (`piezogait-controller`) and by external controllers
//! ([`crate::external::serve`]), so both speak exactly one protocol.
//!
//! The readiness handshake, in order (the plant starts the lockstep once every controller
//! process's `plant/wake` notifier exists, so it is created last):
//! 1. per hosted leg: subscriber on `leg/<i>/obs`, publisher on `leg/<i>/cmd`;
//! 2. publisher on `ctl/<p>/status`; listener on `ctl/<p>/wake`; notifier on `monitor/wake`;
//!    listener on `monitor/done`;
//! 3. wait for each leg's plant publisher and subscriber, then the monitor's status subscriber;
//! 4. notifier on `plant/wake`.

use std::path::Path;

use anyhow::Result;
use iceoryx2::prelude::ipc;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use ipc_types::{Command, ControllerStatus, Observation};

use crate::LegBuilder;
use crate::host::ControllerHost;
use crate::shell::{HostPorts, LegPorts};

/// Runs controller process `host.proc_index` of its run, building each hosted leg's joint
/// controllers with `build`, writing into `out`.
pub fn serve_process(host: &ControllerHost, out: &Path, build: LegBuilder) -> Result<()> {
    let run = &host.run;
    let p = host.proc_index;
    iox::quiet_logs();
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let node = iox::create_node::<ipc::Service>(&format!("piezogait-controller-{p}"))?;
    let timeout = run.timeout();

    let (mut legs, mut factories) = (Vec::new(), Vec::new());
    // A reader that stops reading fails our send after the run's timeout, naming it.
    let lockstep = StreamShape::LOCKSTEP.with_stall(timeout);
    for leg in run.legs_of(p) {
        let o = iox::in_stream::<_, Observation>(&node, &names.observations(leg), lockstep)?;
        let c = iox::out_stream::<_, Command>(&node, &names.commands(leg), lockstep)?;
        legs.push(LegPorts {
            leg,
            observations: o.stream,
            commands: c.stream,
        });
        factories.push((o.factory, c.factory));
    }
    let bulk = StreamShape::BULK.with_stall(timeout);
    let status = iox::out_stream::<_, ControllerStatus>(&node, &names.status(p), bulk)?;
    let (f1, doorbell) = iox::doorbell(&node, &names.controller_wake(p))?;
    let (f3, monitor_bell) = iox::bell(&node, &names.monitor_wake())?;
    let (f4, mut monitor_done) = iox::doorbell(&node, &names.monitor_done())?;
    for ((o, c), hosted) in factories.iter().zip(legs.iter_mut()) {
        iox::wait_for_publishers(o, &names.observations(hosted.leg), 1, timeout)?;
        hosted.observations.connect()?;
        iox::wait_for_subscribers(c, &names.commands(hosted.leg), 1, timeout)?;
    }
    iox::wait_for_subscribers(&status.factory, &names.status(p), 1, timeout)?;
    // Created last: the plant starts the lockstep once every controller's bell exists.
    let (f2, plant_bell) = iox::bell(&node, &names.plant_wake())?;
    let mut ports = HostPorts {
        legs,
        doorbell,
        plant_bell,
        status: status.stream,
        monitor_bell,
    };
    crate::serve_with(host, &mut ports, out, build)?;
    // Our unread statuses live in our shared memory: stay until the monitor has read them.
    iox::await_monitor(monitor_done.as_mut(), timeout)?;
    drop(ports);
    drop((factories, status.factory, f1, f2, f3, f4));
    Ok(())
}
