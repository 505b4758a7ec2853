//! The controller's answering loop ([`controller_proc::shell::run`]) allocates nothing per
//! rendezvous (issue 15, point 4): with a counting global allocator on the controller's
//! thread, an open-loop leg answering twenty times as many samples per iteration costs no more
//! allocations, beyond the few of its buffers' first growth. What the controller API allocates
//! per *iteration* (`schedule_s`, the program's instants) is the same in both runs: the
//! iterations are the same.

use std::thread;
use std::time::Duration;

use controller_proc::shell::{self, HostPorts, LegPorts};
use controllers::api::JointController;
use controllers::open_loop::{OpenLoopController, OpenLoopParams};
use ipc_types::transport::{Bell, InStream, OutStream, WaitMode, channel, recv_wait};
use ipc_types::{
    Command, ControllerStatus, Header, MAX_JOINTS_PER_LEG, Observation, ObservationKind,
};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

const ITERATIONS: u64 = 3;

fn obs(kind: ObservationKind, t_ns: u64, iteration: u64, index: u32) -> Observation {
    Observation {
        header: Header::at(t_ns),
        leg: 0,
        kind: kind as u32,
        iteration,
        offset_ns: 0,
        sample_index: index,
        n_joints: 1,
        y: [0.1; MAX_JOINTS_PER_LEG],
    }
}

/// One leg answering [`ITERATIONS`] iterations of `samples` samples and a shutdown, the plant
/// scripted in a thread of its own; returns (rendezvous, allocations on the controller's
/// thread inside `shell::run`).
fn allocations(samples: u32) -> (u64, u64) {
    let (otx, orx) = channel::pair::<Observation>(16);
    let (ctx, crx) = channel::pair::<Command>(16);
    let (stx, srx) = channel::pair::<ControllerStatus>(64);
    let (cbell, cdoor) = channel::doorbell();
    let (pbell, mut pdoor) = channel::doorbell();
    let (mbell, _mdoor) = channel::doorbell();
    let plant = thread::spawn(move || {
        let mut out = OutStream::new("obs", Box::new(otx));
        let mut answers = InStream::new("cmd", Box::new(crx));
        let mut bell: Box<dyn Bell> = Box::new(cbell);
        let mut t = 0;
        let mut rendezvous = 0;
        let mut step = |o: Observation| {
            out.send(o).unwrap();
            bell.ring().unwrap();
            let wait = Duration::from_secs(10);
            let c = recv_wait(&mut answers, &mut pdoor, WaitMode::Blocking, wait).unwrap();
            assert_eq!(c.header.t_ns, o.header.t_ns);
            rendezvous += 1;
        };
        for k in 1..=ITERATIONS {
            t += 1;
            step(obs(ObservationKind::IterationStart, t, k, 0));
            for i in 0..samples {
                t += 1;
                step(obs(ObservationKind::Sample, t, k, i));
            }
        }
        step(obs(ObservationKind::Shutdown, t + 1, ITERATIONS, 0));
        rendezvous
    });
    let params = OpenLoopParams {
        toggles_s: vec![1e-3, 2e-3],
        sample_count: samples,
        sample_period_ns: 1000,
        ..OpenLoopParams::default()
    };
    let joints: Vec<Box<dyn JointController>> =
        vec![Box::new(OpenLoopController::new(params).unwrap())];
    let mut ports = HostPorts {
        legs: vec![LegPorts {
            leg: 0,
            observations: InStream::new("obs", Box::new(orx)),
            commands: OutStream::new("cmd", Box::new(ctx)),
        }],
        doorbell: Box::new(cdoor),
        plant_bell: Box::new(pbell),
        status: OutStream::new("status", Box::new(stx)),
        monitor_bell: Box::new(mbell),
    };
    let mut rows = |_: &shell::IterationRecord| Ok(());
    let timeout = Duration::from_secs(10);
    let (outcome, counted) = alloc_count::counted(|| {
        shell::run(
            vec![joints],
            &mut ports,
            WaitMode::Blocking,
            timeout,
            None,
            &mut rows,
        )
    });
    let outcome = outcome.unwrap();
    assert_eq!(
        outcome[0].tally.measurements,
        ITERATIONS * u64::from(samples)
    );
    drop(srx);
    (plant.join().unwrap(), counted)
}

#[test]
fn answering_allocates_nothing_per_rendezvous() {
    let (few_r, few) = allocations(100);
    let (many_r, many) = allocations(2000);
    assert_eq!(many_r - few_r, ITERATIONS * 1900);
    // The measurement buffers (the shell's and the controller's) grow by doubling in the
    // first iteration, ~4.3 doublings each from 100 to 2000; then they are reused. One
    // allocation per rendezvous would add 5700.
    let bound = 12;
    println!("{few_r} rendezvous: {few} allocations; {many_r}: {many}");
    assert!(
        many <= few + bound,
        "{few_r} rendezvous: {few} allocations; {many_r}: {many} (more than {bound} extra)"
    );
}
