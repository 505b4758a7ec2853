//! `--in-process`: the same plant, controller and monitor logic as threads of this process,
//! joined by crossbeam channels carrying the same messages through the same lockstep. It must
//! give the same trajectory hash as the multi-process run.
//!
//! Channel ends are created here and moved into the threads, which wrap them in the same
//! streams the processes use (iceoryx2 ports are not `Send`, so the stream types are not).

use std::path::Path;
use std::thread;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use controller_proc::host::{build_leg, write_outcomes};
use controller_proc::shell::{HostPorts, HostedLeg, Jitter, serve};
use ipc_types::services::RunServices;
use ipc_types::transport::channel::{
    self, ChannelBell, ChannelDoorbell, ChannelReceiver, ChannelSender,
};
use ipc_types::transport::{Bell, InStream, OutStream};
use ipc_types::{Command, ControllerStatus, EndOfRun, Observation, PowerBatch};
use monitor::host::write_outcome;
use monitor::ledger::Ledger;
use monitor::shell::MonitorPorts;
use plant_proc::ports::PlantPorts;

use crate::launch::Hosts;
use crate::summary::ProcessInfo;

const LOCKSTEP: usize = 16;
const BULK: usize = 512;

fn bell(b: &ChannelBell) -> Box<dyn Bell> {
    Box::new(b.clone())
}

type LegEnds = (ChannelReceiver<Observation>, ChannelSender<Command>);

pub fn run(h: &Hosts, dir: &Path) -> Result<Vec<ProcessInfo>> {
    let run = &h.run;
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let procs = run.controller_procs();
    let (timeout, wait, pid) = (run.timeout(), run.wait, std::process::id());

    let (plant_bell, plant_door) = channel::doorbell();
    let (mon_bell, mon_door) = channel::doorbell();
    let ctl: Vec<(ChannelBell, ChannelDoorbell)> =
        (0..procs).map(|_| channel::doorbell()).collect();

    let mut plant_obs = Vec::new();
    let mut plant_cmd = Vec::new();
    let mut leg_ends: Vec<Option<LegEnds>> = Vec::new();
    for _ in 0..run.legs {
        let (otx, orx) = channel::pair::<Observation>(LOCKSTEP);
        let (ctx, crx) = channel::pair::<Command>(LOCKSTEP);
        plant_obs.push(otx);
        plant_cmd.push(crx);
        leg_ends.push(Some((orx, ctx)));
    }
    let (ptx, prx) = channel::pair::<PowerBatch>(BULK);
    let (etx, erx) = channel::pair::<EndOfRun>(LOCKSTEP);
    let (status_tx, status_rx): (Vec<_>, Vec<_>) = (0..procs)
        .map(|_| channel::pair::<ControllerStatus>(BULK))
        .unzip();
    let ctl_bells: Vec<ChannelBell> = ctl.iter().map(|(b, _)| b.clone()).collect();

    let mut infos = vec![ProcessInfo {
        role: "monitor".into(),
        legs: vec![],
        pid,
    }];
    thread::scope(|scope| -> Result<Vec<ProcessInfo>> {
        let mut handles = Vec::new();
        let ledger = Ledger::new(h.monitor.power, run.legs, run.joints_per_leg);
        let names_m = names.clone();
        handles.push((
            "monitor".to_owned(),
            scope.spawn(move || -> Result<()> {
                let mut ports = MonitorPorts {
                    power: InStream::new(names_m.power(), Box::new(prx)),
                    end: InStream::new(names_m.end_of_run(), Box::new(erx)),
                    statuses: status_rx
                        .into_iter()
                        .enumerate()
                        .map(|(p, r)| InStream::new(names_m.status(p), Box::new(r)))
                        .collect(),
                    doorbell: Box::new(mon_door),
                };
                let o = monitor::host::run_monitor(ledger, &mut ports, timeout, dir)?;
                write_outcome(dir, &o)?;
                Ok(())
            }),
        ));

        for (p, ((_, door), stx)) in ctl.into_iter().zip(status_tx).enumerate() {
            let host = &h.controllers[p];
            let mut legs = Vec::new();
            for leg in run.legs_of(p) {
                let ends = leg_ends[leg].take().expect("each leg hosted once");
                legs.push((leg, build_leg(host, leg)?, ends));
            }
            infos.push(ProcessInfo {
                role: "controller".into(),
                legs: run.legs_of(p),
                pid,
            });
            let (pb, mb, names_c) = (plant_bell.clone(), mon_bell.clone(), names.clone());
            let jitter =
                (run.jitter_us > 0).then(|| Jitter::new(Duration::from_micros(run.jitter_us)));
            handles.push((
                format!("controller-{p}"),
                scope.spawn(move || -> Result<()> {
                    let hosted = legs
                        .into_iter()
                        .map(|(leg, joints, (orx, ctx))| HostedLeg {
                            leg,
                            joints,
                            observations: InStream::new(names_c.observations(leg), Box::new(orx)),
                            commands: OutStream::new(names_c.commands(leg), Box::new(ctx)),
                        })
                        .collect();
                    let mut ports = HostPorts {
                        doorbell: Box::new(door),
                        plant_bell: bell(&pb),
                        status: OutStream::new(names_c.status(p), Box::new(stx)),
                        monitor_bell: bell(&mb),
                    };
                    let outcomes = serve(hosted, &mut ports, wait, timeout, jitter)?;
                    write_outcomes(dir, p, &outcomes)?;
                    Ok(())
                }),
            ));
        }

        infos.push(ProcessInfo {
            role: "plant".into(),
            legs: (0..run.legs).collect(),
            pid,
        });
        let (leg_host, names_p) = (run.leg_host.clone(), names.clone());
        handles.push((
            "plant".to_owned(),
            scope.spawn(move || -> Result<()> {
                let mut ports = PlantPorts {
                    observations: plant_obs
                        .into_iter()
                        .enumerate()
                        .map(|(l, t)| OutStream::new(names_p.observations(l), Box::new(t)))
                        .collect(),
                    commands: plant_cmd
                        .into_iter()
                        .enumerate()
                        .map(|(l, r)| InStream::new(names_p.commands(l), Box::new(r)))
                        .collect(),
                    controller_bells: ctl_bells.iter().map(bell).collect(),
                    leg_host,
                    doorbell: Box::new(plant_door),
                    power: OutStream::new(names_p.power(), Box::new(ptx)),
                    end: OutStream::new(names_p.end_of_run(), Box::new(etx)),
                    monitor_bell: bell(&mon_bell),
                    // Runtime injection needs the iceoryx2 service of a multi-process run.
                    inject: None,
                };
                plant_proc::serve(&h.plant, &mut ports, dir)?;
                Ok(())
            }),
        ));
        // Joined in the order they finish, so the error reported is the cause (a failed
        // controller), not its peers' timeouts that follow it.
        let mut first_err = None;
        let mut pending = handles;
        while !pending.is_empty() {
            let Some(i) = pending.iter().position(|(_, h)| h.is_finished()) else {
                thread::sleep(Duration::from_millis(2));
                continue;
            };
            let (name, handle) = pending.swap_remove(i);
            let r = handle
                .join()
                .map_err(|_| anyhow!("{name} thread panicked"))
                .and_then(|r| r.with_context(|| format!("{name} failed")));
            if let Err(e) = r {
                first_err.get_or_insert(e);
            }
        }
        first_err.map_or(Ok(()), Err)?;
        Ok(infos)
    })
}
