//! A controller process: hosts the joint controllers of one or more legs and wires iceoryx2
//! to [`controller_proc::shell::serve`]. Started by `piezogait run`.
//!
//! Usage: `piezogait-controller --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use controller_proc::host::{ControllerHost, build_leg, write_outcomes};
use controller_proc::shell::{HostPorts, HostedLeg, Jitter, serve};
use iceoryx2::prelude::ipc;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use ipc_types::{Command, ControllerStatus, Observation};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("piezogait-controller: {e:#}");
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
    let host: ControllerHost = serde_json::from_str(
        &std::fs::read_to_string(&host_path).with_context(|| format!("reading {host_path:?}"))?,
    )?;
    let run = &host.run;
    let p = host.proc_index;
    iox::quiet_logs();
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let node = iox::create_node::<ipc::Service>(&format!("piezogait-controller-{p}"))?;
    let timeout = run.timeout();

    let mut legs = Vec::new();
    let mut keep = Vec::new();
    for leg in run.legs_of(p) {
        let o = iox::in_stream::<_, Observation>(
            &node,
            &names.observations(leg),
            StreamShape::LOCKSTEP,
        )?;
        let c = iox::out_stream::<_, Command>(&node, &names.commands(leg), StreamShape::LOCKSTEP)?;
        legs.push(HostedLeg {
            leg,
            joints: build_leg(&host, leg)?,
            observations: o.stream,
            commands: c.stream,
        });
        keep.push((leg, o.factory, c.factory));
    }
    let status =
        iox::out_stream::<_, ControllerStatus>(&node, &names.status(p), StreamShape::BULK)?;
    let (f1, doorbell) = iox::doorbell(&node, &names.controller_wake(p))?;
    let (f3, monitor_bell) = iox::bell(&node, &names.monitor_wake())?;
    let (f4, mut monitor_done) = iox::doorbell(&node, &names.monitor_done())?;
    for ((leg, o, c), hosted) in keep.iter().zip(legs.iter_mut()) {
        iox::wait_for_publishers(o, &names.observations(*leg), 1, timeout)?;
        hosted.observations.connect()?;
        iox::wait_for_subscribers(c, &names.commands(*leg), 1, timeout)?;
    }
    iox::wait_for_subscribers(&status.factory, &names.status(p), 1, timeout)?;
    // Created last: the plant starts the lockstep once every controller's bell exists.
    let (f2, plant_bell) = iox::bell(&node, &names.plant_wake())?;
    let mut ports = HostPorts {
        doorbell,
        plant_bell,
        status: status.stream,
        monitor_bell,
    };
    let jitter = (run.jitter_us > 0).then(|| Jitter::new(Duration::from_micros(run.jitter_us)));
    let outcomes = serve(legs, &mut ports, run.wait, timeout, jitter)?;
    iox::await_monitor(monitor_done.as_mut(), timeout)?;
    write_outcomes(&out, p, &outcomes).context("writing the controller's results")?;
    drop((keep, status.factory, f1, f2, f3, f4));
    Ok(())
}
