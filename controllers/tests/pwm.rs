//! PWM (§5.1, Fig. 5.1): sawtooth-carrier switching instants.
mod common;

use common::*;
use controllers::api::{JointController, Program};
use controllers::lqg::{LqgParams, LqgPreset};
use controllers::pwm::{PwmController, PwmParams, pwm_schedule};

const TS: f64 = 1e-3;

#[test]
fn constant_duty_is_reproduced_exactly() {
    for fc in [PwmParams::CARRIER_MACRO_HZ, PwmParams::CARRIER_MEMS_HZ] {
        let tc = 1.0 / fc;
        let periods = (TS * fc).round() as usize;
        for duty in [0.05, 0.25, 0.5, 0.731, 0.95] {
            for tick in [0usize, 1, 7, 49] {
                let t0 = tick as f64 * TS;
                let s = pwm_schedule(t0, TS, duty, fc);
                assert!(s.initial_on, "on at the start of the carrier period");
                assert_eq!(s.toggles_s.len(), 2 * periods - 1, "{fc} Hz, duty {duty}");
                assert!(
                    (s.on_time(TS) - duty * TS).abs() < 1e-15,
                    "{fc} {duty} {tick}"
                );
                for (j, pair) in s.toggles_s.chunks(2).enumerate() {
                    // off at duty·T_c into period j, on again at the next period start.
                    let start = (t0 * fc).round() / fc + j as f64 * tc - t0;
                    assert!((pair[0] - (start + duty * tc)).abs() < 1e-15);
                    if pair.len() == 2 {
                        assert!((pair[1] - (start + tc)).abs() < 1e-15);
                    }
                }
            }
        }
    }
}

#[test]
fn duty_limits_and_phase_lock() {
    assert_eq!(
        pwm_schedule(0.0, TS, 0.0, 5000.0).toggles_s,
        Vec::<f64>::new()
    );
    assert!(!pwm_schedule(0.0, TS, 0.0, 5000.0).initial_on);
    let full = pwm_schedule(0.0, TS, 1.0, 5000.0);
    assert!(full.initial_on && full.toggles_s.is_empty());
    // A tick starting 30 % into a carrier period: on iff the sawtooth (0.3) is below the duty.
    let tc = 1.0 / 5000.0;
    let s = pwm_schedule(0.3 * tc, tc, 0.5, 5000.0);
    assert!(s.initial_on);
    assert!((s.toggles_s[0] - 0.2 * tc).abs() < 1e-15);
    let s = pwm_schedule(0.3 * tc, tc, 0.2, 5000.0);
    assert!(!s.initial_on);
    assert!(
        (s.toggles_s[0] - 0.7 * tc).abs() < 1e-15,
        "next period start"
    );
    assert!((s.on_time(tc) - 0.2 * tc).abs() < 1e-15);
}

fn pwm_run(name: &str, preset: LqgPreset, fc: f64, r: f64, window: f64) -> (f64, PwmController) {
    let m = nominal_model(name);
    let lqg = LqgParams {
        r,
        window_s: window,
        ..LqgParams::with_preset(preset)
    };
    let mut c = PwmController::new(lqg.clone(), PwmParams { carrier_hz: fc }, &m).unwrap();
    let tr = run_iteration(
        &nominal(name),
        &mut c,
        1,
        &mut Noise::none(),
        m.u_max_v,
        window,
    );
    let n = tr.samples.len();
    let tail = tr.samples[n / 2..]
        .iter()
        .map(|s| (s.1 - r).abs())
        .fold(0.0, f64::max);
    (tail, c)
}

#[test]
fn pwm_tracks_like_the_lqg_command() {
    for (name, preset, fc, r, window) in [
        (
            "macro-testbed",
            LqgPreset::TunedMacroTestbed,
            PwmParams::CARRIER_MACRO_HZ,
            0.4,
            0.05,
        ),
        (
            "mems-leg",
            LqgPreset::TunedMemsLeg,
            PwmParams::CARRIER_MEMS_HZ,
            0.15,
            0.02,
        ),
    ] {
        let (tail, c) = pwm_run(name, preset, fc, r, window);
        let dc = c.lqg().design().dc_gain;
        let switches = c.schedule_s().len();
        println!(
            "PWM {name} at {fc} Hz: late max error {tail:.4} (bound {:.4}), {switches} switches",
            0.04 * dc
        );
        assert!(tail <= 0.04 * dc, "{name}: {tail}");
        let s = c.schedule_s();
        assert!(
            s.windows(2).all(|w| w[0] <= w[1]),
            "absolute schedule ordered"
        );
        assert!(s.iter().all(|&t| t <= window));
    }
}

#[test]
fn pwm_programs_and_replay() {
    let name = "macro-testbed";
    let m = nominal_model(name);
    let lqg = LqgParams {
        replay_after_first: true,
        ..LqgParams::with_preset(LqgPreset::TunedMacroTestbed)
    };
    let mut c = PwmController::new(lqg, PwmParams::default(), &m).unwrap();
    let plan = c.begin_iteration(1);
    assert_eq!(plan.samples.count, 51);
    let mut on_time = 0.0;
    for i in 0..plan.samples.count {
        let off = plan.samples.offset_ns(i);
        let Program::OnOff {
            initial_on,
            toggles_s,
        } = c.on_sample(i, off, 0.0)
        else {
            panic!()
        };
        let s = controllers::open_loop::OnOffSchedule {
            initial_on,
            toggles_s,
        };
        if i + 1 == plan.samples.count {
            assert!(
                !s.initial_on && s.toggles_s.is_empty(),
                "off after the window"
            );
        } else {
            assert!(s.toggles_s.iter().all(|&t| (0.0..=TS).contains(&t)));
            on_time += s.on_time(TS);
        }
    }
    let duties = c.recorded_duties().to_vec();
    assert_eq!(duties.len(), 50);
    assert!((on_time - duties.iter().sum::<f64>() * TS).abs() < 1e-12);
    // Iteration 2: the recorded duties replayed tick by tick, without measurements.
    let plan = c.begin_iteration(2);
    assert_eq!(plan.samples.count, 51);
    assert!(!plan.samples.measure, "sensing is off while replaying");
    let mut replayed = 0.0;
    for i in 0..plan.samples.count {
        let off = plan.samples.offset_ns(i);
        let Program::OnOff {
            initial_on,
            toggles_s,
        } = c.on_sample(i, off, f64::NAN)
        else {
            panic!()
        };
        let s = controllers::open_loop::OnOffSchedule {
            initial_on,
            toggles_s,
        };
        if i + 1 < plan.samples.count {
            replayed += s.on_time(TS);
        } else {
            assert!(
                !s.initial_on && s.toggles_s.is_empty(),
                "off after the window"
            );
        }
    }
    assert!((replayed - on_time).abs() < 1e-12);
    assert!(!c.report().sensing_on);
}
