//! The known nominal model (3.1): ẋ = A x + B u, z = C x.

use nalgebra::{Complex, DMatrix, DVector, RowDVector};

use super::ModelError;

/// The nominal, linear, asymptotically stable SISO model of (3.1),
/// `ẋ = A x + B u`, `z = C x`, of any order M ≥ 1.
///
/// Units: time in seconds; `u` is the *normalised* input (u = V/u_max, so the on-off input of
/// (3.12) is 0 or 1 and u_max is folded into B, as in (3.31) and (3.58)); `A` in 1/s-based units
/// of the state, `B` in state-derivative units per unit input, `z` in the preset's output unit.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State matrix A (M×M).
    pub a: DMatrix<f64>,
    /// Input matrix B (M×1), per unit of normalised input.
    pub b: DVector<f64>,
    /// Output matrix C (1×M).
    pub c: RowDVector<f64>,
}

/// One oscillatory mode (complex-conjugate pole pair) or one real pole of A.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Undamped natural frequency |λ|/2π, in Hz.
    pub natural_frequency_hz: f64,
    /// Damping ratio −Re λ/|λ| (1 for a real pole, the usual `damp` convention).
    pub damping_ratio: f64,
}

impl LinearModel {
    /// Builds the model after checking shapes, finiteness and asymptotic stability
    /// (every eigenvalue of A has Re < 0), which (3.7)/(3.8) rely on.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, c: RowDVector<f64>) -> Result<Self, ModelError> {
        let m = a.nrows();
        if m == 0 {
            return Err(ModelError::EmptyModel);
        }
        check_shape("A", (a.nrows(), a.ncols()), (m, m))?;
        check_shape("B", (b.nrows(), b.ncols()), (m, 1))?;
        check_shape("C", (c.nrows(), c.ncols()), (1, m))?;
        for (what, finite) in [
            ("A", a.iter().all(|v| v.is_finite())),
            ("B", b.iter().all(|v| v.is_finite())),
            ("C", c.iter().all(|v| v.is_finite())),
        ] {
            if !finite {
                return Err(ModelError::NonFinite { what });
            }
        }
        check_stable("A", &a)?;
        Ok(Self { a, b, c })
    }

    /// The state dimension M.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The DC gain −C A⁻¹ B: output at the 'on' equilibrium r_eq of (3.7) per unit input.
    pub fn static_gain(&self) -> f64 {
        // A is stable, hence non-singular: the LU solve cannot fail.
        let x = self
            .a
            .clone()
            .lu()
            .solve(&self.b)
            .expect("stable A is invertible");
        -(&self.c * x)[(0, 0)]
    }

    /// Eigenvalues of A (in rad/s), in no particular order.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.a)
    }

    /// One [`Mode`] per complex pair and per real pole of A, sorted by natural frequency.
    pub fn modes(&self) -> Vec<Mode> {
        let mut modes: Vec<Mode> = self
            .eigenvalues()
            .into_iter()
            // Keep one member of each conjugate pair; real poles have Im = 0 exactly here.
            .filter(|l| l.im >= 0.0)
            .map(|l| {
                let wn = l.norm();
                Mode {
                    natural_frequency_hz: wn / (2.0 * std::f64::consts::PI),
                    damping_ratio: -l.re / wn,
                }
            })
            .collect();
        modes.sort_by(|p, q| p.natural_frequency_hz.total_cmp(&q.natural_frequency_hz));
        modes
    }
}

fn check_shape(
    what: &'static str,
    got: (usize, usize),
    expected: (usize, usize),
) -> Result<(), ModelError> {
    if got == expected {
        Ok(())
    } else {
        Err(ModelError::Shape {
            what,
            expected: format!("{}x{}", expected.0, expected.1),
            got: format!("{}x{}", got.0, got.1),
        })
    }
}

/// Errors unless every eigenvalue of `a` has a strictly negative real part.
pub(crate) fn check_stable(what: &'static str, a: &DMatrix<f64>) -> Result<(), ModelError> {
    match eigenvalues(a)
        .into_iter()
        .find(|l| l.re >= 0.0 || l.re.is_nan())
    {
        Some(l) => Err(ModelError::Unstable {
            what,
            re: l.re,
            im: l.im,
        }),
        None => Ok(()),
    }
}

/// Eigenvalues of a finite square matrix. Orders 1 and 2 use closed forms (exact conjugate
/// pairs and a well-conditioned damping ratio); larger orders use nalgebra's Schur form, with
/// imaginary parts below 1e-12·|λ| snapped to zero so real poles are reported as real.
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    match a.nrows() {
        1 => vec![Complex::new(a[(0, 0)], 0.0)],
        2 => {
            let s = 0.5 * (a[(0, 0)] + a[(1, 1)]);
            let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
            // d = s² − det written without cancellation in the oscillatory case.
            let half_diff = 0.5 * (a[(0, 0)] - a[(1, 1)]);
            let d = half_diff * half_diff + a[(0, 1)] * a[(1, 0)];
            if d < 0.0 {
                let w = (-d).sqrt();
                vec![Complex::new(s, w), Complex::new(s, -w)]
            } else {
                let r = d.sqrt();
                // Larger-magnitude root first, the other from the product to avoid cancellation.
                let big = if s < 0.0 { s - r } else { s + r };
                let small = if big != 0.0 { det / big } else { 0.0 };
                vec![Complex::new(big, 0.0), Complex::new(small, 0.0)]
            }
        }
        _ => a
            .complex_eigenvalues()
            .iter()
            .map(|l| {
                if l.im.abs() <= 1e-12 * l.norm() {
                    Complex::new(l.re, 0.0)
                } else {
                    *l
                }
            })
            .collect(),
    }
}
