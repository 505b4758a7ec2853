//! Discrete algebraic Riccati equation (DARE) solver for the LQG design of §5.1.
//!
//! Solves, for `X = Xᵀ ⪰ 0`,
//!
//! ```text
//! X = Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q            (control form)
//! ```
//!
//! and, by duality (`A → Aᵀ`, `B → Cᵀ`), the filter Riccati equation
//! `P = A P Aᵀ − A P Cᵀ (R + C P Cᵀ)⁻¹ C P Aᵀ + Q`.
//!
//! Method: the structured doubling algorithm (SDA, Chu–Fan–Lin 2005), which converges
//! quadratically to the stabilizing solution when `(Q^½, A)` is detectable, followed by
//! Newton–Kleinman (Hewer) refinement steps, each solving the Stein (discrete Lyapunov)
//! equation `X = A_clᵀ X A_cl + Q + Kᵀ R K` exactly through its Kronecker form. When SDA's
//! limit is not stabilizing (undetectable unstable modes), Newton starts from the SDA solution
//! for `Q + εI` instead. No gains are hard-coded.

use nalgebra::DMatrix;

/// Why a Riccati solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    #[error("dimension mismatch: {0}")]
    Dimension(&'static str),
    #[error("non-finite entry in the Riccati data or iterate")]
    NonFinite,
    #[error("singular matrix in the doubling iteration (R must be positive definite)")]
    Singular,
    #[error("doubling iteration did not converge in {0} steps")]
    NotConverged(usize),
    #[error("solution is not stabilizing (closed-loop spectral radius {0})")]
    NotStabilizing(f64),
}

/// The stabilizing solution of a DARE and its gain.
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolution {
    /// `X`, symmetric positive semidefinite.
    pub x: DMatrix<f64>,
    /// `K = (R + Bᵀ X B)⁻¹ Bᵀ X A` (m × n), so that `A − B K` is Schur stable.
    pub k: DMatrix<f64>,
    /// Spectral radius of `A − B K`.
    pub closed_loop_radius: f64,
    /// Relative residual `‖rhs(X) − X‖_F / max(1, ‖X‖_F)` after refinement.
    pub residual: f64,
}

const MAX_DOUBLING: usize = 100;
const MAX_NEWTON: usize = 50;

/// Control-form DARE with `Q` (n × n, symmetric ⪰ 0) and `R` (m × m, symmetric ≻ 0).
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DareSolution, RiccatiError> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) {
        return Err(RiccatiError::Dimension("A n×n, B n×m, Q n×n"));
    }
    let m = b.ncols();
    if r.shape() != (m, m) {
        return Err(RiccatiError::Dimension("R m×m"));
    }
    let finite = |x: &DMatrix<f64>| x.iter().all(|v| v.is_finite());
    if !(finite(a) && finite(b) && finite(q) && finite(r)) {
        return Err(RiccatiError::NonFinite);
    }
    let q = symmetrize(q);
    let r = symmetrize(r);
    let r_inv = r.clone().try_inverse().ok_or(RiccatiError::Singular)?;
    let g = b * &r_inv * b.transpose();
    let mut x = doubling(a, &g, &q)?;
    if spectral_radius(&(a - b * gain(a, b, &r, &x)?)) >= 1.0 {
        // (Q^½, A) not detectable: SDA found a non-stabilizing solution (e.g. X = 0 for an
        // unstable A with Q = 0). Start Newton from the stabilizing solution for Q + εI.
        let eps = 1e-9 * (1.0 + q.norm() + g.norm());
        x = doubling(a, &g, &(&q + DMatrix::<f64>::identity(n, n) * eps))?;
    }
    // Newton–Kleinman (Hewer) from a stabilizing X: monotone, quadratic near the solution.
    for _ in 0..MAX_NEWTON {
        let k = gain(a, b, &r, &x)?;
        let acl = a - b * &k;
        let rhs = &q + k.transpose() * &r * &k;
        match stein(&acl, &rhs) {
            Some(next) if finite(&next) => {
                let change = (&next - &x).norm();
                x = symmetrize(&next);
                if change <= 1e-15 * x.norm() {
                    break;
                }
            }
            _ => break,
        }
    }
    let k = gain(a, b, &r, &x)?;
    let radius = spectral_radius(&(a - b * &k));
    if radius.is_nan() || radius >= 1.0 {
        return Err(RiccatiError::NotStabilizing(radius));
    }
    let residual = (dare_rhs(a, b, &q, &r, &x)? - &x).norm() / x.norm().max(1.0);
    Ok(DareSolution {
        x,
        k,
        closed_loop_radius: radius,
        residual,
    })
}

/// Right-hand side `Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q` (for residual checks).
pub fn dare_rhs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DMatrix<f64>, RiccatiError> {
    let k = gain(a, b, r, x)?;
    let xb = x * b;
    Ok(a.transpose() * x * a - a.transpose() * xb * k + q)
}

/// `K = (R + Bᵀ X B)⁻¹ Bᵀ X A`.
fn gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DMatrix<f64>, RiccatiError> {
    let s = r + b.transpose() * x * b;
    let rhs = b.transpose() * x * a;
    s.lu().solve(&rhs).ok_or(RiccatiError::Singular)
}

/// SDA: `A₊ = A W⁻¹ A`, `G₊ = G + A W⁻¹ G Aᵀ`, `H₊ = H + Aᵀ H W⁻¹ A` with `W = I + G H`;
/// `H` converges to `X`.
fn doubling(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, RiccatiError> {
    let n = a.nrows();
    let (mut ak, mut gk, mut hk) = (a.clone(), symmetrize(g), q.clone());
    for _ in 0..MAX_DOUBLING {
        let w = DMatrix::<f64>::identity(n, n) + &gk * &hk;
        let lu = w.lu();
        let w_inv_a = lu.solve(&ak).ok_or(RiccatiError::Singular)?;
        let w_inv_g = lu.solve(&gk).ok_or(RiccatiError::Singular)?;
        let a_next = &ak * &w_inv_a;
        let g_next = symmetrize(&(&gk + &ak * w_inv_g * ak.transpose()));
        let h_next = symmetrize(&(&hk + ak.transpose() * &hk * &w_inv_a));
        if !h_next.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::NonFinite);
        }
        let change = (&h_next - &hk).norm();
        let scale = h_next.norm().max(1e-300);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if change <= 1e-15 * scale {
            return Ok(hk);
        }
    }
    Err(RiccatiError::NotConverged(MAX_DOUBLING))
}

/// Solves the Stein equation `X = Fᵀ X F + W` via `(I − Fᵀ ⊗ Fᵀ) vec(X) = vec(W)`.
pub fn stein(f: &DMatrix<f64>, w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = f.nrows();
    let ft = f.transpose();
    let mut m = DMatrix::<f64>::identity(n * n, n * n);
    // vec(Fᵀ X F) = (Fᵀ ⊗ Fᵀ) vec(X) with column-major vec.
    let kron = ft.kronecker(&ft);
    m -= kron;
    let rhs = nalgebra::DVector::from_column_slice(w.as_slice());
    let sol = m.lu().solve(&rhs)?;
    Some(DMatrix::from_column_slice(n, n, sol.as_slice()))
}

/// Largest eigenvalue modulus of a square matrix.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.clone()
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0_f64, f64::max)
}

fn symmetrize(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}
