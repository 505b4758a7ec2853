//! Bad inputs: no-ops and errors at the API boundary, never a panic mid-step.

use rand::SeedableRng;

use super::{SAA_INSTANTS, T_F, nominal};
use crate::joint::{
    Deviations, ModelError, ScheduleError, TruePlant, UncertaintySpec, limits, preset,
    simulate_on_off, validate_schedule,
};

#[test]
fn advance_ignores_non_positive_or_non_finite_spans() {
    for plant in [
        nominal("mems-leg"),
        TruePlant::from_spec(
            &preset("mems-leg").unwrap(),
            &UncertaintySpec::Explicit(Deviations {
                hardening: 1.0,
                ..Deviations::ZERO
            }),
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(0),
        )
        .unwrap(),
    ] {
        let mut s = plant.rest_state();
        plant.advance(&mut s, 1.0, 0.3e-3);
        let before = s.clone();
        for (u, dt) in [
            (1.0, 0.0),
            (1.0, -1e-3),
            (1.0, f64::NAN),
            (1.0, f64::INFINITY),
            (f64::NAN, 1e-3),
        ] {
            plant.advance(&mut s, u, dt);
            assert_eq!(s, before, "u={u} dt={dt}");
        }
    }
}

#[test]
fn simulate_on_off_is_panic_free_on_bad_schedules() {
    let plant = nominal("mems-leg");
    let good = simulate_on_off(&plant, false, &SAA_INSTANTS, &[T_F])[0];
    // A NaN instant is never reached: it and later instants are ignored.
    let nan = simulate_on_off(&plant, false, &[0.5e-3, 0.89e-3, f64::NAN, 1.27e-3], &[T_F])[0];
    let truncated = simulate_on_off(&plant, false, &[0.5e-3, 0.89e-3], &[T_F])[0];
    assert_eq!(nan.to_bits(), truncated.to_bits());
    // An instant before the previous one toggles at the previous one's time.
    let back = simulate_on_off(&plant, false, &[0.5e-3, 0.89e-3, 0.6e-3], &[T_F])[0];
    let coincident = simulate_on_off(&plant, false, &[0.5e-3, 0.89e-3, 0.89e-3], &[T_F])[0];
    assert_eq!(back.to_bits(), coincident.to_bits());
    // Bad sample times give NaN, the others are unaffected.
    let y = simulate_on_off(
        &plant,
        false,
        &SAA_INSTANTS,
        &[f64::NAN, T_F, -1.0, f64::INFINITY],
    );
    assert!(y[0].is_nan() && y[2].is_nan() && y[3].is_nan());
    assert_eq!(y[1].to_bits(), good.to_bits());
    assert!(simulate_on_off(&plant, false, &[], &[]).is_empty());
}

#[test]
fn schedule_validation_names_argument_and_range() {
    assert!(validate_schedule(&SAA_INSTANTS, &[T_F, 0.0]).is_ok());
    let e = validate_schedule(&[0.1, f64::INFINITY], &[]).unwrap_err();
    assert_eq!(
        e,
        ScheduleError::InstantNotFinite {
            index: 1,
            value: f64::INFINITY
        }
    );
    let e = validate_schedule(&[0.2, 0.1], &[]).unwrap_err();
    assert!(
        e.to_string()
            .contains("instants[1] = 0.1 s is before instants[0] = 0.2 s"),
        "{e}"
    );
    let e = validate_schedule(&[], &[f64::NAN]).unwrap_err();
    assert!(
        e.to_string().contains("samples[0]") && e.to_string().contains(">= 0"),
        "{e}"
    );
}

#[test]
fn explicit_deviations_outside_the_bounds_are_refused() {
    let p = preset("macro-testbed").unwrap();
    let l = limits(&p).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut try_d =
        |d: Deviations| TruePlant::from_spec(&p, &UncertaintySpec::Explicit(d), &mut rng);
    let e = try_d(Deviations {
        gain: 0.05,
        ..Deviations::ZERO
    })
    .unwrap_err();
    assert!(
        matches!(e, ModelError::DeviationOutOfRange { name: "gain", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("gain"));
    assert!(
        try_d(Deviations {
            stiffness: 1.01 * l.stiffness,
            ..Deviations::ZERO
        })
        .is_err()
    );
    assert!(
        try_d(Deviations {
            hysteresis: -1.5,
            ..Deviations::ZERO
        })
        .is_err()
    );
    assert!(
        try_d(Deviations {
            damping: f64::NAN,
            ..Deviations::ZERO
        })
        .is_err()
    );
    assert!(
        try_d(Deviations {
            stiffness: l.stiffness,
            damping: -l.damping,
            ..Deviations::ZERO
        })
        .is_ok()
    );
    let e = TruePlant::from_spec(&p, &UncertaintySpec::Corner(8), &mut rng).unwrap_err();
    assert_eq!(e, ModelError::CornerIndex { index: 8, count: 8 });
}
