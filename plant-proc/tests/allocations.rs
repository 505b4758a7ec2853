//! The rendezvous loop allocates nothing per rendezvous (`barrier.rs`, "Allocation"): with a
//! counting global allocator, a run ten times longer costs no more allocations, records
//! included (they are written to the run's CSV files as they happen, issue 16 defect 6).
//!
//! Only the plant's thread is counted (the scripted controller and the power drain run in
//! threads of their own), and the body is a physics-free one, so what is measured is the
//! barrier, the drives, the truth, the CSV writers and the channel transport.

mod common;

use std::time::Duration;

use ipc_types::transport::WaitMode;
use models::joint::TruePlant;
use models::noise::{NoiseSpec, SensorNoise};
use plant_proc::bank::{JointBank, PlantBody};
use plant_proc::barrier::Lockstep;
use plant_proc::drive::{DriveEvent, JointDrive};
use plant_proc::output::CsvRecords;
use plant_proc::timeline::Timeline;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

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

/// Runs `iterations` iterations of [`common::saa_like`] (four switches and one measured
/// sample at 2 ms, on both legs) with a truth probe at 3 ms; returns (rendezvous,
/// allocations on the plant's thread during `Lockstep::run`).
fn allocations(iterations: u64, body: Box<dyn PlantBody>) -> (u64, u64) {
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
    let timeout = Duration::from_secs(10);
    // Tests run in parallel: each call its own directory.
    static CALL: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("plant-allocations-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let records = CsvRecords::create(&dir, false, Default::default()).unwrap();
    let ls = Lockstep::new(body, noise, timeline, WaitMode::Blocking, timeout)
        .with_records(Box::new(records));
    let mut rig = common::rig(LEGS, common::saa_like);
    let (report, counted) = alloc_count::counted(|| ls.run(&mut rig.ports));
    rig.close();
    let report = report.unwrap();
    assert_eq!(report.tally.samples, LEGS as u64 * iterations);
    let rows = std::fs::read_to_string(dir.join("samples.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        rows as u64,
        1 + LEGS as u64 * iterations,
        "every sample is in samples.csv"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    (report.rendezvous, counted)
}

fn follower() -> Box<dyn PlantBody> {
    Box::new(Follower {
        legs: LEGS,
        y: vec![0.0; LEGS],
    })
}

/// The plant's own joints: `mems-leg`'s nominal model (3.58), integrated exactly.
fn mems_bank() -> Box<dyn PlantBody> {
    let preset = models::joint::presets::preset("mems-leg").unwrap();
    let plants = (0..LEGS).map(|_| TruePlant::nominal(&preset)).collect();
    Box::new(JointBank::new(LEGS, 1, plants))
}

#[test]
fn allocations_do_not_grow_with_the_rendezvous() {
    assert_no_growth("physics-free", follower);
}

/// With the joint models' integration and the per-iteration reset (which used to build a
/// fresh state, two allocations per joint and iteration).
#[test]
fn the_joint_bank_allocates_nothing_per_rendezvous_either() {
    assert_no_growth("mems-leg bank", mems_bank);
}

fn assert_no_growth(what: &str, body: fn() -> Box<dyn PlantBody>) {
    let (few_r, few) = allocations(100, body());
    let (many_r, many) = allocations(1000, body());
    assert!(many_r >= 10 * few_r - 10, "{few_r} → {many_r} rendezvous");
    // Nothing grows with the run: records go to their files. A little slack for the
    // transport's own amortised growth; one allocation per rendezvous would add about 1800,
    // and records kept in `Vec`s (before issue 16) grew 4 of them by ~3 doublings each.
    let bound = 4;
    println!("{what}: {few_r} rendezvous: {few} allocations; {many_r}: {many}");
    assert!(
        many <= few + bound,
        "{what}: {few_r} rendezvous: {few} allocations; {many_r}: {many} (more than {bound} extra)"
    );
}
