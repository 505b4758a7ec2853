//! The plant process: creates the plant's iceoryx2 ports, waits for its peers and runs
//! [`plant_proc::serve`] over them. Started by `piezogait run`; not meant to be run by hand.
//!
//! Usage: `piezogait-plant --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use iceoryx2::node::Node;
use iceoryx2::prelude::ipc;
use ipc_types::run::{RunParams, role_main};
use ipc_types::services::RunServices;
use ipc_types::transport::Doorbell;
use ipc_types::transport::iox::{self, EventFactory, StreamFactory, StreamShape};
use ipc_types::{Command, EndOfRun, Observation, PowerBatch};
use plant_proc::host::PlantHost;
use plant_proc::inject::{InjectPorts, IoxInjectServer};
use plant_proc::live::IoxFrameTap;
use plant_proc::ports::PlantPorts;

fn main() -> ExitCode {
    role_main("piezogait-plant", serve)
}

fn serve(host: PlantHost, out: PathBuf) -> Result<()> {
    iox::quiet_logs();
    let names = RunServices::new(&host.run.run_id).map_err(anyhow::Error::msg)?;
    let node = iox::create_node::<ipc::Service>("piezogait-plant")?;
    let inject = inject_ports(&node, &names, &host)?;
    let mut opened = Opened::new(&node, &names, &host.run, inject)?;
    opened.wait_for_peers(&names, &host.run)?;
    // `run --view`: frames also go to the live view's lossy stream (never waited on).
    let tap: Option<Box<dyn plant_proc::robot::frames::FrameTap>> =
        if host.run.view && host.plant.is_robot() {
            let t = IoxFrameTap::open(&names.frames(), host.run.legs);
            Some(Box::new(t.map_err(anyhow::Error::msg)?))
        } else {
            None
        };
    plant_proc::serve_with_tap(&host, &mut opened.ports, &out, tap)?;
    // Our unread samples live in our shared memory: stay until the monitor has read them.
    iox::await_monitor(opened.monitor_done.as_mut(), host.run.timeout())?;
    drop(opened);
    Ok(())
}

type Ipc = ipc::Service;

/// The injection service, which every multi-process run serves so that an injector hears why
/// a run refuses it rather than find nothing.
fn inject_ports(node: &Node<Ipc>, names: &RunServices, host: &PlantHost) -> Result<InjectPorts> {
    let server = IoxInjectServer::create(node, &names.inject()).map_err(anyhow::Error::msg)?;
    let closed = if !host.plant.is_robot() {
        Some(
            "does not allow injection: its plant has no body to disturb (plant.model = \"joint\"; \
             injection needs plant.model = \"robot\")"
                .to_owned(),
        )
    } else if !host.run.allow_inject {
        Some(
            "does not allow injection: its scenario has run.allow_inject = false (set \
             run.allow_inject = true in the scenario, or run it with --set \
             run.allow_inject=true, to allow `piezogait inject`); nothing was applied"
                .to_owned(),
        )
    } else {
        None
    };
    Ok(InjectPorts {
        server: Box::new(server),
        closed,
    })
}

/// The plant's ports, and the services they need for the handshake and until the end (an
/// iceoryx2 port does not keep its service alive).
struct Opened {
    ports: PlantPorts,
    monitor_done: Box<dyn Doorbell>,
    observations: Vec<StreamFactory<Ipc, Observation>>,
    commands: Vec<StreamFactory<Ipc, Command>>,
    power: StreamFactory<Ipc, PowerBatch>,
    end: StreamFactory<Ipc, EndOfRun>,
    plant_wake: EventFactory<Ipc>,
    _events: Vec<EventFactory<Ipc>>,
}

impl Opened {
    fn new(
        node: &Node<Ipc>,
        names: &RunServices,
        run: &RunParams,
        inject: InjectPorts,
    ) -> Result<Opened> {
        let (mut observations, mut commands) = (Vec::new(), Vec::new());
        let (mut obs_f, mut cmd_f) = (Vec::new(), Vec::new());
        // A reader that stops reading fails our send after the run's timeout, naming it.
        let lockstep = StreamShape::LOCKSTEP.with_stall(run.timeout());
        for leg in 0..run.legs {
            let o = iox::out_stream::<_, Observation>(node, &names.observations(leg), lockstep)?;
            let c = iox::in_stream::<_, Command>(node, &names.commands(leg), lockstep)?;
            observations.push(o.stream);
            commands.push(c.stream);
            obs_f.push(o.factory);
            cmd_f.push(c.factory);
        }
        let bulk = StreamShape::BULK.with_stall(run.timeout());
        let power = iox::out_stream::<_, PowerBatch>(node, &names.power(), bulk)?;
        let end = iox::out_stream::<_, EndOfRun>(node, &names.end_of_run(), lockstep)?;
        let mut events = Vec::new();
        let mut controller_bells = Vec::new();
        for p in 0..run.controller_procs() {
            let (f, b) = iox::bell(node, &names.controller_wake(p))?;
            events.push(f);
            controller_bells.push(b);
        }
        let (plant_wake, doorbell) = iox::doorbell(node, &names.plant_wake())?;
        let (monitor_f, monitor_bell) = iox::bell(node, &names.monitor_wake())?;
        let (done_f, monitor_done) = iox::doorbell(node, &names.monitor_done())?;
        events.extend([monitor_f, done_f]);
        let ports = PlantPorts {
            observations,
            commands,
            controller_bells,
            leg_host: run.leg_host.clone(),
            doorbell,
            power: power.stream,
            end: end.stream,
            monitor_bell,
            inject: Some(inject),
        };
        Ok(Opened {
            ports,
            monitor_done,
            observations: obs_f,
            commands: cmd_f,
            power: power.factory,
            end: end.factory,
            plant_wake,
            _events: events,
        })
    }

    /// History is 0: wait until every peer is connected before the first message.
    fn wait_for_peers(&mut self, names: &RunServices, run: &RunParams) -> Result<()> {
        let timeout = run.timeout();
        let legs = self.observations.iter().zip(&self.commands);
        for (leg, ((o, c), cmd)) in legs.zip(&mut self.ports.commands).enumerate() {
            iox::wait_for_subscribers(o, &names.observations(leg), 1, timeout)?;
            iox::wait_for_publishers(c, &names.commands(leg), 1, timeout)?;
            cmd.connect()?;
        }
        iox::wait_for_subscribers(&self.power, &names.power(), 1, timeout)?;
        iox::wait_for_subscribers(&self.end, &names.end_of_run(), 1, timeout)?;
        // Each controller and the monitor create their plant bell last, once their receivers
        // are connected: when all are there, all are serving.
        let peers = run.controller_procs() + 1;
        iox::wait_for_notifiers(&self.plant_wake, &names.plant_wake(), peers, timeout)?;
        Ok(())
    }
}
