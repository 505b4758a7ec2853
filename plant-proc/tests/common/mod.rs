//! A test rig for the plant's lockstep over the in-process transport: the plant's channel
//! ports, one scripted controller thread answering every leg, and a thread draining the power
//! stream (the monitor's part).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use ipc_types::transport::channel::ChannelReceiver;
use ipc_types::transport::channel::{self, ChannelBell};
use ipc_types::transport::{Bell, Doorbell, InStream, OutStream, WaitMode, recv_wait};
use ipc_types::{Command, EndOfRun, JointProgram, Observation, ObservationKind, PowerBatch};
use plant_proc::ports::PlantPorts;

/// What the scripted controller answers at each observation.
pub type Script = fn(&Observation) -> Command;

/// On-off at the SAA optimum of §3.4.3, one measured sample at 2 ms, every iteration.
pub fn saa_like(o: &Observation) -> Command {
    let mut c = Command::keep(o.leg, 1, o.header.t_ns, o.header.seq);
    if o.kind == ObservationKind::IterationStart as u32 {
        c.joints[0] = JointProgram::on_off(false, &[0.5e-3, 0.89e-3, 1.27e-3, 2e-3]).unwrap();
        c.sample_first_ns = 2_000_000;
        c.sample_count = 1;
    }
    c
}

/// The plant's ports and the threads behind them.
pub struct Rig {
    pub ports: PlantPorts,
    controller: JoinHandle<()>,
    drain: JoinHandle<()>,
    stop: Arc<AtomicBool>,
    /// The monitor's end of the end-of-run stream (a send reaching nobody is an error).
    _end: ChannelReceiver<EndOfRun>,
}

/// A rig for `legs` legs (one controller process hosting all of them) answering by `script`.
/// The controller gives up 5 s after the plant goes silent (e.g. after a refused answer).
pub fn rig(legs: usize, script: Script) -> Rig {
    let (pbell, pdoor) = channel::doorbell();
    let (cbell, mut cdoor) = channel::doorbell();
    let (mbell, _) = channel::doorbell();
    let (ptx, prx) = channel::pair::<PowerBatch>(512);
    let (etx, erx) = channel::pair::<EndOfRun>(4);
    let (mut observations, mut commands, mut ends) = (Vec::new(), Vec::new(), Vec::new());
    for l in 0..legs {
        let (otx, orx) = channel::pair::<Observation>(16);
        let (ctx, crx) = channel::pair::<Command>(16);
        observations.push(OutStream::new(format!("leg/{l}/obs"), Box::new(otx)));
        commands.push(InStream::new(format!("leg/{l}/cmd"), Box::new(crx)));
        ends.push((orx, ctx));
    }
    // Streams are not Send (iceoryx2 ports are not): the thread wraps its channel ends.
    let controller = thread::spawn(move || {
        let mut legs: Vec<_> = (ends.into_iter())
            .map(|(o, c)| {
                (
                    InStream::new("obs", Box::new(o)),
                    OutStream::new("cmd", Box::new(c)),
                )
            })
            .collect();
        let mut plant_bell: Box<dyn Bell> = Box::new(pbell);
        let mut open = legs.len();
        while open > 0 {
            for (obs, cmd) in &mut legs {
                let door = &mut cdoor as &mut dyn Doorbell;
                let wait = Duration::from_secs(5);
                let Ok(o) = recv_wait(obs, door, WaitMode::Blocking, wait) else {
                    return;
                };
                if cmd.send(script(&o)).is_err() {
                    return;
                }
                let _ = plant_bell.ring();
                open -= usize::from(o.kind == ObservationKind::Shutdown as u32);
            }
        }
    });
    let stop = Arc::new(AtomicBool::new(false));
    let draining = stop.clone();
    let drain = thread::spawn(move || {
        let mut power = InStream::new("power", Box::new(prx));
        while !draining.load(Ordering::Relaxed) {
            while let Ok(Some(_)) = power.try_recv() {}
            thread::yield_now();
        }
    });
    let bell = |b: &ChannelBell| -> Box<dyn Bell> { Box::new(b.clone()) };
    let ports = PlantPorts {
        observations,
        commands,
        controller_bells: vec![bell(&cbell)],
        leg_host: vec![0; legs],
        doorbell: Box::new(pdoor),
        power: OutStream::new("power", Box::new(ptx)),
        end: OutStream::new("end", Box::new(etx)),
        monitor_bell: bell(&mbell),
        inject: None,
    };
    Rig {
        ports,
        controller,
        drain,
        stop,
        _end: erx,
    }
}

impl Rig {
    /// Closes the plant's ends and waits for the threads.
    pub fn close(self) {
        drop(self.ports);
        let _ = self.controller.join();
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.drain.join();
    }
}
