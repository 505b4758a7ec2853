//! SPSA pieces of the SAA controller (§3.4.1.2–3.4.1.3): gain sequences (3.42)/(3.43),
//! Bernoulli ±1 perturbations (Step 3), the one-measurement gradient estimate (3.43)/(3.44),
//! the choice of `a` by (3.45), and the local linear response model and constrained
//! expected-Newton step used by the improved ("secant") variant.

use nalgebra::{DMatrix, DVector};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::Rng;

/// Gain sequences `a_k = a / (k + A)^α` (3.42) and `c_k = c / k^γ` (3.43), k ≥ 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainSequence {
    /// `a` (s² per unit cost for J = ½(y − r)²).
    pub a: f64,
    /// Stability constant `A_g` (iterations).
    pub big_a: f64,
    /// Decay exponent α of `a_k` (0.602 recommended, §3.4.1.3 Step 2).
    pub alpha: f64,
    /// Perturbation size `c` (s).
    pub c: f64,
    /// Decay exponent γ of `c_k` (0.101 recommended).
    pub gamma: f64,
}

impl GainSequence {
    /// `a_k = a / (k + A)^α`.
    pub fn a_k(&self, k: u64) -> f64 {
        self.a / (k as f64 + self.big_a).powf(self.alpha)
    }

    /// `c_k = c / k^γ` (k ≥ 1).
    pub fn c_k(&self, k: u64) -> f64 {
        self.c / (k.max(1) as f64).powf(self.gamma)
    }
}

/// Fills `out` with independent symmetric Bernoulli ±1 draws (Step 3), one 64-bit word each
/// (top bit), so the stream position advances by exactly `out.len()` words.
pub fn bernoulli(rng: &mut ChaCha8Rng, out: &mut [f64]) {
    for s in out.iter_mut() {
        *s = if rng.next_u64() >> 63 == 1 { 1.0 } else { -1.0 };
    }
}

/// Symmetric ±1 perturbations drawn in balanced blocks: each block is the `2^m ≥ Q + 1` rows
/// of a Sylvester–Hadamard matrix (columns 1..=Q), with the rows in a random order and every
/// column multiplied by a random sign. Each σ_i is still a symmetric Bernoulli ±1 draw, but
/// within a block `[1, σ]` has orthogonal columns, so `Q + 1` motions identify a linear
/// response (repeated σ patterns, frequent with plain Bernoulli draws, identify nothing new).
#[derive(Debug, Clone, PartialEq)]
pub struct BalancedBernoulli {
    q: usize,
    block: Vec<Vec<f64>>,
}

impl BalancedBernoulli {
    pub fn new(q: usize) -> Self {
        BalancedBernoulli {
            q,
            block: Vec::new(),
        }
    }

    /// Block length `2^m ≥ Q + 1`.
    pub fn block_len(&self) -> usize {
        (self.q + 1).next_power_of_two()
    }

    pub fn next(&mut self, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        if self.block.is_empty() {
            let n = self.block_len();
            let mut signs = vec![0.0; self.q];
            bernoulli(rng, &mut signs);
            let mut rows: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                rows.swap(i, j);
            }
            // Sylvester: H[r][c] = (−1)^popcount(r & c); column c = 1..=Q.
            self.block = rows
                .into_iter()
                .map(|r| {
                    (0..self.q)
                        .map(|i| {
                            let h = if (r & (i + 1)).count_ones() % 2 == 0 {
                                1.0
                            } else {
                                -1.0
                            };
                            h * signs[i]
                        })
                        .collect()
                })
                .collect();
        }
        let row = self.block.pop().expect("non-empty block");
        out.copy_from_slice(&row);
    }
}

/// One-measurement SPSA gradient (3.43): `ĝ_i = Y / (c_k σ_i)`, with `Y` the measured cost
/// (3.44) at `τ̂ + c_k σ`.
pub fn one_measurement_gradient(y_cost: f64, c_k: f64, sigma: &[f64], out: &mut [f64]) {
    for (g, s) in out.iter_mut().zip(sigma) {
        *g = y_cost / (c_k * s);
    }
}

/// (3.45) at k = 1: the `a` for which the first step `a/(1 + A)^α · max|g⁰|` equals
/// `desired_change_s`.
pub fn gain_from_desired_change(desired_change_s: f64, g0_max: f64, big_a: f64, alpha: f64) -> f64 {
    desired_change_s * (1.0 + big_a).powf(alpha) / g0_max
}

/// Least-squares fit of `Y_j ≈ J₀ + Δ_jᵀ g` from perturbed evaluations (`Δ_j` = applied
/// perturbation), returning `g`. Minimum-norm (SVD) when under-determined. Used to estimate
/// `max|g⁰(τ̂¹)|` for (3.45) from the first few perturbed motions.
pub fn fit_gradient(deltas: &[Vec<f64>], values: &[f64]) -> Option<Vec<f64>> {
    let m = values.len();
    let q = deltas.first()?.len();
    let mut h = DMatrix::<f64>::zeros(m, q + 1);
    for (j, d) in deltas.iter().enumerate() {
        h[(j, 0)] = 1.0;
        for i in 0..q {
            h[(j, i + 1)] = d[i];
        }
    }
    // Scale columns so the SVD threshold is meaningful (Δ ~ 1e-5 s vs 1).
    let scale: Vec<f64> = (0..=q)
        .map(|i| h.column(i).amax().max(f64::MIN_POSITIVE))
        .collect();
    for (i, s) in scale.iter().enumerate() {
        h.column_mut(i).scale_mut(1.0 / s);
    }
    let y = DVector::from_column_slice(values);
    let sol = h.svd(true, true).solve(&y, 1e-9).ok()?;
    let g: Vec<f64> = (0..q).map(|i| sol[i + 1] / scale[i + 1]).collect();
    g.iter().all(|v| v.is_finite()).then_some(g)
}

/// Gaussian (Kalman/RLS) estimate of a local linear model of the measured output
/// `y(τ̂ + Δ) ≈ y₀ + gᵀΔ` around the current anchor `τ̂`: `θ = [y₀, g₁ … g_Q]` with covariance
/// `P`. Moving the anchor by `δ` re-expresses the same model (`y₀ ← y₀ + gᵀδ`,
/// `P ← T P Tᵀ`), then inflates `P` by `forgetting` to track the plant's curvature.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalLinearModel {
    theta: DVector<f64>,
    p: DMatrix<f64>,
    noise_var: f64,
    forgetting: f64,
}

impl LocalLinearModel {
    /// Prior `y₀ ~ N(y0_mean, y0_std²)`, `g_i ~ N(0, g_std²)`; measurement noise variance
    /// `noise_var`; forgetting factor in (0, 1] applied at each measurement.
    pub fn new(
        q: usize,
        y0_mean: f64,
        y0_std: f64,
        g_std: f64,
        noise_var: f64,
        forgetting: f64,
    ) -> Self {
        let mut p = DMatrix::<f64>::from_diagonal_element(q + 1, q + 1, g_std * g_std);
        p[(0, 0)] = y0_std * y0_std;
        let mut theta = DVector::<f64>::zeros(q + 1);
        theta[0] = y0_mean;
        LocalLinearModel {
            theta,
            p,
            noise_var,
            forgetting,
        }
    }

    /// Predicted output at the anchor.
    pub fn y0(&self) -> f64 {
        self.theta[0]
    }

    /// Estimated gradient `∂y/∂τ` (output units per second).
    pub fn gradient(&self) -> Vec<f64> {
        self.theta.iter().skip(1).copied().collect()
    }

    /// Covariance of `θ`.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// Measurement update with `y` measured at `τ̂ + delta`.
    pub fn update(&mut self, delta: &[f64], y: f64) {
        let n = self.theta.len();
        self.p /= self.forgetting;
        let mut h = DVector::<f64>::zeros(n);
        h[0] = 1.0;
        for (i, d) in delta.iter().enumerate() {
            h[i + 1] = *d;
        }
        let ph = &self.p * &h;
        let s = h.dot(&ph) + self.noise_var;
        let k = &ph / s;
        let innovation = y - h.dot(&self.theta);
        self.theta += &k * innovation;
        // Joseph form keeps P symmetric positive semidefinite.
        let i_kh = DMatrix::<f64>::identity(n, n) - &k * h.transpose();
        self.p = &i_kh * &self.p * i_kh.transpose() + &k * k.transpose() * self.noise_var;
    }

    /// Moves the anchor by `delta` (the model itself is unchanged).
    pub fn shift(&mut self, delta: &[f64]) {
        let n = self.theta.len();
        let mut t = DMatrix::<f64>::identity(n, n);
        for (i, d) in delta.iter().enumerate() {
            t[(0, i + 1)] = *d;
        }
        self.theta = &t * &self.theta;
        self.p = &t * &self.p * t.transpose();
    }

    /// The step `δ` minimizing the expected squared error `E[(y₀ + gᵀδ − r)²]` under the
    /// current Gaussian estimate: `(ĝĝᵀ + P_gg) δ = −ĝ (ŷ₀ − r) − P_g0`. With an exact model
    /// this is the minimum-norm Newton (secant) step `δ = (r − y₀) g / |g|²`; with an
    /// uncertain gradient it shrinks automatically.
    pub fn expected_newton_step(&self, r: f64) -> Option<Vec<f64>> {
        let q = self.theta.len() - 1;
        self.expected_newton_step_in(r, &DMatrix::identity(q, q))
    }

    /// [`Self::expected_newton_step`] restricted to `δ = Z w` (the columns of `z` span the
    /// directions that respect the active constraints).
    pub fn expected_newton_step_in(&self, r: f64, z: &DMatrix<f64>) -> Option<Vec<f64>> {
        let q = self.theta.len() - 1;
        if z.ncols() == 0 {
            return Some(vec![0.0; q]);
        }
        let g = self.theta.rows(1, q).into_owned();
        let pgg = self.p.view((1, 1), (q, q)).into_owned();
        let pg0 = self.p.view((1, 0), (q, 1)).into_owned();
        let m = z.transpose() * (&g * g.transpose() + pgg) * z;
        let rhs = z.transpose() * (-&g * (self.theta[0] - r) - pg0.column(0));
        let w = m.cholesky()?.solve(&rhs);
        let sol = z * w;
        let v: Vec<f64> = sol.iter().copied().collect();
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

/// The feasibility constraints `nᵀτ ≤ b` of Q ordered switching instants (3.41)/(3.46):
/// `τ1 ≥ 0`, `τi ≤ τi+1`, `τQ ≤ t_f`, and `τi ≤ upper_i` when (3.46) is active.
pub fn schedule_constraints(q: usize, t_f: f64, upper: Option<&[f64]>) -> Vec<(Vec<f64>, f64)> {
    let unit = |i: usize, v: f64| {
        let mut n = vec![0.0; q];
        n[i] = v;
        n
    };
    let mut c = vec![(unit(0, -1.0), 0.0), (unit(q - 1, 1.0), t_f)];
    for i in 0..q.saturating_sub(1) {
        let mut n = unit(i, 1.0);
        n[i + 1] = -1.0;
        c.push((n, 0.0));
    }
    if let Some(up) = upper {
        c.extend(up.iter().enumerate().map(|(i, u)| (unit(i, 1.0), *u)));
    }
    c
}

/// The expected-Newton step of `model` towards `r` from `tau`, respecting `cons` with an
/// active set: a constraint the step would cross while it is (nearly, < 1 ns) active is held
/// active and the step recomputed in its null space; otherwise the step stops where it first
/// hits a constraint. Each trial step is first limited to `max_step` (∞-norm).
pub fn constrained_newton_step(
    model: &LocalLinearModel,
    r: f64,
    tau: &[f64],
    cons: &[(Vec<f64>, f64)],
    max_step: f64,
) -> Vec<f64> {
    let q = tau.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let inf_norm = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let mut active: Vec<usize> = Vec::new();
    for _ in 0..=cons.len() {
        let rows: Vec<Vec<f64>> = active.iter().map(|&j| cons[j].0.clone()).collect();
        let Some(mut d) = model.expected_newton_step_in(r, &null_space(&rows, q)) else {
            break;
        };
        let max = inf_norm(&d);
        if max > max_step {
            d.iter_mut().for_each(|x| *x *= max_step / max);
        }
        let mut block: Option<(f64, usize)> = None;
        for (j, (n, b)) in cons.iter().enumerate() {
            let nd = dot(n, &d);
            if active.contains(&j) || nd <= 0.0 {
                continue;
            }
            let alpha = (b - dot(n, tau)).max(0.0) / nd;
            if alpha < 1.0 && block.is_none_or(|(a, _)| alpha < a) {
                block = Some((alpha, j));
            }
        }
        match block {
            None => return d,
            Some((alpha, j)) if alpha * inf_norm(&d) < 1e-9 => active.push(j),
            Some((alpha, _)) => return d.iter().map(|x| x * alpha).collect(),
        }
    }
    vec![0.0; q]
}

/// Orthonormal basis (columns) of `{δ : nᵀδ = 0 for every n in rows}`.
fn null_space(rows: &[Vec<f64>], q: usize) -> DMatrix<f64> {
    if rows.is_empty() {
        return DMatrix::identity(q, q);
    }
    let n = DMatrix::from_fn(rows.len(), q, |i, j| rows[i][j]);
    let gram_inv = (&n * n.transpose())
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::zeros(rows.len(), rows.len()));
    let proj = DMatrix::<f64>::identity(q, q) - n.transpose() * gram_inv * &n;
    let eig = proj.symmetric_eigen();
    let cols: Vec<_> = (0..q)
        .filter(|&i| eig.eigenvalues[i] > 0.5)
        .map(|i| eig.eigenvectors.column(i).into_owned())
        .collect();
    if cols.is_empty() {
        DMatrix::zeros(q, 0)
    } else {
        DMatrix::from_columns(&cols)
    }
}
