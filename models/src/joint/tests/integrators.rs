//! The adaptive solver against the exact path, and the linear reduction of the family.

use rand::SeedableRng;

use super::{SAA_INSTANTS, T_F, ha_instants, ha_samples, walk};
use crate::joint::{Deviations, TruePlant, UncertaintySpec, preset, simulate_on_off};

fn explicit(name: &str, d: Deviations) -> TruePlant {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    TruePlant::from_spec(
        &preset(name).unwrap(),
        &UncertaintySpec::Explicit(d),
        &mut rng,
    )
    .unwrap()
}

fn drawn(name: &str, seed: u64) -> TruePlant {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    TruePlant::from_spec(&preset(name).unwrap(), &UncertaintySpec::Draw, &mut rng).unwrap()
}

/// (name, initial level, instants, samples) of the two reference motions.
fn motions() -> Vec<(&'static str, bool, Vec<f64>, Vec<f64>)> {
    let dense: Vec<f64> = (1..=20).map(|i| i as f64 * 1e-4).collect();
    vec![
        ("mems-leg", false, SAA_INSTANTS.to_vec(), dense),
        ("macro-testbed", true, ha_instants(), ha_samples()),
    ]
}

#[test]
fn adaptive_matches_exact_on_linear_draws() {
    for (name, on, instants, samples) in motions() {
        for seed in 0..4 {
            let d = Deviations {
                hardening: 0.0,
                hysteresis: 0.0,
                ..drawn(name, seed).deviations()
            };
            let plant = explicit(name, d);
            assert!(plant.is_linear());
            let exact = walk(&plant, on, &instants, &samples, TruePlant::advance_exact);
            let rk = walk(&plant, on, &instants, &samples, TruePlant::advance_adaptive);
            let scale = plant.model().static_gain();
            for (e, r) in exact.iter().zip(&rk) {
                assert!(
                    (e - r).abs() < 1e-9 * scale,
                    "{name} seed {seed}: {e} vs {r}"
                );
            }
        }
    }
}

#[test]
fn zero_smooth_terms_reduce_to_the_exact_linear_path() {
    let d = Deviations {
        hardening: 0.0,
        hysteresis: 0.0,
        ..drawn("mems-leg", 11).deviations()
    };
    assert_ne!(d.stiffness, 0.0);
    let plant = explicit("mems-leg", d);
    assert!(plant.is_linear());
    let t = plant.terms().unwrap();
    assert_eq!((t.kappa, t.eta), (0.0, 0.0));
    // `advance` takes the exact path: bit-identical to `advance_exact`.
    let a = walk(&plant, false, &SAA_INSTANTS, &[T_F], TruePlant::advance);
    let b = walk(
        &plant,
        false,
        &SAA_INSTANTS,
        &[T_F],
        TruePlant::advance_exact,
    );
    assert_eq!(a[0].to_bits(), b[0].to_bits());
    // And it is the linear model with A, B perturbed by k, c, g, computed by hand.
    let m = plant.model();
    let x = nalgebra::DVector::from_column_slice(&[0.13, -71.0]);
    for u in [0.0, 1.0] {
        let f = plant.vector_field(&x, u);
        let hand = (m.a[(1, 0)] - t.k + t.g * u) * x[0] + (m.a[(1, 1)] - t.c) * x[1] + m.b[1] * u;
        assert_eq!(f[1].to_bits(), hand.to_bits());
        assert_eq!(f[0], x[1]);
    }
}

#[test]
fn nominal_is_the_zero_member() {
    let nominal = TruePlant::nominal(&preset("mems-leg").unwrap());
    let zero = explicit("mems-leg", Deviations::ZERO);
    let a = simulate_on_off(&nominal, false, &SAA_INSTANTS, &[T_F])[0];
    let b = simulate_on_off(&zero, false, &SAA_INSTANTS, &[T_F])[0];
    assert_eq!(a.to_bits(), b.to_bits());
    assert!(nominal.is_linear() && nominal.terms().is_none());
}

#[test]
fn small_smooth_terms_perturb_continuously() {
    let lin = simulate_on_off(
        &explicit("mems-leg", Deviations::ZERO),
        false,
        &SAA_INSTANTS,
        &[T_F],
    )[0];
    let mut last = 0.0;
    for eps in [1e-6, 1e-4, 1e-2, 1.0] {
        let d = Deviations {
            hardening: eps,
            hysteresis: eps,
            ..Deviations::ZERO
        };
        let plant = explicit("mems-leg", d);
        assert!(!plant.is_linear());
        let diff = (simulate_on_off(&plant, false, &SAA_INSTANTS, &[T_F])[0] - lin).abs();
        // The response moves roughly in proportion to the size of the terms.
        assert!(diff < 0.05 * eps + 1e-9, "eps {eps}: {diff}");
        assert!(diff > last, "eps {eps}: {diff} <= {last}");
        last = diff;
    }
}

#[test]
fn nonlinear_solution_is_independent_of_how_time_is_split() {
    let plant = explicit(
        "macro-testbed",
        Deviations {
            hardening: 0.8,
            hysteresis: -0.6,
            ..Deviations::ZERO
        },
    );
    let whole = simulate_on_off(&plant, true, &ha_instants(), &ha_samples());
    let fine: Vec<f64> = (1..=500).map(|i| i as f64 * 1e-4).collect();
    let split = simulate_on_off(&plant, true, &ha_instants(), &fine);
    for (n, y) in whole.iter().enumerate() {
        // Sample n is at 8.3 ms·(n+1); the fine grid has it only approximately, so compare by
        // re-sampling exactly there with the extra split points in place.
        let mut times = fine.clone();
        times.push(ha_samples()[n]);
        let y_split = *simulate_on_off(&plant, true, &ha_instants(), &times)
            .last()
            .unwrap();
        assert!((y - y_split).abs() < 1e-9, "sample {n}: {y} vs {y_split}");
    }
    assert_eq!(split.len(), 500);
}

#[test]
fn cloned_state_replays_bit_for_bit() {
    let plant = explicit(
        "mems-leg",
        Deviations {
            hardening: 0.5,
            hysteresis: 0.5,
            ..Deviations::ZERO
        },
    );
    let mut s = plant.rest_state();
    plant.advance(&mut s, 1.0, 0.7e-3);
    let mut copy = s.clone();
    plant.advance(&mut s, 0.0, 0.6e-3);
    plant.advance(&mut copy, 0.0, 0.6e-3);
    assert_eq!(s, copy);
    assert!(
        s.x.iter()
            .zip(copy.x.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}

/// A state reset in place behaves as a fresh rest state, bit for bit, on the adaptive path
/// (whose step-size hint the reset must forget) and on the exact one.
#[test]
fn a_state_reset_to_rest_replays_a_fresh_one() {
    let smooth = Deviations {
        hardening: 0.5,
        hysteresis: 0.5,
        ..Deviations::ZERO
    };
    for plant in [
        explicit("mems-leg", smooth),
        explicit("mems-leg", Deviations::ZERO),
    ] {
        let mut used = plant.rest_state();
        plant.advance(&mut used, 1.0, 0.9e-3);
        plant.advance(&mut used, 0.0, 0.4e-3);
        used.reset_to_rest();
        assert_eq!(used.x, plant.rest_state().x);
        let mut fresh = plant.rest_state();
        for (u, dt) in [(1.0, 0.7e-3), (0.0, 0.6e-3), (1.0, 1.3e-3)] {
            plant.advance(&mut used, u, dt);
            plant.advance(&mut fresh, u, dt);
        }
        assert_eq!(used, fresh);
        assert!(
            used.x
                .iter()
                .zip(fresh.x.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
}
