//! LQG (§5.1): gains against an independent solution, closed-loop stability, and the tuned
//! presets' accuracy; the paper's weights are reported.
mod common;

use common::*;
use controllers::api::{JointController, Program};
use controllers::lqg::{LqgController, LqgParams, LqgPreset, NominalModel, zoh};
use controllers::riccati::spectral_radius;
use nalgebra::{DMatrix, DVector};

const TS: f64 = 1e-3;

/// Exact ZOH of ẍ = −k x − d ẋ + b u by the closed-form underdamped solution (independent of
/// the library's matrix exponential).
fn zoh_analytic(m: &NominalModel, ts: f64) -> (DMatrix<f64>, DVector<f64>) {
    let (k, d, b) = (-m.a[(1, 0)], -m.a[(1, 1)], m.b[1]);
    let s = -d / 2.0;
    let w = (k - s * s).sqrt();
    let (e, c, sn) = ((s * ts).exp(), (w * ts).cos(), (w * ts).sin());
    let a = &m.a;
    let i = DMatrix::<f64>::identity(2, 2);
    let ad = (&i * c + (a - &i * s) * (sn / w)) * e;
    let bd = a.clone().try_inverse().unwrap() * (&ad - &i) * DVector::from_vec(vec![0.0, b]);
    (ad, bd)
}

/// Riccati difference equation iterated to a fixed point (independent of the SDA solver).
fn iterate_dare(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: f64) -> DMatrix<f64> {
    let mut x = q.clone();
    for it in 0..5_000_000 {
        let s = r + (b.transpose() * &x * b)[(0, 0)];
        let next =
            a.transpose() * &x * a - a.transpose() * &x * b * (b.transpose() * &x * a) / s + q;
        let change = (&next - &x).norm();
        x = next;
        if change <= 1e-15 * x.norm().max(1e-300) && it > 10 {
            return x;
        }
    }
    panic!("Riccati difference equation did not converge");
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let n = b.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
        / n
}

const PRESETS: [(LqgPreset, &str); 4] = [
    (LqgPreset::PaperMacroTestbed, "macro-testbed"),
    (LqgPreset::PaperMemsLeg, "mems-leg"),
    (LqgPreset::TunedMacroTestbed, "macro-testbed"),
    (LqgPreset::TunedMemsLeg, "mems-leg"),
];

#[test]
fn zoh_matches_the_closed_form() {
    for name in ["macro-testbed", "mems-leg"] {
        let m = nominal_model(name);
        let (ad, bd) = zoh(&m.a, &m.b, TS);
        let (ad2, bd2) = zoh_analytic(&m, TS);
        assert!(rel(ad.as_slice(), ad2.as_slice()) < 1e-11, "{name} A_d");
        assert!(rel(bd.as_slice(), bd2.as_slice()) < 1e-11, "{name} B_d");
    }
}

#[test]
fn gains_match_an_independent_riccati_solution_and_loops_are_stable() {
    for (preset, name) in PRESETS {
        let m = nominal_model(name);
        let c = LqgController::new(LqgParams::with_preset(preset), &m).unwrap();
        let d = c.design();
        let w = &d.weights;
        let (ad, bd) = zoh_analytic(&m, TS);
        let bm = DMatrix::from_column_slice(2, 1, bd.as_slice());
        // LQR: K = (R + BᵀXB)⁻¹ BᵀXA.
        let x = iterate_dare(
            &ad,
            &bm,
            &DMatrix::from_diagonal(&DVector::from_vec(w.q_x.clone())),
            w.r_u,
        );
        let k_ref = (bm.transpose() * &x * &ad) / (w.r_u + (bm.transpose() * &x * &bm)[(0, 0)]);
        let k_rel = rel(&c.lqr_gain(), k_ref.as_slice());
        // Kalman (filter form): L = P Cᵀ (C P Cᵀ + R)⁻¹ on the (augmented) estimator model.
        let aug = w.q_dist > 0.0;
        let ne = if aug { 3 } else { 2 };
        let mut ae = DMatrix::<f64>::zeros(ne, ne);
        ae.view_mut((0, 0), (2, 2)).copy_from(&ad);
        let mut qe = DMatrix::<f64>::zeros(ne, ne);
        qe.view_mut((0, 0), (2, 2))
            .copy_from(&(&bm * bm.transpose() * w.q_k));
        if aug {
            ae.view_mut((0, 2), (2, 1)).copy_from(&bm);
            ae[(2, 2)] = 1.0;
            qe[(2, 2)] = w.q_dist;
        }
        let mut ce = DMatrix::<f64>::zeros(ne, 1);
        ce[(0, 0)] = 1.0;
        let p = iterate_dare(&ae.transpose(), &ce, &qe, w.r_k);
        let l_ref = &p * &ce / ((ce.transpose() * &p * &ce)[(0, 0)] + w.r_k);
        let l_rel = if l_ref.norm() == 0.0 {
            c.kalman_gain().iter().map(|x| x.abs()).fold(0.0, f64::max)
        } else {
            rel(&c.kalman_gain(), l_ref.as_slice())
        };
        // Closed loops: controller, estimator, and the whole LQG loop (plant + estimator).
        let (rc, re) = d.closed_loop_radii();
        let kd = DMatrix::from_row_slice(1, 2, &c.lqr_gain());
        let lv = DMatrix::from_column_slice(ne, 1, &c.kalman_gain());
        // State [x; z⁻]; u = −K_x (z − x_ss) − d̂ (+ constants), z = z⁻ + L (C x − Cₑ z⁻).
        let mut g = DMatrix::<f64>::zeros(ne, ne); // u = g_row · z
        g.view_mut((0, 0), (1, 2)).copy_from(&(-&kd));
        if aug {
            g[(0, 2)] = -1.0;
        }
        let gz = g.row(0).into_owned();
        let i_lc = DMatrix::<f64>::identity(ne, ne) - &lv * ce.transpose();
        let mut full = DMatrix::<f64>::zeros(2 + ne, 2 + ne);
        // z = i_lc z⁻ + L C x; u = gz·z.
        let z_from_x = &lv * ce.view((0, 0), (2, 1)).transpose();
        let u_from_x = &gz * &z_from_x;
        let u_from_zp = &gz * &i_lc;
        full.view_mut((0, 0), (2, 2))
            .copy_from(&(&ad + &bm * &u_from_x));
        full.view_mut((0, 2), (2, ne))
            .copy_from(&(&bm * &u_from_zp));
        let mut be = DMatrix::<f64>::zeros(ne, 1);
        be.view_mut((0, 0), (2, 1)).copy_from(&bm);
        full.view_mut((2, 0), (ne, 2))
            .copy_from(&(&ae * &z_from_x + &be * &u_from_x));
        full.view_mut((2, 2), (ne, ne))
            .copy_from(&(&ae * &i_lc + &be * &u_from_zp));
        let rf = spectral_radius(&full);
        println!(
            "LQG {preset:?}: K = {:?} (rel. diff {k_rel:.1e}), L = {:?} (rel. diff {l_rel:.1e}); \
             radii: A−BK {rc:.6}, estimator {re:.6}, full loop {rf:.6}",
            c.lqr_gain(),
            c.kalman_gain()
        );
        assert!(k_rel < 1e-8, "{preset:?} K");
        assert!(l_rel < 1e-8, "{preset:?} L");
        assert!(rc < 1.0 && re < 1.0 && rf < 1.0, "{preset:?} unstable");
    }
}

/// max |y − r| and RMS(y − r) (noise-free y) over the second half of the window.
fn step<P: Plant>(plant: &P, p: &LqgParams, m: &NominalModel, noise: &mut Noise) -> (f64, f64) {
    let mut c = LqgController::new(p.clone(), m).unwrap();
    let tr = run_iteration(plant, &mut c, 1, noise, m.u_max_v, p.window_s);
    let n = tr.samples.len();
    assert_eq!(n as u32, p.sample_count());
    let late = &tr.samples[n / 2..];
    let tail = late.iter().map(|s| (s.1 - p.r).abs()).fold(0.0, f64::max);
    let rms = (late.iter().map(|s| (s.1 - p.r).powi(2)).sum::<f64>() / late.len() as f64).sqrt();
    assert!(
        c.recorded_volts()
            .iter()
            .all(|&v| (0.0..=m.u_max_v).contains(&v))
    );
    (tail, rms)
}

#[test]
fn tuned_presets_hold_within_4_percent_of_the_maximum_angle() {
    // (preset, paper preset, r, window): macro r 0.4 over 50 ms (§5.2.1); MEMS r 0.15 rad over
    // 20 ms (r = 0.3 exceeds the DC gain 0.2255 rad and cannot be held).
    for (tuned, paper, name, r, window) in [
        (
            LqgPreset::TunedMacroTestbed,
            LqgPreset::PaperMacroTestbed,
            "macro-testbed",
            0.4,
            0.05,
        ),
        (
            LqgPreset::TunedMemsLeg,
            LqgPreset::PaperMemsLeg,
            "mems-leg",
            0.15,
            0.02,
        ),
    ] {
        let m = nominal_model(name);
        let dc = LqgController::new(LqgParams::with_preset(tuned), &m)
            .unwrap()
            .design()
            .dc_gain;
        let bound = 0.04 * dc;
        let mk = |pr| LqgParams {
            r,
            window_s: window,
            ..LqgParams::with_preset(pr)
        };
        let mut cases = vec![(0.0, 0.0, 0.0)];
        cases.extend(sign_corners(0.10, 0.20, 0.10));
        let mut worst: f64 = 0.0;
        let mut worst_paper: f64 = 0.0;
        for (s, d, g) in cases {
            let plant = scaled(name, s, d, g);
            let (e, _) = step(&plant, &mk(tuned), &m, &mut Noise::none());
            worst = worst.max(e);
            worst_paper = worst_paper.max(step(&plant, &mk(paper), &m, &mut Noise::none()).0);
        }
        let mut noisy = Vec::new();
        for seed in 0..20 {
            noisy.push(step(&nominal(name), &mk(tuned), &m, &mut Noise::new(seed, 0.01)).1);
        }
        let noisy_med = percentile(&noisy, 0.5);
        println!(
            "LQG {name}: 4% of the maximum angle (DC gain {dc:.4}) = {bound:.4}; tuned worst late error over \
             nominal + 8 corners {worst:.4}, late RMS with N(0, 0.01²) noise (median of 20) {noisy_med:.4}; paper weights worst {worst_paper:.4}"
        );
        assert!(worst <= bound, "{name} tuned: {worst}");
        assert!(noisy_med <= bound, "{name} tuned with noise: {noisy_med}");
        assert!(
            worst_paper > bound,
            "paper weights are expected to fail in SI units"
        );
    }
}

#[test]
fn lqg_program_and_sample_plan() {
    let m = nominal_model("macro-testbed");
    let p = LqgParams::with_preset(LqgPreset::TunedMacroTestbed);
    let mut c = LqgController::new(p.clone(), &m).unwrap();
    let plan = c.begin_iteration(1);
    assert_eq!(plan.samples.first_ns, 0);
    assert_eq!(plan.samples.period_ns, 1_000_000);
    assert_eq!(plan.samples.count, 51, "0, 1 ms, …, 50 ms");
    let n = plan.samples.count;
    for i in 0..n {
        let prog = c.on_sample(i, plan.samples.offset_ns(i), 0.0);
        let Program::Analog { volts } = prog else {
            panic!("{prog:?}")
        };
        assert!((0.0..=15.0).contains(&volts));
        if i + 1 == n {
            assert_eq!(volts, 0.0, "input off at the end of the window");
        }
    }
    let rep = c.report();
    assert_eq!(rep.measurements, n);
    assert!((rep.error - 0.4).abs() < 1e-12);
    assert!(c.schedule_s().is_empty());
}

#[test]
fn lqg_replays_the_first_iteration_open_loop() {
    let m = nominal_model("macro-testbed");
    let p = LqgParams {
        replay_after_first: true,
        ..LqgParams::with_preset(LqgPreset::TunedMacroTestbed)
    };
    let plant = nominal("macro-testbed");
    let mut c = LqgController::new(p.clone(), &m).unwrap();
    let t1 = run_iteration(&plant, &mut c, 1, &mut Noise::new(1, 0.01), m.u_max_v, 0.05);
    let rec = c.recorded_volts().to_vec();
    assert_eq!(rec.len(), 50);
    let t2 = run_iteration(&plant, &mut c, 2, &mut Noise::new(2, 0.01), m.u_max_v, 0.05);
    assert!(!c.report().sensing_on);
    assert_eq!(c.report().measurements, 0);
    assert_eq!(c.recorded_volts(), &rec[..]);
    // Same voltages, same (noise-free) motion.
    for (a, b) in t1.samples.iter().zip(&t2.samples) {
        assert!((a.1 - b.1).abs() < 1e-12);
    }
}

#[test]
fn lqg_deterministic() {
    let m = nominal_model("mems-leg");
    let p = LqgParams {
        r: 0.15,
        window_s: 0.02,
        ..LqgParams::with_preset(LqgPreset::TunedMemsLeg)
    };
    let run = || {
        let mut c = LqgController::new(p.clone(), &m).unwrap();
        run_iteration(
            &nominal("mems-leg"),
            &mut c,
            1,
            &mut Noise::new(5, 0.01),
            20.0,
            0.02,
        );
        c.recorded_volts()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}
