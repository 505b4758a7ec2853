//! The plant process: wires iceoryx2 to [`plant_proc::barrier::Lockstep`]. Started by
//! `piezogait run`; not meant to be run by hand.
//!
//! Usage: `piezogait-plant --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use iceoryx2::prelude::ipc;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use ipc_types::{Command, EndOfRun, Observation, PowerBatch};
use plant_proc::barrier::PlantPorts;
use plant_proc::host::{PlantHost, build_lockstep, summarize, write_truth};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("piezogait-plant: {e:#}");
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
    let host: PlantHost = serde_json::from_str(
        &std::fs::read_to_string(&host_path).with_context(|| format!("reading {host_path:?}"))?,
    )?;
    let run = &host.run;
    iox::quiet_logs();
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let lockstep = build_lockstep(&host.plant, run)?;
    let node = iox::create_node::<ipc::Service>("piezogait-plant")?;
    let timeout = run.timeout();

    let mut obs = Vec::new();
    let mut cmd = Vec::new();
    for leg in 0..run.legs {
        obs.push(iox::out_stream::<_, Observation>(
            &node,
            &names.observations(leg),
            StreamShape::LOCKSTEP,
        )?);
        cmd.push(iox::in_stream::<_, Command>(
            &node,
            &names.commands(leg),
            StreamShape::LOCKSTEP,
        )?);
    }
    let power = iox::out_stream::<_, PowerBatch>(&node, &names.power(), StreamShape::BULK)?;
    let end = iox::out_stream::<_, EndOfRun>(&node, &names.end_of_run(), StreamShape::LOCKSTEP)?;
    let mut bells = Vec::new();
    let mut keep_events = Vec::new();
    for p in 0..run.controller_procs() {
        let (f, b) = iox::bell(&node, &names.controller_wake(p))?;
        keep_events.push(f);
        bells.push(b);
    }
    let inject_f =
        iox::open_stream::<_, ipc_types::Inject>(&node, &names.inject(), StreamShape::INJECT)?;
    let inject = iox::IoxReceiver::new(&inject_f, &names.inject())?;
    let (ack_f, inject_ack) = iox::bell(&node, &names.inject_ack())?;
    let (reject_f, inject_reject) = iox::bell(&node, &names.inject_reject())?;
    let (f1, doorbell) = iox::doorbell(&node, &names.plant_wake())?;
    let (f2, monitor_bell) = iox::bell(&node, &names.monitor_wake())?;
    let (f3, mut monitor_done) = iox::doorbell(&node, &names.monitor_done())?;

    // History is 0: wait until every peer is connected before the first message.
    for (leg, (o, c)) in obs.iter().zip(cmd.iter_mut()).enumerate() {
        iox::wait_for_subscribers(&o.factory, &names.observations(leg), 1, timeout)?;
        iox::wait_for_publishers(&c.factory, &names.commands(leg), 1, timeout)?;
        c.stream.connect()?;
    }
    iox::wait_for_subscribers(&power.factory, &names.power(), 1, timeout)?;
    iox::wait_for_subscribers(&end.factory, &names.end_of_run(), 1, timeout)?;
    // Each controller and the monitor create their plant bell last, once their receivers
    // are connected: when all are there, all are serving.
    iox::wait_for_notifiers(
        &f1,
        &names.plant_wake(),
        run.controller_procs() + 1,
        timeout,
    )?;

    let (obs_f, obs_s): (Vec<_>, Vec<_>) = obs.into_iter().map(|o| (o.factory, o.stream)).unzip();
    let (cmd_f, cmd_s): (Vec<_>, Vec<_>) = cmd.into_iter().map(|c| (c.factory, c.stream)).unzip();
    let mut ports = PlantPorts {
        observations: obs_s,
        commands: cmd_s,
        controller_bells: bells,
        leg_host: run.leg_host.clone(),
        doorbell,
        power: power.stream,
        end: end.stream,
        monitor_bell,
        inject: Some(Box::new(inject)),
        inject_ack: Some(inject_ack),
        inject_reject: Some(inject_reject),
    };
    let report = lockstep.run(&mut ports)?;
    iox::await_monitor(monitor_done.as_mut(), timeout)?;
    let summary = summarize(&report, run.legs);
    write_truth(&out, &report.truth).context("writing the plant's CSVs")?;
    std::fs::write(out.join("plant.json"), serde_json::to_vec_pretty(&summary)?)?;
    drop((
        obs_f,
        cmd_f,
        power.factory,
        end.factory,
        keep_events,
        f1,
        f2,
        f3,
        inject_f,
        ack_f,
        reject_f,
    ));
    Ok(())
}
