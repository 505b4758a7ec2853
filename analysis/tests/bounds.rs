//! Tests of Δ (3.25b) and Δ_DT/Δ_IC (3.26)/(3.27).
mod common;

use analysis::ha_region::ha_instants;
use analysis::{BoundAnalyzer, BoundModel, OnOffSchedule, Solver, TimeGrid};
use models::joint::{LinearModel, TruePlant, UncertaintySpec, preset, simulate_on_off};
use nalgebra::{DMatrix, DVector, RowDVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TS: f64 = 0.0083;

fn macro_analyzer(factor: f64) -> BoundAnalyzer {
    let p = preset("macro-testbed").unwrap();
    let grid = TimeGrid::new(TS / 83.0, 6.0 * TS).unwrap();
    BoundAnalyzer::new(BoundModel::from_preset(&p).scaled(factor), grid)
}

fn ha_schedule(tau: [f64; 3]) -> OnOffSchedule {
    let instants: Vec<f64> = ha_instants(tau, 150.0, 200)
        .into_iter()
        .take_while(|t| *t < 6.0 * TS)
        .collect();
    OnOffSchedule {
        initial_on: true,
        instants_s: instants,
    }
}

const TAU: [f64; 3] = [0.002, 0.010, 0.001];

#[test]
fn zero_bounds_give_zero_delta() {
    let an = macro_analyzer(0.0);
    let s = ha_schedule(TAU);
    let traj = an.trajectory(&s).unwrap();
    for solver in [Solver::March, Solver::default()] {
        let d = an.error_bound(&traj, solver);
        assert!(d.delta.iter().all(|v| *v == 0.0), "{solver:?}");
    }
    let mut s1 = s.clone();
    s1.instants_s[0] += 50e-6;
    let t1 = an.trajectory(&s1).unwrap();
    let d1 = an.error_bound(&t1, Solver::March);
    let cb = an.change_bound(&s, &traj, &s1, &t1, &d1).unwrap();
    for n in 1..=6 {
        let c = cb.at_sample(&an, n as f64 * TS).unwrap();
        assert_eq!((c.dt, c.ic), (0.0, 0.0));
    }
}

#[test]
fn delta_starts_at_zero_and_grows_with_the_bounds() {
    let s = ha_schedule(TAU);
    let mut prev: Option<Vec<f64>> = None;
    for factor in [0.25, 0.5, 1.0, 2.0] {
        let an = macro_analyzer(factor);
        let traj = an.trajectory(&s).unwrap();
        let d = an.error_bound(&traj, Solver::March);
        assert_eq!(d.at(0), &[0.0, 0.0]);
        assert!(d.delta.iter().all(|v| v.is_finite() && *v >= 0.0));
        if let Some(p) = &prev {
            assert!(p.iter().zip(&d.delta).all(|(a, b)| b >= a));
            assert!(d.delta.last() > p.last(), "strictly larger at the end");
        }
        prev = Some(d.delta);
    }
}

#[test]
fn fixed_point_iteration_reaches_the_marched_solution() {
    let an = macro_analyzer(1.0);
    let traj = an.trajectory(&ha_schedule(TAU)).unwrap();
    let fp = an.error_bound(&traj, Solver::default());
    let mar = an.error_bound(&traj, Solver::March);
    assert!(
        fp.iterations > 2 && fp.iterations < 1000,
        "{}",
        fp.iterations
    );
    let scale = mar.delta.iter().fold(0.0_f64, |a, b| a.max(*b));
    for (a, b) in fp.delta.iter().zip(&mar.delta) {
        assert!((a - b).abs() <= 1e-9 * scale, "{a} vs {b}");
    }
}

#[test]
fn scalar_case_matches_closed_form() {
    // ẋ = −a x + b u, u = 1, |f_xb| ≤ c|x|: (3.25b) is Δ' = (c − a)Δ + c|x| with x = (b/a)(1 − e^{−at}),
    // Δ = c(b/a)[(e^{λt} − 1)/λ − (e^{λt} − e^{−at})/c], λ = c − a.
    let (a, b, c) = (50.0, 30.0, 5.0);
    let model = LinearModel::new(
        DMatrix::from_element(1, 1, -a),
        DVector::from_element(1, b),
        RowDVector::from_element(1, 1.0),
    )
    .unwrap();
    let bm = BoundModel::new(model, DMatrix::from_element(1, 1, c), DMatrix::zeros(1, 1)).unwrap();
    let grid = TimeGrid::new(1e-4, 0.1).unwrap();
    let an = BoundAnalyzer::new(bm, grid);
    let s = OnOffSchedule {
        initial_on: true,
        instants_s: vec![],
    };
    let d = an.error_bound(&an.trajectory(&s).unwrap(), Solver::March);
    let l = c - a;
    for j in [10, 100, 500, 1000] {
        let t = grid.time(j);
        let exact =
            c * (b / a) * (((l * t).exp() - 1.0) / l - ((l * t).exp() - (-a * t).exp()) / c);
        assert!(
            d.at(j)[0] >= exact && d.at(j)[0] - exact <= 1e-2 * exact,
            "t={t}: {} vs {exact}",
            d.at(j)[0]
        );
    }
}

fn true_outputs(spec: UncertaintySpec, seed: u64, s: &OnOffSchedule, t: &[f64]) -> Vec<f64> {
    let p = preset("macro-testbed").unwrap();
    let plant = TruePlant::from_spec(&p, &spec, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
    simulate_on_off(&plant, s.initial_on, &s.instants_s, t)
}

#[test]
fn bound_contains_true_plant_responses() {
    let an = macro_analyzer(1.0);
    let samples: Vec<f64> = (1..=6).map(|n| n as f64 * TS).collect();
    for tau in [TAU, [0.003, 0.0125, 0.004], [0.006, 0.015, 0.0005]] {
        let s = ha_schedule(tau);
        let traj = an.trajectory(&s).unwrap();
        let d = an.error_bound(&traj, Solver::March);
        let nominal = true_outputs(UncertaintySpec::None, 0, &s, &samples);
        for (spec, seed) in common::family_specs() {
            let y = true_outputs(spec, seed, &s, &samples);
            for (n, t) in samples.iter().enumerate() {
                let j = an.grid().node_of(*t).unwrap();
                let err = (y[n] - nominal[n]).abs();
                let bound = an.output_bound(d.at(j));
                assert!(
                    err <= bound,
                    "{tau:?} {spec:?} t={t}: |e|={err} > CΔ={bound}"
                );
            }
        }
    }
}

#[test]
fn change_bound_contains_true_change_of_response() {
    let an = macro_analyzer(1.0);
    let samples: Vec<f64> = (1..=6).map(|n| n as f64 * TS).collect();
    for (row, shift) in [
        (0, 100e-6),
        (1, 10e-6),
        (2, 100e-6),
        (0, -100e-6),
        (2, -50e-6),
    ] {
        let s = ha_schedule(TAU);
        let mut tau1 = TAU;
        tau1[row] += shift;
        let mut s1 = OnOffSchedule {
            initial_on: true,
            instants_s: ha_instants(tau1, 150.0, s.instants_s.len()),
        };
        s1.instants_s.truncate(s.instants_s.len());
        let (t0, t1) = (an.trajectory(&s).unwrap(), an.trajectory(&s1).unwrap());
        let d1 = an.error_bound(&t1, Solver::March);
        let cb = an.change_bound(&s, &t0, &s1, &t1, &d1).unwrap();
        let z0 = true_outputs(UncertaintySpec::None, 0, &s, &samples);
        let z1 = true_outputs(UncertaintySpec::None, 0, &s1, &samples);
        for (spec, seed) in common::family_specs() {
            let y0 = true_outputs(spec, seed, &s, &samples);
            let y1 = true_outputs(spec, seed, &s1, &samples);
            for (n, t) in samples.iter().enumerate() {
                let c = cb.at_sample(&an, *t).unwrap();
                let err = ((y1[n] - y0[n]) - (z1[n] - z0[n])).abs();
                assert!(
                    err <= c.dt + c.ic,
                    "row {row} δ={shift} {spec:?} t={t}: {err} > {} + {}",
                    c.dt,
                    c.ic
                );
            }
        }
    }
}

#[test]
fn mismatched_schedules_are_rejected() {
    let an = macro_analyzer(1.0);
    let s = ha_schedule(TAU);
    let mut s1 = s.clone();
    s1.instants_s.pop();
    let (t0, t1) = (an.trajectory(&s).unwrap(), an.trajectory(&s1).unwrap());
    let d1 = an.error_bound(&t1, Solver::March);
    assert!(an.change_bound(&s, &t0, &s1, &t1, &d1).is_err());
}
