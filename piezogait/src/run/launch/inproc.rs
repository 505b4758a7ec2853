//! `--in-process`: the same plant, controller and monitor roles as threads of this process,
//! joined by crossbeam channels carrying the same messages through the same lockstep. It must
//! give the same trajectory hash as the multi-process run.
//!
//! Each role runs its own `serve` (`plant_proc::serve`, `controller_proc::serve`,
//! `monitor::serve`), exactly as its binary does; only the ports differ. Channel ends are
//! created here and moved into the threads, which wrap them in the same streams the processes
//! use (iceoryx2 ports are not `Send`, so the stream types are not).

use std::path::Path;
use std::thread;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use controller_proc::shell::{HostPorts, LegPorts};
use ipc_types::services::RunServices;
use ipc_types::transport::channel::{
    self, ChannelBell, ChannelDoorbell, ChannelReceiver, ChannelSender,
};
use ipc_types::transport::{Bell, InStream, OutStream};
use ipc_types::{Command, ControllerStatus, EndOfRun, Observation, PowerBatch};
use monitor::shell::MonitorPorts;
use plant_proc::ports::PlantPorts;

use crate::run::launch::hosts::Hosts;
use crate::run::output::summary::ProcessInfo;

const LOCKSTEP: usize = 16;
const BULK: usize = 512;

fn bell(b: &ChannelBell) -> Box<dyn Bell> {
    Box::new(b.clone())
}

/// The plant's channel ends.
struct PlantEnds {
    observations: Vec<ChannelSender<Observation>>,
    commands: Vec<ChannelReceiver<Command>>,
    controller_bells: Vec<ChannelBell>,
    doorbell: ChannelDoorbell,
    power: ChannelSender<PowerBatch>,
    end: ChannelSender<EndOfRun>,
    monitor_bell: ChannelBell,
}

/// One controller host's channel ends.
struct ControllerEnds {
    legs: Vec<(usize, ChannelReceiver<Observation>, ChannelSender<Command>)>,
    doorbell: ChannelDoorbell,
    plant_bell: ChannelBell,
    status: ChannelSender<ControllerStatus>,
    monitor_bell: ChannelBell,
}

/// The monitor's channel ends.
struct MonitorEnds {
    power: ChannelReceiver<PowerBatch>,
    end: ChannelReceiver<EndOfRun>,
    statuses: Vec<ChannelReceiver<ControllerStatus>>,
    doorbell: ChannelDoorbell,
}

/// Every channel of a run, as each role's ends.
fn wire(h: &Hosts) -> (PlantEnds, Vec<ControllerEnds>, MonitorEnds) {
    let run = &h.run;
    let (plant_bell, plant_door) = channel::doorbell();
    let (monitor_bell, monitor_door) = channel::doorbell();
    let (power_tx, power_rx) = channel::pair::<PowerBatch>(BULK);
    let (end_tx, end_rx) = channel::pair::<EndOfRun>(LOCKSTEP);
    let mut plant = PlantEnds {
        observations: Vec::new(),
        commands: Vec::new(),
        controller_bells: Vec::new(),
        doorbell: plant_door,
        power: power_tx,
        end: end_tx,
        monitor_bell: monitor_bell.clone(),
    };
    let mut monitor = MonitorEnds {
        power: power_rx,
        end: end_rx,
        statuses: Vec::new(),
        doorbell: monitor_door,
    };
    // The plant's streams in leg order; each controller takes the other ends of its legs.
    let mut leg_ends = Vec::new();
    for _ in 0..run.legs {
        let (obs_tx, obs_rx) = channel::pair::<Observation>(LOCKSTEP);
        let (cmd_tx, cmd_rx) = channel::pair::<Command>(LOCKSTEP);
        plant.observations.push(obs_tx);
        plant.commands.push(cmd_rx);
        leg_ends.push(Some((obs_rx, cmd_tx)));
    }
    let mut controllers = Vec::new();
    for p in 0..run.controller_procs() {
        let (ctl_bell, ctl_door) = channel::doorbell();
        let (status_tx, status_rx) = channel::pair::<ControllerStatus>(BULK);
        plant.controller_bells.push(ctl_bell);
        monitor.statuses.push(status_rx);
        let mut c = ControllerEnds {
            legs: Vec::new(),
            doorbell: ctl_door,
            plant_bell: plant_bell.clone(),
            status: status_tx,
            monitor_bell: monitor_bell.clone(),
        };
        for leg in run.legs_of(p) {
            let (obs_rx, cmd_tx) = leg_ends[leg].take().expect("each leg hosted once");
            c.legs.push((leg, obs_rx, cmd_tx));
        }
        controllers.push(c);
    }
    (plant, controllers, monitor)
}

impl PlantEnds {
    fn ports(self, names: &RunServices, leg_host: Vec<usize>) -> PlantPorts {
        PlantPorts {
            observations: (self.observations.into_iter().enumerate())
                .map(|(l, t)| OutStream::new(names.observations(l), Box::new(t)))
                .collect(),
            commands: (self.commands.into_iter().enumerate())
                .map(|(l, r)| InStream::new(names.commands(l), Box::new(r)))
                .collect(),
            controller_bells: self.controller_bells.iter().map(bell).collect(),
            leg_host,
            doorbell: Box::new(self.doorbell),
            power: OutStream::new(names.power(), Box::new(self.power)),
            end: OutStream::new(names.end_of_run(), Box::new(self.end)),
            monitor_bell: bell(&self.monitor_bell),
            // Runtime injection needs the iceoryx2 service of a multi-process run.
            inject: None,
        }
    }
}

impl ControllerEnds {
    fn ports(self, names: &RunServices, p: usize) -> HostPorts {
        HostPorts {
            legs: (self.legs.into_iter())
                .map(|(leg, o, c)| LegPorts {
                    leg,
                    observations: InStream::new(names.observations(leg), Box::new(o)),
                    commands: OutStream::new(names.commands(leg), Box::new(c)),
                })
                .collect(),
            doorbell: Box::new(self.doorbell),
            plant_bell: bell(&self.plant_bell),
            status: OutStream::new(names.status(p), Box::new(self.status)),
            monitor_bell: bell(&self.monitor_bell),
        }
    }
}

impl MonitorEnds {
    fn ports(self, names: &RunServices) -> MonitorPorts {
        MonitorPorts {
            power: InStream::new(names.power(), Box::new(self.power)),
            end: InStream::new(names.end_of_run(), Box::new(self.end)),
            statuses: (self.statuses.into_iter().enumerate())
                .map(|(p, r)| InStream::new(names.status(p), Box::new(r)))
                .collect(),
            doorbell: Box::new(self.doorbell),
            // Nobody lingers for it in process: the channels own their messages.
            done: bell(&channel::doorbell().0),
        }
    }
}

pub fn run(h: &Hosts, dir: &Path) -> Result<Vec<ProcessInfo>> {
    let run = &h.run;
    let names = RunServices::new(&run.run_id).map_err(anyhow::Error::msg)?;
    let pid = std::process::id();
    let (plant, controllers, monitor) = wire(h);
    thread::scope(|scope| -> Result<()> {
        let names = &names;
        let mut handles = vec![(
            "monitor".to_owned(),
            scope.spawn(move || -> Result<()> {
                monitor::serve(&h.monitor, &mut monitor.ports(names), dir)?;
                Ok(())
            }),
        )];
        for (p, ends) in controllers.into_iter().enumerate() {
            let host = &h.controllers[p];
            handles.push((
                format!("controller-{p}"),
                scope.spawn(move || -> Result<()> {
                    controller_proc::serve(host, &mut ends.ports(names, p), dir)?;
                    Ok(())
                }),
            ));
        }
        let leg_host = run.leg_host.clone();
        handles.push((
            "plant".to_owned(),
            scope.spawn(move || -> Result<()> {
                plant_proc::serve(&h.plant, &mut plant.ports(names, leg_host), dir)?;
                Ok(())
            }),
        ));
        join_in_finishing_order(handles)
    })?;
    // One process: every role's peak memory is the launcher's (`summary::merge` fills it in).
    let info = |role: &str, legs: Vec<usize>| ProcessInfo {
        role: role.into(),
        legs,
        pid,
        peak_rss_kib: None,
    };
    let mut infos = vec![info("monitor", vec![])];
    infos.extend((0..run.controller_procs()).map(|p| info("controller", run.legs_of(p))));
    infos.push(info("plant", (0..run.legs).collect()));
    Ok(infos)
}

/// Joins the threads in the order they finish, so the error reported is the cause (a failed
/// controller), not its peers' timeouts that follow it.
fn join_in_finishing_order(
    mut pending: Vec<(String, thread::ScopedJoinHandle<'_, Result<()>>)>,
) -> Result<()> {
    let mut first_err = None;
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
    first_err.map_or(Ok(()), Err)
}
