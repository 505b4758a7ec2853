//! Property tests: every member of the family respects (3.3)/(3.4) and keeps the equilibria (3.7).

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::SeedableRng;

use crate::joint::{
    Deviations, JointPreset, PRESET_NAMES, TruePlant, UncertaintySpec, limits, preset,
};

/// Rounding allowance of a bound check: relative 1e-12 plus a tiny absolute floor.
fn within(value: f64, bound: f64) -> bool {
    value <= bound * (1.0 + 1e-12) + 1e-300
}

/// |v| ≤ C |w| elementwise.
fn bounded(v: &DVector<f64>, c: &DMatrix<f64>, w: &DVector<f64>) -> bool {
    let rhs = c * w.abs();
    v.iter().zip(rhs.iter()).all(|(l, r)| within(l.abs(), *r))
}

/// A fraction in [-1, 1] that hits the ends and zero often.
fn fraction() -> impl Strategy<Value = f64> {
    prop_oneof![Just(-1.0), Just(0.0), Just(1.0), -1.0..=1.0f64]
}

/// A state coordinate spanning many decades either side of `scale`, and exact zero.
fn coordinate(scale: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        (-6.0..3.0f64, any::<bool>()).prop_map(move |(e, neg)| {
            let v = scale * 10f64.powf(e);
            if neg { -v } else { v }
        })
    ]
}

fn plant(p: &JointPreset, f: [f64; 5]) -> TruePlant {
    let l = limits(p).unwrap();
    let d = Deviations {
        stiffness: f[0] * l.stiffness,
        damping: f[1] * l.damping,
        gain: f[2] * l.gain,
        hardening: f[3],
        hysteresis: f[4],
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    TruePlant::from_spec(p, &UncertaintySpec::Explicit(d), &mut rng).unwrap()
}

/// f_xb(x) and f_u(x) of a drawn plant.
fn f_parts(pl: &TruePlant, x: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
    let t = pl.terms().unwrap();
    let x = [x[0], x[1]];
    (
        DVector::from_row_slice(&t.f_xb(x)),
        DVector::from_row_slice(&t.f_u(x)),
    )
}

fn preset_and_state() -> impl Strategy<Value = (usize, [f64; 5], [f64; 4], f64)> {
    (0..PRESET_NAMES.len()).prop_flat_map(|i| {
        let p = preset(PRESET_NAMES[i]).unwrap();
        let (x_ref, v_ref) = {
            let t = plant(&p, [0.0, 0.0, 0.0, 1.0, 1.0]);
            let t = t.terms().unwrap();
            (t.x_ref, t.v_ref)
        };
        (
            Just(i),
            [fraction(), fraction(), fraction(), fraction(), fraction()],
            [
                coordinate(x_ref),
                coordinate(v_ref),
                coordinate(x_ref),
                coordinate(v_ref),
            ],
            0.0..=1.0f64,
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    /// (3.4) |f| ≤ C|x| and (3.3) |f(x) − f(y)| ≤ C′|x − y| at sampled states, and the field the
    /// solver integrates at input u is (3.2) with these f.
    #[test]
    fn family_respects_bounds((i, f, s, u) in preset_and_state()) {
        let p = preset(PRESET_NAMES[i]).unwrap();
        let pl = plant(&p, f);
        let (x, y) = (DVector::from_column_slice(&s[..2]), DVector::from_column_slice(&s[2..]));
        let ((fx, ux), (fy, uy)) = (f_parts(&pl, &x), f_parts(&pl, &y));
        let b = &p.bounds;
        prop_assert!(bounded(&fx, &b.c_xb, &x), "C_xb: f={fx:?} x={x:?}");
        prop_assert!(bounded(&ux, &b.c_u, &x), "C_u: f={ux:?} x={x:?}");
        prop_assert!(bounded(&(&fx - &fy), &b.c_xb_prime, &(&x - &y)), "C_xb'");
        prop_assert!(bounded(&(&ux - &uy), &b.c_u_prime, &(&x - &y)), "C_u'");
        // The field the solver integrates is (3.2) built from exactly these f_xb, f_u.
        let model = &p.model;
        let expected = &model.a * &x + &model.b * u + &fx + &ux * u;
        let scale = (&model.a.abs() * x.abs() + model.b.abs()).amax();
        let got = pl.vector_field(&x, u);
        prop_assert!((&got - &expected).amax() <= 1e-14 * scale, "{got:?} vs {expected:?}");
    }

    /// (3.7): l0(0) = 0, and at x2 = 0 the force ẋ2 is strictly decreasing in x1 for u ∈ {0, 1},
    /// so each level has exactly one equilibrium.
    #[test]
    fn equilibria_are_unique((i, f, s, _u) in preset_and_state()) {
        let pl = plant(&preset(PRESET_NAMES[i]).unwrap(), f);
        prop_assert_eq!(pl.vector_field(&DVector::zeros(2), 0.0), DVector::zeros(2));
        let (x1, y1) = (s[0].min(s[2]), s[0].max(s[2]));
        if x1 == y1 {
            return Ok(());
        }
        for u in [0.0, 1.0] {
            let force = |v: f64| pl.vector_field(&DVector::from_column_slice(&[v, 0.0]), u)[1];
            prop_assert!(force(x1) > force(y1), "u={} {} {}", u, x1, y1);
        }
    }
}

#[test]
fn on_equilibrium_is_stationary() {
    // Bisection on the monotone force of `equilibria_are_unique` finds r_eq; the field vanishes
    // there and r_eq moves with the gain deviation as documented: b(1 + gain) at x1 = b/a1.
    let p = preset("mems-leg").unwrap();
    for f in [
        [1.0, 0.0, 1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0, -1.0, 1.0],
        [0.3, -0.2, 0.5, 0.7, 0.9],
    ] {
        let pl = plant(&p, f);
        let force = |v: f64| pl.vector_field(&DVector::from_column_slice(&[v, 0.0]), 1.0)[1];
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if force(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        let r_eq = 0.5 * (lo + hi);
        let nominal = p.model.static_gain();
        assert!(
            (r_eq - nominal).abs() < 0.04 * nominal,
            "{r_eq} vs {nominal}"
        );
        assert!(force(r_eq).abs() < 1e-6 * p.model.b[1]);
    }
    let gain_only = plant(&p, [0.0, 0.0, 1.0, 0.0, 0.0]);
    let x_full = DVector::from_column_slice(&[p.model.static_gain(), 0.0]);
    let actuation =
        gain_only.vector_field(&x_full, 1.0)[1] - gain_only.vector_field(&x_full, 0.0)[1];
    let l = limits(&p).unwrap();
    assert!((actuation / p.model.b[1] - (1.0 + l.gain)).abs() < 1e-12);
}
