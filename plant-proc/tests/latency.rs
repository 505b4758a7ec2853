//! Controller latency in simulation time (issue 15): a program that takes effect late starts
//! late, its whole schedule shifted, the previous program applying until then; checked against
//! the exact response (3.58) of the joint model under the combined schedule.

#[allow(dead_code)] // the shared rig: this test uses its rig only
mod common;

use std::time::Duration;

use ipc_types::transport::WaitMode;
use ipc_types::{Command, JointProgram, Observation, ObservationKind};
use models::joint::{TruePlant, preset, simulate_on_off};
use models::noise::{NoiseSpec, SensorNoise};
use plant_proc::bank::JointBank;
use plant_proc::barrier::Lockstep;
use plant_proc::barrier::latency::LatencySpec;
use plant_proc::report::PlantReport;
use plant_proc::timeline::Timeline;
use plant_proc::truth::{Kept, Truth};

/// The first program's switching instants (s after the iteration start): on [0.2, 0.6) ms and
/// again from 1.2 ms, after the measurement at 1 ms.
const FIRST: [f64; 3] = [0.2e-3, 0.6e-3, 1.2e-3];
/// The program answered to the measurement at 1 ms: on at once, off 0.3 ms later, on again
/// 0.7 ms later.
const SECOND: [f64; 2] = [0.3e-3, 0.7e-3];

/// Program FIRST at the iteration start; samples at 1 and 3 ms; SECOND answers the first.
fn script(o: &Observation) -> Command {
    let mut c = Command::keep(o.leg, 1, o.header.t_ns, o.header.seq);
    if o.kind == ObservationKind::IterationStart as u32 {
        c.joints[0] = JointProgram::on_off(false, &FIRST).unwrap();
        c.sample_first_ns = 1_000_000;
        c.sample_period_ns = 2_000_000;
        c.sample_count = 2;
    } else if o.kind == ObservationKind::Sample as u32 && o.sample_index == 0 {
        c.joints[0] = JointProgram::on_off(true, &SECOND).unwrap();
    }
    c
}

fn run(latency: LatencySpec) -> (PlantReport, Truth) {
    let p = preset("mems-leg").unwrap();
    let bank = JointBank::new(1, 1, vec![TruePlant::nominal(&p)]);
    let timeline = Timeline {
        iterations: 2,
        period_ns: 10_000_000,
        leg_offset_ns: vec![0],
        reset_each_iteration: true,
        truth_probe_ns: None,
        disturbances: Vec::new(),
    };
    let kept = Kept::default();
    let ls = Lockstep::new(
        Box::new(bank),
        vec![SensorNoise::new(7, 0, 0, NoiseSpec::None)],
        timeline,
        WaitMode::Blocking,
        Duration::from_secs(5),
    )
    .with_latency(3, &[latency])
    .with_records(Box::new(kept.clone()));
    let mut rig = common::rig(1, script);
    let r = ls.run(&mut rig.ports).expect("the run");
    rig.close();
    (r, kept.truth())
}

/// The output at 3 ms from rest when SECOND takes effect at `at` s (FIRST's instants before it
/// still switch; SECOND starts on).
fn exact(at: f64) -> f64 {
    let mut instants: Vec<f64> = FIRST.iter().copied().filter(|&t| t < at).collect();
    let on_before = instants.len() % 2 == 1;
    if !on_before {
        instants.push(at);
    }
    instants.extend(SECOND.iter().map(|t| at + t));
    let plant = TruePlant::nominal(&preset("mems-leg").unwrap());
    simulate_on_off(&plant, false, &instants, &[3e-3])[0]
}

#[test]
fn a_late_program_gives_the_exact_response_of_its_shifted_schedule() {
    for (latency_s, at_s) in [(0.0, 1e-3), (0.4e-3, 1.4e-3), (0.1e-3, 1.1e-3)] {
        let (_, truth) = run(LatencySpec::from_s(latency_s, 0.0));
        let y = truth.samples[1].truth;
        assert_eq!(truth.samples[1].t_ns, 3_000_000);
        let want = exact(at_s);
        assert!(
            (y - want).abs() < 1e-12,
            "latency {latency_s} s: y(3 ms) = {y}, (3.58) of the shifted schedule {want}"
        );
    }
    // The shift matters: a response an undelayed SECOND would give is not the same.
    assert!((exact(1.4e-3) - exact(1e-3)).abs() > 1e-3);
}

#[test]
fn the_previous_program_switches_until_the_new_one_takes_effect() {
    let (_, truth) = run(LatencySpec::from_s(0.4e-3, 0.0));
    let edges: Vec<(f64, bool)> = truth
        .edges
        .iter()
        .filter(|e| e.time_s < 5e-3)
        .map(|e| (e.time_s, e.on))
        .collect();
    // FIRST's edge at 1.2 ms happens (after the measurement, before the effect at 1.4 ms); SECOND
    // starts on (no edge: the level is already on), then off at 1.7 ms, on at 2.1 ms.
    let want = [
        (0.2e-3, true),
        (0.6e-3, false),
        (1.2e-3, true),
        (1.7e-3, false),
        (2.1e-3, true),
    ];
    assert_eq!(edges.len(), want.len(), "{edges:?}");
    for ((t, on), (wt, won)) in edges.iter().zip(want) {
        assert!((t - wt).abs() < 1e-15 && *on == won, "{edges:?}");
    }
}

#[test]
fn a_delay_enters_the_hash_and_jitter_is_seeded() {
    let none = run(LatencySpec::default()).0.trajectory_hash;
    let zero_jitterless = run(LatencySpec::from_s(0.0, 0.0)).0.trajectory_hash;
    assert_eq!(none, zero_jitterless);
    let late = run(LatencySpec::from_s(0.4e-3, 0.0)).0.trajectory_hash;
    assert_ne!(none, late);
    let jit = LatencySpec::from_s(0.4e-3, 0.2e-3);
    let (a, b) = (run(jit).0.trajectory_hash, run(jit).0.trajectory_hash);
    assert_eq!(a, b);
    assert_ne!(a, late);
}
