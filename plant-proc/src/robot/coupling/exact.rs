//! The exact coupling: rapier's ForceBased motor substep as a linear map, and the motor
//! settings that make a physics step reproduce the transition of (3.58) exactly.
//!
//! All quantities are per unit of the inertia I_p the joint drives about its pivot: κ = k/I_p
//! and δ = c/I_p for the motor's stiffness k and damping c.

/// How many times one substep solves a joint's motor row: `pgs` biased passes before the
/// positions are integrated, then `stabilization` unbiased ones after (rapier's
/// `num_internal_pgs_iterations` and `num_internal_stabilization_iterations`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SolverPasses {
    pub pgs: usize,
    pub stabilization: usize,
}

/// A 2×2 matrix, row-major.
pub type M2 = [[f64; 2]; 2];

pub fn mul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn mul_v(a: &M2, v: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

/// One motor substep: z⁺ = M·z + g·q̃ for the joint's z = (θ, ω) (rapier's joint angle and
/// rate), with q̃ = (h·κ·θ* + w·v*)/d the only way the targets enter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubstepMap {
    pub m: M2,
    pub g: [f64; 2],
    /// w = h²κ + hδ and d = 1 + w.
    pub w: f64,
    pub d: f64,
}

/// The map of one rapier 0.36 ForceBased motor substep for a joint alone (the other body
/// fixed), per unit of the pivot inertia I_p.
///
/// **Derivation** (rapier3d-f64 0.36: `MotorModel::combine_coefficients`,
/// `JointConstraintHelper::motor_angular` and `finalize_constraints`,
/// `JointConstraint::solve_generic`, the substep loop of `staged_island_solver/worker.rs`,
/// `RigidBodyVelocity::integrate_linearized`). With substep h = dt / `num_solver_iterations`,
/// stiffness k and damping c, the motor row has
///
/// - rhs r = (θ − θ*)·β − v*, β = k/(hk + c) (`erp_inv_dt`), θ from the poses at the substep
///   start (2·asin of the axis component of the joint frames' relative rotation);
/// - compliance γ = 1/(h²k + hc) (`cfm_gain`; ForceBased has no `cfm_coeff`), and
///   1/(J + γ) as `inv_lhs`, where J is the row's dot product axisᵀ·I_c⁻¹·axis with the link's
///   inverse inertia **about its centre of mass** (motor rows come before the lock rows and
///   are not orthogonalised against them);
/// - each solve: λ ← λ + (J·ω + r − γ·λ)/(J + γ), ω ← ω − λ-increment·I_c⁻¹ on the link. The
///   joint's lock rows solved right after it (translations and twist; they are orthogonalised
///   among themselves, hence an exact projection up to their 1e6 Hz softness) conserve the
///   angular momentum about the pivot along the motor axis, so their net effect is as if the
///   increment had acted on I_p: ω ← ω − Δλ/I_p (the lift axis is principal; for the swing the
///   cross term with the lift vanishes because the lift axis is principal).
///
/// Starting a substep at λ = 0 (joints are not warm-started), the residual ε = ω + r − γλ
/// shrinks by ρ = (J − 1/I_p)/(J + γ) per solve, so after n solves λ = (1 − ρⁿ)·λ* with
/// λ* = (ω + r)/(1/I_p + γ), the converged impulse. Per unit inertia, with
/// w = h²κ + hδ, d = 1 + w and r_J = J·I_p ≥ 1: γ·I_p = 1/w, ρ = (r_J − 1)·w/(r_J·w + 1) and
///
/// λ*/I_p = [w·ω + hκ·(θ − θ*) − w·v*]/d.
///
/// The positions are integrated after the `pgs` biased passes (c_p = 1 − ρ^pgs) and the
/// `stabilization` passes re-solve the row with the same rhs (its spring term is part of
/// `rhs_wo_bias`) afterwards (c_P = 1 − ρ^(pgs + stabilization)):
///
/// θ⁺ = θ + h·ω_p,  ω_p = ω − c_p·λ*/I_p,  ω⁺ = ω − c_P·λ*/I_p,
///
/// which is M = [[1 − c_p·X, h·(1 − c_p·Y)], [−c_P·X/h, 1 − c_P·Y]] with X = h²κ/d,
/// Y = w/d, and g = (h·c_p, c_P). Stiffness and damping set the map; the two targets enter
/// only through one number q̃, so a substep's forcing is rank one (an impulse): θ* and v* are
/// interchangeable and v* is left 0. The rotation is integrated as a linearised quaternion,
/// an angle step of 2·atan(h·ω_p/2) instead of h·ω_p: a cubic error (h·ω)³/12 this linear
/// map leaves out.
pub fn motor_substep(h: f64, kappa: f64, delta: f64, r_j: f64, passes: SolverPasses) -> SubstepMap {
    let w = h * h * kappa + h * delta;
    let d = 1.0 + w;
    let (c_p, c_big) = pass_gains(w, r_j, passes);
    let (x, y) = (h * h * kappa / d, w / d);
    SubstepMap {
        m: [
            [1.0 - c_p * x, h * (1.0 - c_p * y)],
            [-c_big * x / h, 1.0 - c_big * y],
        ],
        g: [h * c_p, c_big],
        w,
        d,
    }
}

/// (c_p, c_P): the fractions of the converged impulse reached before and after the position
/// update (see [`motor_substep`]).
fn pass_gains(w: f64, r_j: f64, passes: SolverPasses) -> (f64, f64) {
    let rho = (r_j - 1.0) * w / (r_j * w + 1.0);
    let n = (passes.pgs + passes.stabilization) as i32;
    (1.0 - rho.powi(passes.pgs as i32), 1.0 - rho.powi(n))
}

/// Motor stiffness and damping per unit inertia (κ, δ) whose substep map has the poles of
/// `phi` = e^{A·h}: tr M = tr Φ, det M = det Φ.
///
/// With c_p, c_P fixed, both conditions are linear in X and Y: c_p·X + c_P·Y = 2 − tr Φ and
/// (c_P − c_p)·X − c_P·Y = det Φ − 1, so X = (1 − tr Φ + det Φ)/c_P and
/// Y = (2 − tr Φ − c_p·X)/c_P; then d = 1/(1 − Y), κ = X·d/h², δ = (Y − X)·d/h. c_p and c_P
/// depend on w = Y·d (through ρ), a fixed point found by iteration (ρ ≪ 1: a few rounds).
/// δ < 0 for h ≳ a2/a1 (≈ 17 µs for mems-leg): still a stable map (w > 0).
pub fn match_poles(phi: &M2, h: f64, r_j: f64, passes: SolverPasses) -> (f64, f64) {
    let tr = phi[0][0] + phi[1][1];
    let det = phi[0][0] * phi[1][1] - phi[0][1] * phi[1][0];
    let (mut c_p, mut c_big) = (1.0, 1.0);
    let mut out = (0.0, 0.0);
    let mut last_w = f64::NAN;
    for _ in 0..50 {
        let x = (1.0 - tr + det) / c_big;
        let y = (2.0 - tr - c_p * x) / c_big;
        let d = 1.0 / (1.0 - y);
        let w = y * d;
        out = (x * d / (h * h), (y - x) * d / h);
        if w == last_w {
            break;
        }
        last_w = w;
        (c_p, c_big) = pass_gains(w, r_j, passes);
    }
    out
}

/// Everything one physics step of m equal substeps needs, for one step length and one joint
/// model: the motor's κ, δ and the step-level maps.
///
/// Over a step the motor settings are constant, so the step maps z by Mᵐ and adds Gₘ·q̃ with
/// Gₘ = Σ_{j<m} Mʲ·g. The joint model's exact step is x⁺ = Φᵐ·x + Γ (Φ = e^{A·h}, Γ the exact
/// forced response of the input over the step). Mᵐ and Φᵐ have the same poles, and the
/// transform T = O_M⁻¹·O_Φ (O = [e₁ᵀ; e₁ᵀ·M], the observability matrices of the angle) keeps
/// the angle, T = [[1, 0], [t21, t22]], and satisfies M·T = T·Φ. The forcing reaches only the
/// direction Gₘ, so rapier's state is z = T·x + e₂·s with a rate offset s the coupling
/// carries: requiring z⁺ = T·x⁺ + e₂·s⁺ gives, row by row,
///
/// q̃ = (Γ₁ − (Mᵐ)₁₂·s)/Gₘ₁,  s⁺ = (Mᵐ)₂₂·s + Gₘ₂·q̃ − (T·Γ)₂,
///
/// and then θ at every step end equals the joint model's exactly, for any input inside the
/// step (m = 1: every substep; for m > 1 the substeps inside a step are not exact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepPlan {
    pub kappa: f64,
    pub delta: f64,
    pub h: f64,
    /// d of the substep map (the target for a given q̃ is q̃·d/(h·κ)).
    pub d: f64,
    pub mm: M2,
    pub gm: [f64; 2],
    /// Row 2 of T.
    pub t2: [f64; 2],
}

impl StepPlan {
    /// The plan for substep `h`, `m` substeps, the model's substep transition `phi_h`.
    pub fn new(phi_h: &M2, h: f64, m: usize, r_j: f64, passes: SolverPasses) -> StepPlan {
        let (kappa, delta) = match_poles(phi_h, h, r_j, passes);
        let sub = motor_substep(h, kappa, delta, r_j, passes);
        let mut mm = [[1.0, 0.0], [0.0, 1.0]];
        let mut gm = [0.0, 0.0];
        let mut phi_m = mm;
        for _ in 0..m {
            let mg = mul_v(&mm, sub.g);
            gm = [gm[0] + mg[0], gm[1] + mg[1]];
            mm = mul(&sub.m, &mm);
            phi_m = mul(phi_h, &phi_m);
        }
        // T = O_M⁻¹·O_Φ with the step matrices (the same T as with the substep ones).
        let t2 = [(phi_m[0][0] - mm[0][0]) / mm[0][1], phi_m[0][1] / mm[0][1]];
        StepPlan {
            kappa,
            delta,
            h,
            d: sub.d,
            mm,
            gm,
            t2,
        }
    }

    /// The step's q̃ and the next rate offset s⁺ from the offset `s` and the forced response
    /// `gamma` of the step's input.
    pub fn forcing(&self, s: f64, gamma: [f64; 2]) -> (f64, f64) {
        let q = (gamma[0] - self.mm[0][1] * s) / self.gm[0];
        let s_next =
            self.mm[1][1] * s + self.gm[1] * q - (self.t2[0] * gamma[0] + self.t2[1] * gamma[1]);
        (q, s_next)
    }

    /// The motor target angle giving q̃ (with target rate 0).
    pub fn target(&self, q: f64) -> f64 {
        q * self.d / (self.h * self.kappa)
    }

    /// The joint model's rate for rapier's (θ, ω) and offset `s`: z = T·x + e₂·s.
    pub fn model_rate(&self, theta: f64, omega: f64, s: f64) -> f64 {
        (omega - s - self.t2[0] * theta) / self.t2[1]
    }

    /// The offset s that gives rapier's rate `omega` for the model state (θ, model rate).
    pub fn offset(&self, theta: f64, omega: f64, model_rate: f64) -> f64 {
        omega - self.t2[0] * theta - self.t2[1] * model_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e^{A h} for A = [[0, 1], [−a1, −a2]], by a long Taylor series (independent of the
    /// closed form the coupling uses).
    fn expm(a1: f64, a2: f64, h: f64) -> M2 {
        let a = [[0.0, h], [-a1 * h, -a2 * h]];
        let mut term = [[1.0, 0.0], [0.0, 1.0]];
        let mut sum = term;
        for k in 1..60 {
            term = mul(&term, &a);
            for r in term.iter_mut() {
                for v in r.iter_mut() {
                    *v /= k as f64;
                }
            }
            for i in 0..2 {
                for j in 0..2 {
                    sum[i][j] += term[i][j];
                }
            }
        }
        sum
    }

    const PASSES: SolverPasses = SolverPasses {
        pgs: 1,
        stabilization: 1,
    };

    #[test]
    fn matched_map_has_the_model_poles() {
        let (a1, a2) = (3.06e6, 51.0);
        for (h, r_j) in [(5e-6, 1.0), (20e-6, 4.0), (100e-6, 4.0), (200e-6, 3.9)] {
            let phi = expm(a1, a2, h);
            let (k, d) = match_poles(&phi, h, r_j, PASSES);
            let m = motor_substep(h, k, d, r_j, PASSES).m;
            let tr = |m: &M2| m[0][0] + m[1][1];
            let det = |m: &M2| m[0][0] * m[1][1] - m[0][1] * m[1][0];
            assert!((tr(&m) - tr(&phi)).abs() < 1e-13, "h {h}");
            assert!((det(&m) - det(&phi)).abs() < 1e-13, "h {h}");
        }
    }

    #[test]
    fn small_steps_recover_the_plain_spring() {
        // h → 0 with r_J = 1 (no centre-of-mass correction): κ → a1, δ → a2 − a1·h.
        let (a1, a2, h) = (3.06e6, 51.0, 1e-7);
        let (k, d) = match_poles(&expm(a1, a2, h), h, 1.0, PASSES);
        assert!((k / a1 - 1.0).abs() < 1e-4, "{k}");
        assert!((d - (a2 - a1 * h)).abs() < 0.1, "{d}");
    }

    /// The plan's angle equals the exact model's at every step end, for a forcing that
    /// changes every step (as switching instants inside steps make it).
    #[test]
    fn plan_reproduces_the_model_step_by_step() {
        let (a1, a2) = (3.06e6, 51.0);
        for (m, h) in [(1, 50e-6), (4, 5e-6), (2, 100e-6)] {
            let plan = StepPlan::new(&expm(a1, a2, h), h, m, 4.0, PASSES);
            let sub = motor_substep(h, plan.kappa, plan.delta, 4.0, PASSES);
            let phi = expm(a1, a2, h * m as f64);
            let (mut x, mut z, mut s) = ([0.0, 0.0], [0.0, 0.0], 0.0);
            let mut worst: f64 = 0.0;
            for k in 0..40 {
                let gamma = [
                    1e-3 * ((k * 7 % 5) as f64 - 2.0),
                    0.3 * ((k % 3) as f64 - 1.0),
                ];
                let (q, s_next) = plan.forcing(s, gamma);
                s = s_next;
                let xp = mul_v(&phi, x);
                x = [xp[0] + gamma[0], xp[1] + gamma[1]];
                for _ in 0..m {
                    let zp = mul_v(&sub.m, z);
                    z = [zp[0] + sub.g[0] * q, zp[1] + sub.g[1] * q];
                }
                worst = worst.max((z[0] - x[0]).abs());
            }
            assert!(worst < 1e-13, "m {m}, h {h}: {worst:e}");
            assert!((plan.model_rate(z[0], z[1], s) - x[1]).abs() < 1e-9 * (1.0 + x[1].abs()));
        }
    }
}
