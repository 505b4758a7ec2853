//! DARE solver: closed forms, residuals, degenerate and failing cases.
use controllers::riccati::{RiccatiError, dare_rhs, solve_dare, spectral_radius, stein};
use nalgebra::DMatrix;

fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(r, c, v)
}

#[test]
fn scalar_closed_form() {
    // x = a²x − a²x²b²/(r + b²x) + q  ⇒  b²x² + (r − a²r − q b²)x − q r = 0.
    for (a, b, q, r) in [
        (0.9, 1.0, 1.0, 1.0),
        (1.5, 0.5, 2.0, 0.1),
        (-2.0, 1.0, 0.0, 1.0),
    ] {
        let sol = solve_dare(
            &m(1, 1, &[a]),
            &m(1, 1, &[b]),
            &m(1, 1, &[q]),
            &m(1, 1, &[r]),
        )
        .unwrap();
        let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
        let x = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!(
            (sol.x[(0, 0)] - x).abs() < 1e-12 * x.abs().max(1.0),
            "{a} {b} {q} {r}"
        );
        assert!(sol.closed_loop_radius < 1.0);
    }
}

#[test]
fn residual_and_stability_for_an_unstable_plant() {
    let a = m(2, 2, &[1.1, 0.2, 0.0, 0.95]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = m(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    let r = m(1, 1, &[0.5]);
    let sol = solve_dare(&a, &b, &q, &r).unwrap();
    assert!(sol.residual < 1e-13, "{}", sol.residual);
    let res = (dare_rhs(&a, &b, &q, &r, &sol.x).unwrap() - &sol.x).norm();
    assert!(res < 1e-12);
    assert!(spectral_radius(&(&a - &b * &sol.k)) < 1.0);
    assert!(spectral_radius(&a) > 1.0);
}

#[test]
fn zero_weight_on_a_stable_plant_gives_zero() {
    let a = m(2, 2, &[0.5, 0.1, -0.2, 0.7]);
    let sol = solve_dare(
        &a,
        &m(2, 1, &[0.0, 1.0]),
        &DMatrix::zeros(2, 2),
        &m(1, 1, &[1.0]),
    )
    .unwrap();
    assert_eq!(sol.x.norm(), 0.0);
    assert_eq!(sol.k.norm(), 0.0);
}

#[test]
fn unstabilizable_and_bad_input_fail() {
    // Unstable mode not reachable from B.
    let a = m(2, 2, &[1.2, 0.0, 0.0, 0.5]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    assert!(solve_dare(&a, &b, &q, &m(1, 1, &[1.0])).is_err());
    assert!(matches!(
        solve_dare(&a, &b, &q, &m(1, 1, &[f64::NAN])),
        Err(RiccatiError::NonFinite)
    ));
    assert!(matches!(
        solve_dare(&a, &b, &m(1, 1, &[1.0]), &m(1, 1, &[1.0])),
        Err(RiccatiError::Dimension(_))
    ));
}

#[test]
fn stein_solves_the_discrete_lyapunov_equation() {
    let f = m(2, 2, &[0.5, 0.3, -0.1, 0.8]);
    let w = m(2, 2, &[2.0, 0.5, 0.5, 1.0]);
    let x = stein(&f, &w).unwrap();
    assert!((f.transpose() * &x * &f + &w - &x).norm() < 1e-13);
}
