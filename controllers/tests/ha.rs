//! HA acceptance (§3.3.4): macro testbed, r 0.5, τ¹ = [2, 10, 1] ms, γp 0.009, γs 0.008,
//! effective τd gain 0.008 s, f_d 150 Hz, Ts 8.3 ms, t_N 50 ms.
mod common;

use common::*;
use controllers::api::JointController;
use controllers::ha::{HaController, HaMeasurement, HaParams};
use controllers::sensing_off::SensingOffParams;
use models::joint::{TruePlant, UncertaintySpec, preset};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

fn params() -> HaParams {
    HaParams {
        r: 0.5,
        tau_p_s: 0.002,
        tau_s_s: 0.010,
        tau_d_s: 0.001,
        gamma_p: 0.009,
        gamma_s: 0.008,
        gamma_d_eff_s: 0.008,
        f_d_hz: 150.0,
        sample_period_ns: 8_300_000,
        step_duration_s: 0.05,
        sensing_off: SensingOffParams::ALWAYS_ON,
        ..HaParams::default()
    }
}

/// First iteration whose error is < 0.01, and the largest error over iterations 11..=20.
fn converge<P: Plant>(plant: &P, p: HaParams) -> (Option<u64>, f64) {
    let mut c = HaController::new(p).unwrap();
    let mut first = None;
    let mut late = 0.0_f64;
    for k in 1..=20 {
        run_iteration(plant, &mut c, k, &mut Noise::none(), 15.0, 0.06);
        let e = c.report().error;
        if first.is_none() && e < 0.01 {
            first = Some(k);
        }
        if k > 10 {
            late = late.max(e);
        }
    }
    (first, late)
}

#[test]
fn ha_converges_nominal_and_at_every_corner_within_10_iterations() {
    let mut cases: Vec<(String, TruePlant)> = vec![("nominal".into(), nominal("macro-testbed"))];
    for (s, d, g) in sign_corners(0.05, 0.20, 0.05) {
        cases.push((
            format!("stiff {s:+} damp {d:+} gain {g:+}"),
            scaled("macro-testbed", s, d, g),
        ));
    }
    let pre = preset("macro-testbed").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..8 {
        let p = TruePlant::from_spec(&pre, &UncertaintySpec::Corner(i), &mut rng).unwrap();
        cases.push((format!("plant-proc corner {i}"), p));
    }
    for i in 0..3 {
        let p = TruePlant::from_spec(&pre, &UncertaintySpec::Draw, &mut rng).unwrap();
        cases.push((format!("plant-proc draw {i} {:?}", p.deviations()), p));
    }
    for (name, plant) in &cases {
        let (first, late) = converge(plant, params());
        println!(
            "HA {name}: error < 0.01 first at iteration {first:?}; max error k=11..20 {late:.2e}"
        );
        assert!(first.is_some_and(|k| k <= 10), "{name}: {first:?}");
        assert!(late < 0.01, "{name}: drifted out ({late})");
    }
}

#[test]
fn ha_experiment_gain_is_slow() {
    // §3.3.4's experimental γd = 0.0002 read as γd/f_d: far slower (seed-reading.md).
    let p = HaParams {
        gamma_d_eff_s: 0.0002,
        ..params()
    };
    let (first, _) = converge(&nominal("macro-testbed"), p);
    assert!(first.is_none_or(|k| k > 10), "{first:?}");
}

#[test]
fn ha_schedule_follows_3_20() {
    let p = params();
    let s = p.schedule([0.002, 0.010, 0.001]);
    assert!(s.initial_on);
    let period = 1.0 / 150.0;
    assert_eq!(s.toggles_s[0], 0.002);
    assert_eq!(s.toggles_s[1], 0.010);
    assert!((s.toggles_s[2] - 0.011).abs() < 1e-15);
    assert!((s.toggles_s[3] - (0.010 + period)).abs() < 1e-15);
    // Off after t_N and on-time = τp + τd per started period (clipped at t_N).
    assert!(!s.final_level());
    let periods = ((0.05 - 0.010) / period).ceil() as usize;
    assert!((s.on_time(0.06) - (0.002 + periods as f64 * 0.001)).abs() < 1e-12);
    assert!(s.toggles_s.iter().all(|&t| t <= 0.05));
    // Degenerate: τd = 0 gives a single pulse; τs = τp merges nothing away.
    let s = p.schedule([0.002, 0.002, 0.0]);
    assert_eq!(s.toggles_s, vec![0.002]);
}

#[test]
fn ha_samples_and_measures() {
    let p = params();
    assert_eq!(p.sample_count(), 6);
    let m = HaMeasurement::from_samples(&[0.4, 0.45, 0.5, 0.52, 0.48, 0.5]);
    assert_eq!(m.y_p, 0.4);
    assert_eq!(m.y_s, 0.45);
    assert!((m.y_d - 0.5).abs() < 1e-15);
    assert!((m.error(0.5) - 0.1).abs() < 1e-15);
    assert!((m.cost(0.5) - (0.1 + 0.05 + 0.0) / 3.0).abs() < 1e-15);
    // (3.18) signs and (3.17) limits.
    let q = HaParams {
        max_change_p_s: 1e-4,
        ..p.clone()
    };
    let t = q.adapt([0.002, 0.010, 0.001], &m);
    assert!((t[0] - 0.0021).abs() < 1e-15, "clamped by δτp,max");
    assert!(
        (t[1] - (0.010 + 0.008 * 0.05)).abs() < 1e-15,
        "τs += γs (y_s − y_p)"
    );
    assert!((t[2] - 0.001).abs() < 1e-15);
}

#[test]
fn ha_sensing_off_after_convergence() {
    let p = HaParams {
        sensing_off: SensingOffParams {
            tolerance: 0.01,
            hold_iterations: 3,
            recheck_every: 5,
        },
        ..params()
    };
    let plant = nominal("macro-testbed");
    let mut c = HaController::new(p).unwrap();
    let mut measured = 0;
    for k in 1..=40 {
        let tr = run_iteration(&plant, &mut c, k, &mut Noise::none(), 15.0, 0.06);
        measured += tr.samples.len();
        assert_eq!(c.report().measurements as usize, tr.samples.len());
    }
    let st = c.stats();
    println!("HA sensing-off: {st:?}");
    assert!(c.converged());
    let at = st.converged_at.unwrap();
    assert!(at <= 10, "{at}");
    assert_eq!(st.measurements as usize, measured);
    // After convergence only every 5th open-loop iteration measures (6 samples each).
    let open = 40 - at;
    assert_eq!(st.rechecks, open / 5);
    assert_eq!(st.measured_iterations, at + open / 5);
    assert_eq!(st.recheck_failures, 0);
}

#[test]
fn ha_resumes_when_a_recheck_fails() {
    let p = HaParams {
        sensing_off: SensingOffParams {
            tolerance: 0.01,
            hold_iterations: 2,
            recheck_every: 2,
        },
        ..params()
    };
    let mut c = HaController::new(p).unwrap();
    let plant = nominal("macro-testbed");
    let mut k = 1;
    while !c.converged() {
        run_iteration(&plant, &mut c, k, &mut Noise::none(), 15.0, 0.06);
        k += 1;
        assert!(k < 30);
    }
    let tau = c.tau();
    // The plant changes (+5% gain): the next recheck fails and adaptation resumes.
    let changed = scaled("macro-testbed", 0.0, 0.0, 0.05);
    for _ in 0..2 {
        run_iteration(&changed, &mut c, k, &mut Noise::none(), 15.0, 0.06);
        k += 1;
    }
    assert_eq!(c.stats().recheck_failures, 1);
    assert!(!c.converged());
    assert_ne!(c.tau(), tau);
    for _ in 0..15 {
        run_iteration(&changed, &mut c, k, &mut Noise::none(), 15.0, 0.06);
        k += 1;
    }
    assert!(c.converged(), "re-converged on the changed plant");
}
