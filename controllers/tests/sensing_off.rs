//! The sensing-off policy (§4.3.4, §5.1) on its own, and the open-loop prober.
mod common;

use common::*;
use controllers::api::JointController;
use controllers::open_loop::{OnOffSchedule, OpenLoopController, OpenLoopParams};
use controllers::sensing_off::{Mode, SensingOff, SensingOffParams, Verdict};

#[test]
fn hold_then_replay_with_rechecks() {
    let mut s = SensingOff::new(SensingOffParams {
        tolerance: 0.01,
        hold_iterations: 2,
        recheck_every: 3,
    });
    let errs = [0.5, 0.005, 0.02, 0.005, 0.004];
    let mut k = 0;
    for (i, e) in errs.iter().enumerate() {
        k += 1;
        assert_eq!(s.begin(), Mode::Adapt);
        let v = s.record(k, *e);
        assert_eq!(
            v,
            if i == 4 {
                Verdict::Converged
            } else {
                Verdict::Adapt
            },
            "{i}"
        );
    }
    assert!(s.is_off());
    assert_eq!(s.stats().converged_at, Some(5));
    assert_eq!(s.stats().first_within_tolerance, Some(2));
    // Replay, replay, recheck (passes), replay, replay, recheck (fails) → adapt again.
    let modes: Vec<Mode> = (0..3).map(|_| s.begin()).collect();
    assert_eq!(modes, vec![Mode::Replay, Mode::Replay, Mode::Recheck]);
    assert_eq!(s.record(9, 0.001), Verdict::Converged);
    assert_eq!(
        (s.begin(), s.begin(), s.begin()),
        (Mode::Replay, Mode::Replay, Mode::Recheck)
    );
    assert_eq!(s.record(12, 0.5), Verdict::Resume);
    assert!(!s.is_off());
    assert_eq!(s.begin(), Mode::Adapt);
    let st = s.stats();
    assert_eq!(
        (st.rechecks, st.recheck_failures, st.measured_iterations),
        (2, 1, 7)
    );
}

#[test]
fn never_off_when_hold_is_zero() {
    let mut s = SensingOff::new(SensingOffParams::ALWAYS_ON);
    for k in 1..100 {
        assert_eq!(s.begin(), Mode::Adapt);
        assert_eq!(s.record(k, 0.0), Verdict::Adapt);
    }
    assert!(s.stats().converged_at.is_none());
}

#[test]
fn schedules_from_on_intervals() {
    let s = OnOffSchedule::from_on_intervals(&[(0.0, 1.0), (1.0, 2.0), (3.0, 3.0), (4.0, 5.0)]);
    assert!(s.initial_on);
    assert_eq!(s.toggles_s, vec![2.0, 4.0, 5.0], "merged, empty dropped");
    assert!(!s.final_level());
    assert_eq!(s.on_time(10.0), 3.0);
    assert!(s.level_after(4.5) && !s.level_after(2.0));
}

#[test]
fn open_loop_replays_and_reports_samples() {
    let p = OpenLoopParams {
        initial_on: true,
        toggles_s: vec![0.001, 0.0015],
        sample_first_ns: 500_000,
        sample_period_ns: 500_000,
        sample_count: 4,
        r: Some(0.1),
    };
    let plant = nominal("mems-leg");
    let mut c = OpenLoopController::new(p.clone()).unwrap();
    for k in 1..=3 {
        let tr = run_iteration(&plant, &mut c, k, &mut Noise::none(), 20.0, 0.002);
        assert_eq!(c.samples().len(), 4);
        let expect: Vec<f64> = [0.5e-3, 1e-3, 1.5e-3, 2e-3]
            .iter()
            .map(|&t| y_at(&plant, true, &p.toggles_s, t))
            .collect();
        for (a, b) in c.samples().iter().zip(&expect) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(tr.samples.len(), 4);
        assert!((c.report().error - (expect[3] - 0.1).abs()).abs() < 1e-12);
        assert_eq!(c.schedule_s(), p.toggles_s);
    }
}
