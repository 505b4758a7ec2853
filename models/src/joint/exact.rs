//! Exact propagation of a linear segment with constant input, the solution (3.10):
//! x(t) = Φ(t) x0 + ∫₀ᵗ e^{A(t−s)} B u ds.
//!
//! For the presets (order 2) this is the closed form x(t) = x_eq + e^{At}(x0 − x_eq) with
//! x_eq = −A⁻¹ B u and a closed-form 2×2 exponential: a few flops, one `exp` and one
//! `sin_cos`, no allocation. Order 1 is the scalar case. Other orders use nalgebra's
//! scaling-and-squaring Padé exponential of the augmented matrix [[A, B u], [0, 0]] t, which
//! allocates (no preset has such an order).

use nalgebra::{DMatrix, DVector};

/// e^{M t} of a 2×2 matrix M, exactly up to rounding.
///
/// With s = tr M / 2 and N = M − s I, N² = d I where d = ((m11 − m22)/2)² + m12 m21, so
/// e^{Mt} = e^{st} (c I + σ N) with (c, σ) = (cos ωt, sin(ωt)/ω) for d = −ω² < 0 and
/// (cosh rt, sinh(rt)/r) for d = r² > 0. The real case is written with the two eigenvalues
/// s ± r so that e^{st} cosh(rt) cannot overflow for stable matrices, and with `exp_m1` where
/// the two exponentials nearly cancel.
pub(crate) fn expm2(m: &[[f64; 2]; 2], t: f64) -> [[f64; 2]; 2] {
    let s = 0.5 * (m[0][0] + m[1][1]);
    let half_diff = 0.5 * (m[0][0] - m[1][1]);
    let d = half_diff * half_diff + m[0][1] * m[1][0];
    let (c, sigma) = if d < 0.0 {
        let w = (-d).sqrt();
        let (sin, cos) = (w * t).sin_cos();
        let e = (s * t).exp();
        (e * cos, e * sin / w)
    } else if d == 0.0 {
        let e = (s * t).exp();
        (e, e * t)
    } else {
        let r = d.sqrt();
        let (e_hi, e_lo) = (((s + r) * t).exp(), ((s - r) * t).exp());
        let sinh_part = if 2.0 * r * t <= 1.0 {
            e_lo * (2.0 * r * t).exp_m1() / (2.0 * r)
        } else {
            (e_hi - e_lo) / (2.0 * r)
        };
        (0.5 * (e_hi + e_lo), sinh_part)
    };
    [
        [c + sigma * half_diff, sigma * m[0][1]],
        [sigma * m[1][0], c - sigma * half_diff],
    ]
}

/// One linear, constant-input segment ẋ = A x + b_u, ready to be propagated exactly.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Segment {
    /// Order 1: x(t) = x_eq + e^{at}(x0 − x_eq).
    One { a: f64, x_eq: f64 },
    /// Order 2, closed form.
    Two { a: [[f64; 2]; 2], x_eq: [f64; 2] },
    /// Any other order, via the augmented exponential.
    General { a: DMatrix<f64>, bu: DVector<f64> },
}

impl Segment {
    /// The segment for state matrix `a` (must be non-singular — stable suffices) and forcing
    /// `bu` = B u.
    pub(crate) fn new(a: &DMatrix<f64>, bu: &DVector<f64>) -> Self {
        match a.nrows() {
            1 => Segment::One {
                a: a[(0, 0)],
                x_eq: -bu[0] / a[(0, 0)],
            },
            2 => {
                let m = [[a[(0, 0)], a[(0, 1)]], [a[(1, 0)], a[(1, 1)]]];
                let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
                // x_eq = −A⁻¹ b_u by the 2×2 adjugate.
                let x_eq = [
                    -(m[1][1] * bu[0] - m[0][1] * bu[1]) / det,
                    -(-m[1][0] * bu[0] + m[0][0] * bu[1]) / det,
                ];
                Segment::Two { a: m, x_eq }
            }
            _ => Segment::General {
                a: a.clone(),
                bu: bu.clone(),
            },
        }
    }

    /// Advances `x` by `t` seconds (t > 0, finite).
    pub(crate) fn propagate(&self, x: &mut DVector<f64>, t: f64) {
        match self {
            Segment::One { a, x_eq } => x[0] = x_eq + (a * t).exp() * (x[0] - x_eq),
            Segment::Two { a, x_eq } => {
                let e = expm2(a, t);
                let (d0, d1) = (x[0] - x_eq[0], x[1] - x_eq[1]);
                x[0] = x_eq[0] + e[0][0] * d0 + e[0][1] * d1;
                x[1] = x_eq[1] + e[1][0] * d0 + e[1][1] * d1;
            }
            Segment::General { a, bu } => {
                let m = a.nrows();
                let mut aug = DMatrix::zeros(m + 1, m + 1);
                aug.view_mut((0, 0), (m, m)).copy_from(&(a * t));
                aug.view_mut((0, m), (m, 1)).copy_from(&(bu * t));
                let e = aug.exp();
                let next = e.view((0, 0), (m, m)) * &*x + e.view((0, m), (m, 1));
                x.copy_from(&next);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(p: [[f64; 2]; 2], q: &DMatrix<f64>, tol: f64) -> bool {
        (0..2).all(|i| (0..2).all(|j| (p[i][j] - q[(i, j)]).abs() <= tol * (1.0 + q[(i, j)].abs())))
    }

    #[test]
    fn expm2_matches_pade_in_every_regime() {
        let cases: [[[f64; 2]; 2]; 5] = [
            [[0.0, 1.0], [-3.06e6, -51.0]], // underdamped (mems-leg)
            [[0.0, 1.0], [-4.0, -5.0]],     // overdamped
            [[0.0, 1.0], [-4.0, -4.0]],     // critically damped (d = 0)
            [[-2.0, 0.0], [0.0, -2.0]],     // scalar multiple of I
            [[-1.0, 3.0], [-0.5, -2.0]],    // general, non-companion
        ];
        for m in cases {
            for t in [1e-7, 1e-4, 3e-3, 0.7] {
                let dm = DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]]);
                assert!(close(expm2(&m, t), &(dm * t).exp(), 1e-11), "{m:?} t={t}");
            }
        }
    }

    #[test]
    fn expm2_of_nearly_critical_matrix_has_no_cancellation() {
        // d ≈ 1e-12 > 0: the sinh(rt)/r branch must use exp_m1, not a difference of exponentials.
        let m = [[0.0, 1.0], [-(4.0 - 1e-12), -4.0]];
        let dm = DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]]);
        assert!(close(expm2(&m, 0.5), &(dm * 0.5).exp(), 1e-13));
    }

    #[test]
    fn general_order_matches_closed_form() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -38590.0, -12.1]);
        let bu = DVector::from_column_slice(&[0.0, 32300.0]);
        let general = Segment::General {
            a: a.clone(),
            bu: bu.clone(),
        };
        let (mut x, mut y) = (DVector::from_element(2, 0.1), DVector::from_element(2, 0.1));
        general.propagate(&mut x, 0.0123);
        Segment::new(&a, &bu).propagate(&mut y, 0.0123);
        assert!((&x - &y).amax() < 1e-9 * y.amax());
    }
}
