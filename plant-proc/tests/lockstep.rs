//! The barrier's contract, exercised over the in-process transport with a scripted
//! controller thread.

mod common;

use std::time::Duration;

use common::{Script, saa_like};
use ipc_types::transport::WaitMode;
use ipc_types::{Command, Observation};
use models::joint::{TruePlant, preset};
use models::noise::{NoiseScale, NoiseSpec, SensorNoise};
use plant_proc::bank::JointBank;
use plant_proc::barrier::{Lockstep, LockstepError};
use plant_proc::report::PlantReport;
use plant_proc::timeline::Timeline;
use plant_proc::truth::{Kept, Truth};

/// Runs the lockstep; its report and every record it kept.
fn run(
    iterations: u64,
    script: Script,
    noise: NoiseSpec,
    scale: NoiseScale,
) -> Result<(PlantReport, Truth), LockstepError> {
    let p = preset("mems-leg").unwrap();
    let bank = JointBank::new(1, 1, vec![TruePlant::nominal(&p)]);
    let timeline = Timeline {
        iterations,
        period_ns: 5_000_000,
        leg_offset_ns: vec![0],
        reset_each_iteration: true,
        truth_probe_ns: Some(2_000_000),
        disturbances: Vec::new(),
    };
    let ls = Lockstep::new(
        Box::new(bank),
        vec![SensorNoise::new(7, 0, 0, noise)],
        timeline,
        WaitMode::Blocking,
        Duration::from_secs(5),
    )
    .with_noise_scale(scale);
    let kept = Kept::default();
    let ls = ls.with_records(Box::new(kept.clone()));
    let mut rig = common::rig(1, script);
    let r = ls.run(&mut rig.ports);
    rig.close();
    r.map(|r| (r, kept.truth()))
}

#[test]
fn samples_are_taken_exactly_at_the_requested_instants_from_rest() {
    let (r, truth) = run(3, saa_like, NoiseSpec::None, NoiseScale::Fixed).unwrap();
    let s = &truth.samples;
    assert_eq!(s.len(), 3);
    for (k, smp) in s.iter().enumerate() {
        assert_eq!(smp.t_ns, k as u64 * 5_000_000 + 2_000_000);
        // Every iteration restarts from rest (3.8): identical outputs, bit for bit.
        assert_eq!(smp.truth.to_bits(), s[0].truth.to_bits());
    }
    let expected = models::joint::simulate_on_off(
        &TruePlant::nominal(&preset("mems-leg").unwrap()),
        false,
        &[0.5e-3, 0.89e-3, 1.27e-3, 2e-3],
        &[2e-3],
    )[0];
    assert!(
        (s[0].truth - expected).abs() < 1e-12,
        "{} vs {expected}",
        s[0].truth
    );
    // 4 edges per iteration, one rendezvous per start, sample and the shutdown.
    assert_eq!(truth.edges.len(), 12);
    assert_eq!(r.rendezvous, 7);
    // The ground-truth probe at the same instant sees the same noise-free output.
    assert_eq!(truth.probes.len(), 3);
    assert_eq!(truth.probes[2].outputs()[0].to_bits(), s[2].truth.to_bits());
    // The tally the summary is made from counts the same records.
    let leg = r.tally.legs[0];
    assert_eq!(
        (r.tally.edges, leg.edges, leg.samples, leg.iterations),
        (12, 12, 3, 3)
    );
    let last = leg.last_probe.expect("the last probe");
    assert_eq!(last.outputs(), truth.probes[2].outputs());
}

#[test]
fn an_answer_for_another_instant_fails_naming_the_leg() {
    fn late(o: &Observation) -> Command {
        let mut c = saa_like(o);
        c.header.t_ns += 1;
        c
    }
    let e = run(2, late, NoiseSpec::None, NoiseScale::Fixed)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("leg 0") && e.contains("rendezvous is at t = 0 ns"),
        "{e}"
    );
}

#[test]
fn a_sample_plan_outside_the_iteration_is_refused() {
    fn too_late(o: &Observation) -> Command {
        let mut c = saa_like(o);
        c.sample_first_ns = 5_000_000;
        c
    }
    let e = run(2, too_late, NoiseSpec::None, NoiseScale::Fixed)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sample plan"), "{e}");
}

#[test]
fn circuit_noise_follows_2_32_with_the_sample_period() {
    let c = NoiseScale::Circuit {
        vn_op_v_per_rthz: 20e-9,
        sensitivity_v_per_unit: 0.5,
    };
    // (2.32): v_n² ∝ 1/T_s, so σ halves when T_s quadruples.
    assert!((c.factor(1e-3) / c.factor(4e-3) - 2.0).abs() < 1e-12);
    assert_eq!(NoiseScale::Fixed.factor(1e-3), 1.0);
    let (_, truth) = run(400, saa_like, NoiseSpec::Sigma(1.0), c).unwrap();
    let errs: Vec<f64> = truth.samples.iter().map(|s| s.measured - s.truth).collect();
    let sd = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let want = c.factor(2e-3);
    assert!((sd / want - 1.0).abs() < 0.15, "σ {sd} vs (2.32) {want}");
}
