//! Nominal models: modes and gains of the presets, validation, and a third-order model.

use nalgebra::{DMatrix, DVector, RowDVector};

use crate::joint::{
    CORNER_COUNT, LinearModel, ModelError, PRESET_NAMES, TruePlant, corners, limits, preset,
    simulate_on_off,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn preset_modes_and_gains_follow_their_matrix_entries() {
    // (name, the dissertation's rounded fn [Hz], ζ, static gain) — loose sanity only.
    let quoted = [
        ("macro-testbed", 31.3, 0.031, 0.837),
        ("mems-leg", 278.0, 0.0146, 0.2255),
    ];
    for (name, f_q, z_q, g_q) in quoted {
        let p = preset(name).unwrap();
        let m = &p.model;
        let (a1, a2, b) = (-m.a[(1, 0)], -m.a[(1, 1)], m.b[1]);
        let f_n = a1.sqrt() / (2.0 * std::f64::consts::PI);
        let zeta = a2 / (2.0 * a1.sqrt());
        let modes = m.modes();
        assert_eq!(modes.len(), 1, "{name}");
        assert!(rel(modes[0].natural_frequency_hz, f_n) < 1e-12, "{name}");
        assert!(rel(modes[0].damping_ratio, zeta) < 1e-9, "{name}");
        assert!(rel(m.static_gain(), b / a1) < 1e-12, "{name}");
        assert!(
            rel(f_n, f_q) < 0.005 && rel(zeta, z_q) < 0.01 && rel(b / a1, g_q) < 0.001,
            "{name}"
        );
        assert_eq!(m.order(), 2);
    }
}

#[test]
fn presets_carry_their_units_and_voltages() {
    let names: Vec<_> = PRESET_NAMES
        .iter()
        .map(|n| preset(n).unwrap().name)
        .collect();
    assert_eq!(names, PRESET_NAMES);
    let (mac, mems) = (
        preset("macro-testbed").unwrap(),
        preset("mems-leg").unwrap(),
    );
    assert_eq!((mac.u_max_v, mac.output_unit), (15.0, "1"));
    assert_eq!((mems.u_max_v, mems.output_unit), (20.0, "rad"));
    // Table 3.2's per-volt f_u bounds, scaled by u_max to per unit input.
    assert_eq!(mems.bounds.c_u[(1, 0)], 1.4e3 * 20.0);
    assert_eq!(mems.bounds.c_u_prime[(1, 0)], 5.5e3 * 20.0);
    assert!(preset("unknown").is_none());
}

#[test]
fn limits_and_corners_follow_the_bounds() {
    let p = preset("macro-testbed").unwrap();
    let l = limits(&p).unwrap();
    assert!(rel(l.stiffness, 1839.0 / 38590.0) < 1e-15);
    assert!(rel(l.damping, 2.4 / 12.1) < 1e-15);
    assert!(rel(l.gain, 223.0 / 38590.0) < 1e-15);
    let c = corners(&p).unwrap();
    assert_eq!(c.len(), CORNER_COUNT);
    for (i, d) in c.iter().enumerate() {
        assert_eq!(d.stiffness.abs(), l.stiffness);
        assert_eq!(d.gain.abs(), l.gain);
        assert_eq!(d.damping.abs(), l.damping);
        assert!(!d.has_smooth_terms());
        assert!(c[..i].iter().all(|e| e != d), "corner {i} repeated");
    }
    assert!(c[0].stiffness < 0.0 && c[7].stiffness > 0.0 && c[7].gain > 0.0 && c[7].damping > 0.0);
}

#[test]
fn model_validation_names_the_problem() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -1.0]);
    let b = DVector::from_column_slice(&[0.0, 1.0]);
    let c = RowDVector::from_row_slice(&[1.0, 0.0]);
    let err = |r: Result<LinearModel, ModelError>| r.unwrap_err().to_string();
    assert!(
        err(LinearModel::new(a.clone(), DVector::zeros(3), c.clone()))
            .contains("B has shape 3x1, expected 2x1")
    );
    assert!(
        err(LinearModel::new(a.clone(), b.clone(), RowDVector::zeros(1))).contains("C has shape")
    );
    assert!(
        err(LinearModel::new(DMatrix::zeros(2, 3), b.clone(), c.clone())).contains("A has shape")
    );
    let mut nan = a.clone();
    nan[(1, 1)] = f64::NAN;
    assert!(err(LinearModel::new(nan, b.clone(), c.clone())).contains("A contains a non-finite"));
    let unstable = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
    assert!(
        err(LinearModel::new(unstable, b.clone(), c.clone())).contains("not asymptotically stable")
    );
    assert!(matches!(
        LinearModel::new(
            DMatrix::zeros(0, 0),
            DVector::zeros(0),
            RowDVector::zeros(0)
        ),
        Err(ModelError::EmptyModel)
    ));
    assert!(LinearModel::new(a, b, c).is_ok());
}

/// Order 3: a 2nd-order oscillator in parallel with a first-order lag, y = x1 + x3.
fn third_order() -> LinearModel {
    LinearModel::new(
        DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -400.0, -4.0, 0.0, 0.0, 0.0, -50.0]),
        DVector::from_column_slice(&[0.0, 400.0, 25.0]),
        RowDVector::from_row_slice(&[1.0, 0.0, 1.0]),
    )
    .unwrap()
}

#[test]
fn third_order_modes_and_gain() {
    let m = third_order();
    let modes = m.modes();
    assert_eq!(modes.len(), 2);
    assert!(
        rel(
            modes[0].natural_frequency_hz,
            20.0 / (2.0 * std::f64::consts::PI)
        ) < 1e-12
    );
    assert!(rel(modes[0].damping_ratio, 0.1) < 1e-10);
    assert!(
        rel(
            modes[1].natural_frequency_hz,
            50.0 / (2.0 * std::f64::consts::PI)
        ) < 1e-12
    );
    assert_eq!(modes[1].damping_ratio, 1.0);
    assert!(rel(m.static_gain(), 1.0 + 0.5) < 1e-12);
}

#[test]
fn third_order_switching_response_matches_closed_form() {
    let plant = TruePlant::from_model(third_order(), 10.0).unwrap();
    let (wn, zeta): (f64, f64) = (20.0, 0.1);
    let (s, wd) = (zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    let step = |t: f64| {
        if t <= 0.0 {
            return 0.0;
        }
        let osc = 1.0 - (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin());
        osc + 0.5 * (1.0 - (-50.0 * t).exp())
    };
    let instants = [0.01, 0.03, 0.05];
    let y = simulate_on_off(&plant, false, &instants, &[0.08])[0];
    let expected = step(0.08 - 0.01) - step(0.08 - 0.03) + step(0.08 - 0.05);
    assert!((y - expected).abs() < 1e-12, "{y} vs {expected}");
}

#[test]
fn models_without_a_family_only_allow_the_nominal_plant() {
    use crate::joint::{JointPreset, UncertaintyBounds, UncertaintySpec};
    use rand::SeedableRng;
    let custom = JointPreset {
        name: "custom",
        model: third_order(),
        bounds: UncertaintyBounds::zero(3),
        u_max_v: 10.0,
        output_unit: "1",
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    assert!(TruePlant::from_spec(&custom, &UncertaintySpec::None, &mut rng).is_ok());
    let e = TruePlant::from_spec(&custom, &UncertaintySpec::Draw, &mut rng).unwrap_err();
    assert!(e.to_string().contains("second-order"), "{e}");
    assert!(corners(&custom).is_err());
    let bad_u = JointPreset {
        u_max_v: 0.0,
        ..custom
    };
    assert!(matches!(
        TruePlant::from_spec(&bad_u, &UncertaintySpec::None, &mut rng),
        Err(ModelError::InvalidUMax(_))
    ));
}
