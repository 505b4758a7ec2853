//! The rendezvous loop allocates nothing per rendezvous (`barrier.rs`, "Allocation"): with a
//! counting global allocator, a run ten times longer costs only the amortised growth of the
//! truth's record `Vec`s more, never an allocation per rendezvous.
//!
//! Only the plant's thread is counted (the scripted controller and the power drain run in
//! threads of their own), and the body is a physics-free one, so what is measured is the
//! barrier, the drives, the truth and the channel transport.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::Duration;

use ipc_types::transport::channel::{self, ChannelBell};
use ipc_types::transport::{Bell, Doorbell, InStream, OutStream, WaitMode, recv_wait};
use ipc_types::{Command, JointProgram, Observation, ObservationKind, PowerBatch};
use models::noise::{NoiseSpec, SensorNoise};
use plant_proc::bank::PlantBody;
use plant_proc::barrier::Lockstep;
use plant_proc::drive::{DriveEvent, JointDrive};
use plant_proc::ports::PlantPorts;
use plant_proc::timeline::Timeline;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is forwarded to the system allocator unchanged; counting touches only
// const-initialised thread-locals without destructors (no allocation, no reentry).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Joints whose output is their input (y = u): physics that cannot allocate.
struct Follower {
    legs: usize,
    y: Vec<f64>,
}

impl PlantBody for Follower {
    fn legs(&self) -> usize {
        self.legs
    }
    fn joints_per_leg(&self) -> usize {
        1
    }
    fn u_max_v(&self, _leg: usize, _joint: usize) -> f64 {
        10.0
    }
    fn advance(
        &mut self,
        from_ns: u64,
        to_ns: u64,
        drives: &mut [JointDrive],
        _horizon_ns: &[u64],
        events: &mut dyn FnMut(usize, DriveEvent),
    ) {
        for (i, (d, y)) in drives.iter_mut().zip(&mut self.y).enumerate() {
            d.run(from_ns, to_ns, |u, _| *y = u, |e| events(i, e));
        }
    }
    fn output(&self, leg: usize, _joint: usize) -> f64 {
        self.y[leg]
    }
    fn reset_leg(&mut self, leg: usize) {
        self.y[leg] = 0.0;
    }
}

const LEGS: usize = 2;

/// Every iteration: four switches and one measured sample at 2 ms, on both legs.
fn answer(o: &Observation) -> Command {
    let mut c = Command::keep(o.leg, 1, o.header.t_ns, o.header.seq);
    if o.kind == ObservationKind::IterationStart as u32 {
        c.joints[0] = JointProgram::on_off(false, &[0.5e-3, 0.89e-3, 1.27e-3, 2e-3]).unwrap();
        c.sample_first_ns = 2_000_000;
        c.sample_count = 1;
        c.sample_measure = 1;
    }
    c
}

/// Runs `iterations` iterations; returns (rendezvous, allocations on the plant's thread
/// during `Lockstep::run`).
fn allocations(iterations: u64) -> (u64, u64) {
    let timeline = Timeline {
        iterations,
        period_ns: 5_000_000,
        leg_offset_ns: vec![0; LEGS],
        reset_each_iteration: true,
        truth_probe_ns: Some(3_000_000),
        disturbances: Vec::new(),
    };
    let noise = (0..LEGS as u32)
        .map(|l| SensorNoise::new(7, l, 0, NoiseSpec::Sigma(0.01)))
        .collect();
    let body = Box::new(Follower {
        legs: LEGS,
        y: vec![0.0; LEGS],
    });
    let timeout = Duration::from_secs(10);
    let ls = Lockstep::new(body, noise, timeline, WaitMode::Blocking, timeout);
    let (pbell, pdoor) = channel::doorbell();
    let (cbell, mut cdoor) = channel::doorbell();
    let (mbell, _mdoor) = channel::doorbell();
    let (ptx, prx) = channel::pair::<PowerBatch>(512);
    let (etx, _erx) = channel::pair(4);
    let (mut obs_tx, mut cmd_rx, mut legs) = (Vec::new(), Vec::new(), Vec::new());
    for l in 0..LEGS {
        let (otx, orx) = channel::pair::<Observation>(16);
        let (ctx, crx) = channel::pair::<Command>(16);
        obs_tx.push(OutStream::new(format!("leg/{l}/obs"), Box::new(otx)));
        cmd_rx.push(InStream::new(format!("leg/{l}/cmd"), Box::new(crx)));
        legs.push((orx, ctx));
    }
    // Streams are not Send (iceoryx2 ports are not): the thread wraps its channel ends.
    let controller = thread::spawn(move || {
        let mut legs: Vec<_> = legs
            .into_iter()
            .map(|(o, c)| {
                (
                    InStream::new("obs", Box::new(o)),
                    OutStream::new("cmd", Box::new(c)),
                )
            })
            .collect();
        let mut pb: Box<dyn Bell> = Box::new(pbell);
        let mut open = LEGS;
        while open > 0 {
            for (obs, cmd) in &mut legs {
                let door = &mut cdoor as &mut dyn Doorbell;
                let Ok(o) = recv_wait(obs, door, WaitMode::Blocking, Duration::from_secs(10))
                else {
                    return;
                };
                cmd.send(answer(&o)).unwrap();
                pb.ring().unwrap();
                if o.kind == ObservationKind::Shutdown as u32 {
                    open -= 1;
                }
            }
        }
    });
    let stop = Arc::new(AtomicBool::new(false));
    let draining = stop.clone();
    let drain = thread::spawn(move || {
        let mut power = InStream::new("power", Box::new(prx));
        while !draining.load(Ordering::Relaxed) {
            while power.try_recv().unwrap().is_some() {}
            thread::yield_now();
        }
    });
    let bell = |b: &ChannelBell| -> Box<dyn Bell> { Box::new(b.clone()) };
    let mut ports = PlantPorts {
        observations: obs_tx,
        commands: cmd_rx,
        controller_bells: vec![bell(&cbell)],
        leg_host: vec![0; LEGS],
        doorbell: Box::new(pdoor),
        power: OutStream::new("power", Box::new(ptx)),
        end: OutStream::new("end", Box::new(etx)),
        monitor_bell: bell(&mbell),
        inject: None,
    };
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let report = ls.run(&mut ports);
    COUNTING.with(|on| on.set(false));
    let counted = ALLOCATIONS.with(Cell::get);
    let report = report.unwrap();
    controller.join().unwrap();
    stop.store(true, Ordering::Relaxed);
    drain.join().unwrap();
    assert_eq!(report.truth.samples.len() as u64, LEGS as u64 * iterations);
    (report.rendezvous, counted)
}

#[test]
fn allocations_do_not_grow_with_the_rendezvous() {
    let (few_r, few) = allocations(100);
    let (many_r, many) = allocations(1000);
    assert!(many_r >= 10 * few_r - 10, "{few_r} → {many_r} rendezvous");
    // Amortised record growth: each record Vec of the truth (edges, samples, iteration ends,
    // probes) reallocates about log2(10) ≈ 3.3 more times over ten times the records; give
    // each 5. One allocation per rendezvous would add about 1800.
    let bound = 4 * 5;
    println!("{few_r} rendezvous: {few} allocations; {many_r}: {many}");
    assert!(
        many <= few + bound,
        "{few_r} rendezvous: {few} allocations; {many_r}: {many} (more than {bound} extra)"
    );
}
