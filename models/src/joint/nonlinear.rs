//! The true-plant family (3.2): ẋ_b = A x_b + f_xb(x_b) + (B + f_u(x_b)) u.
//!
//! # The family
//!
//! Defined for second-order companion models, A = [[0, 1], [−a1, −a2]], B = [0, b] (both
//! presets, (3.31) and (3.58)), with bound matrices whose used entries are those of (3.33) and
//! (3.56): δ1 = C_xb(2,1), δ2 = C_xb(2,2), δu = C_u(2,1) and the primed δ′ of (3.3). Only the
//! second row is uncertain (the first row, ẋ1 = x2, is kinematics). With x = (x1, x2),
//! x_r = |b|/a1 (the nominal full-on deflection), ω_n = √a1 and v_r = ω_n x_r:
//!
//! ```text
//! f_xb,2(x) = −k x1 − c x2                                 parameter deviations
//!             − κ (x1 − x_r tanh(x1/x_r))                   stiffness hardening (κ<0: softening)
//!             − η x_r tanh(x1/x_r) tanh(x2/v_r)             hysteresis-like term
//! f_u,2(x)  =  g x1                                         position-dependent actuation gain
//! f_xb,1 = f_u,1 = 0
//! ```
//!
//! with k = stiffness·a1, c = damping·a2, g = gain·a1 (see [`Deviations`]), and, for the smooth
//! terms, the residual budget R = m1 − |k|: κ = hardening·R/2 and
//! η = hysteresis·min(R/2, s2·ω_n). Here m1 = min(C_xb(2,1), C′_xb(2,1)),
//! m2 = min(C_xb(2,2), C′_xb(2,2)), mu = min(C_u(2,1), C′_u(2,1)) and s2 = C′_xb(2,2) − m2 is the
//! Lipschitz room in the x2 column that the damping deviation cannot use. The deviation limits
//! are |k| ≤ m1, |c| ≤ m2, |g| ≤ mu.
//!
//! The hardening term behaves like −κ x1³/(3 x_r²) for |x1| ≪ x_r and like a stiffness change
//! −κ x1 for |x1| ≫ x_r. The hysteresis-like term is a stiffness that differs between loading
//! (x1 x2 > 0) and unloading: in the (x1, force) plane it traces a loop whose area grows with
//! the amplitude, like the rate-independent loss of piezoelectric hysteresis. It couples x1 and
//! x2, which (3.2)–(3.4) allow although (3.55) writes its example as separable.
//!
//! # Proof that (3.3) and (3.4) hold for every x, y
//!
//! Use |tanh s| ≤ min(1, |s|), 0 ≤ tanh′ = 1 − tanh² ≤ 1, and let p(x1) = x_r tanh(x1/x_r),
//! q(x2) = tanh(x2/v_r), so |p| ≤ min(x_r, |x1|), |p′| ≤ 1, |q| ≤ 1, |q′| ≤ 1/v_r.
//!
//! * Magnitude (3.4). p(x1) has the sign of x1 and |p(x1)| ≤ |x1|, so
//!   |x1 − p(x1)| = |x1| − |p(x1)| ≤ |x1|; and |p q| ≤ |x1|. Hence
//!   |f_xb,2(x)| ≤ (|k| + |κ| + |η|)|x1| + |c||x2| ≤ (|k| + R)|x1| + m2|x2|
//!   ≤ C_xb(2,1)|x1| + C_xb(2,2)|x2|, because |κ| + |η| ≤ R/2 + R/2 and |k| + R = m1.
//!   |f_u,2(x)| = |g||x1| ≤ C_u(2,1)|x1|. First rows are zero.
//! * Lipschitz (3.3). d/dx1 (x1 − p) = tanh²(x1/x_r) ∈ [0, 1], so the hardening term is
//!   |κ|-Lipschitz in x1. For the product,
//!   p(x1)q(x2) − p(y1)q(y2) = (p(x1) − p(y1)) q(x2) + p(y1)(q(x2) − q(y2)), bounded by
//!   |x1 − y1| + (x_r/v_r)|x2 − y2| = |x1 − y1| + |x2 − y2|/ω_n. So
//!   |f_xb,2(x) − f_xb,2(y)| ≤ (|k| + |κ| + |η|)|x1 − y1| + (|c| + |η|/ω_n)|x2 − y2|
//!   ≤ m1|x1 − y1| + (m2 + s2)|x2 − y2| ≤ C′_xb(2,1)|x1 − y1| + C′_xb(2,2)|x2 − y2|, using
//!   |η| ≤ s2 ω_n. f_u,2 is |g| ≤ C′_u(2,1) Lipschitz.
//!
//! # Equilibria (3.7) and their stability
//!
//! At an equilibrium ẋ1 = x2 = 0, where the damping and hysteresis terms vanish (q(0) = 0), so
//! ẋ2 = 0 reads φ(x1) = b u with φ(x1) = (a1 + k − g u) x1 + κ (x1 − p(x1)). For u ∈ [0, 1],
//! φ′ ≥ a1 − |k| − |κ| − |g| ≥ a1 − m1 − mu > 0, which the family requires of the bounds
//! (else `ModelError::InvalidBounds`), so φ is strictly increasing and onto: exactly one
//! equilibrium per input level, x = 0 for u = 0 (l0(0) = 0) and x = (r_eq, 0) for u = 1. Its
//! linearisation is [[0, 1], [−k_eff, −c_eff]] with k_eff = φ′ > 0 and
//! c_eff ≥ a2 − m2 − |η|/ω_n ≥ a2 − m2 − min(m1/(2ω_n), s2) > 0 (also required), so each
//! equilibrium is locally asymptotically stable. All terms are globally
//! Lipschitz, so solutions exist for all time and the adaptive solver never meets a blow-up.

use nalgebra::DMatrix;

use super::uncertainty::{CORNER_COUNT, DeviationLimits, Deviations, UncertaintyBounds};
use super::{JointPreset, LinearModel, ModelError};

/// What a model and its bounds allow: the budgets of the proof in the module doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Family {
    a1: f64,
    a2: f64,
    b: f64,
    /// Magnitude budget of the x1 column of f_xb,2 (s⁻² per state unit).
    m1: f64,
    /// Magnitude budget of the x2 column of f_xb,2 (s⁻¹).
    m2: f64,
    /// Budget of f_u,2 in x1 (per unit input).
    mu: f64,
    /// Lipschitz room C′_xb(2,2) − m2 in the x2 column, left for the hysteresis term.
    s2: f64,
}

impl Family {
    /// The family for `model` and `bounds`, or why there is none.
    pub(crate) fn of(model: &LinearModel, bounds: &UncertaintyBounds) -> Result<Self, ModelError> {
        if model.order() != 2 {
            return Err(ModelError::NoFamily {
                reason: "the family is defined for second-order models",
            });
        }
        let (a, b) = (&model.a, &model.b);
        if a[(0, 0)] != 0.0 || a[(0, 1)] != 1.0 || b[0] != 0.0 || b[1] == 0.0 {
            return Err(ModelError::NoFamily {
                reason: "A must be [[0, 1], [-a1, -a2]] and B = [0, b] with b != 0",
            });
        }
        bounds.validate(2)?;
        let e = |c: &DMatrix<f64>, i: usize, j: usize| c[(i, j)];
        let m1 = e(&bounds.c_xb, 1, 0).min(e(&bounds.c_xb_prime, 1, 0));
        let m2 = e(&bounds.c_xb, 1, 1).min(e(&bounds.c_xb_prime, 1, 1));
        let mu = e(&bounds.c_u, 1, 0).min(e(&bounds.c_u_prime, 1, 0));
        let s2 = e(&bounds.c_xb_prime, 1, 1) - m2;
        let fam = Self {
            a1: -a[(1, 0)],
            a2: -a[(1, 1)],
            b: b[1],
            m1,
            m2,
            mu,
            s2,
        };
        // LinearModel's fields are public, so do not rely on `new` having checked them.
        let stable = fam.a1 > 0.0 && fam.a2 > 0.0 && (fam.a1 + fam.a2 + fam.b).is_finite();
        if !stable {
            return Err(ModelError::NoFamily {
                reason: "a1 and a2 must be finite and positive (a stable model)",
            });
        }
        if fam.a1 <= m1 + mu {
            return Err(ModelError::InvalidBounds {
                what: "C_xb/C_u",
                reason: "C_xb(2,1) + C_u(2,1) must be below a1 so each input level keeps one equilibrium (3.7)",
            });
        }
        if fam.a2 <= m2 + fam.hysteresis_slope_max() {
            return Err(ModelError::InvalidBounds {
                what: "C_xb/C_xb'",
                reason: "damping bounds must stay below a2 so the equilibria stay stable",
            });
        }
        Ok(fam)
    }

    fn omega_n(&self) -> f64 {
        self.a1.sqrt()
    }

    /// The largest x2-slope |η|/ω_n the hysteresis term can have.
    fn hysteresis_slope_max(&self) -> f64 {
        (0.5 * self.m1 / self.omega_n()).min(self.s2)
    }

    /// Largest relative parameter deviations.
    pub(crate) fn limits(&self) -> DeviationLimits {
        DeviationLimits {
            stiffness: self.m1 / self.a1,
            damping: self.m2 / self.a2,
            gain: self.mu / self.a1,
        }
    }

    /// The coefficients of the member `d` (assumed checked against [`Self::limits`]). The clamps
    /// only absorb the rounding of relative → absolute at the corners.
    pub(crate) fn terms(&self, d: &Deviations) -> NonlinearTerms {
        let k = (d.stiffness * self.a1).clamp(-self.m1, self.m1);
        let c = (d.damping * self.a2).clamp(-self.m2, self.m2);
        let g = (d.gain * self.a1).clamp(-self.mu, self.mu);
        let residual = (self.m1 - k.abs()).max(0.0);
        let x_ref = self.b.abs() / self.a1;
        NonlinearTerms {
            k,
            c,
            g,
            kappa: d.hardening * 0.5 * residual,
            eta: d.hysteresis * (0.5 * residual).min(self.s2 * self.omega_n()),
            x_ref,
            v_ref: self.omega_n() * x_ref,
        }
    }
}

/// The deviation limits implied by `preset`'s bounds; errors for a model without a family.
pub fn limits(preset: &JointPreset) -> Result<DeviationLimits, ModelError> {
    Ok(Family::of(&preset.model, &preset.bounds)?.limits())
}

/// The 8 corners of the box ±stiffness × ±gain × ±damping at the preset's limits, smooth terms
/// zero. Corner `i` takes stiffness sign from bit 0 of `i`, gain from bit 1 and damping from
/// bit 2 (bit set: +, clear: −); corner 0 is (−, −, −), corner 7 is (+, +, +).
pub fn corners(preset: &JointPreset) -> Result<Vec<Deviations>, ModelError> {
    let l = limits(preset)?;
    let sign = |i: usize, bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
    Ok((0..CORNER_COUNT)
        .map(|i| Deviations {
            stiffness: sign(i, 0) * l.stiffness,
            gain: sign(i, 1) * l.gain,
            damping: sign(i, 2) * l.damping,
            ..Deviations::ZERO
        })
        .collect())
}

/// The coefficients of one drawn member of the family (module doc), in SI units of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonlinearTerms {
    /// Stiffness deviation k (s⁻² per state unit): adds −k x1.
    pub k: f64,
    /// Damping deviation c (s⁻¹): adds −c x2.
    pub c: f64,
    /// Gain slope g (s⁻² per state unit per unit input): f_u,2 = g x1.
    pub g: f64,
    /// Hardening coefficient κ (s⁻²).
    pub kappa: f64,
    /// Hysteresis coefficient η (s⁻²).
    pub eta: f64,
    /// Position scale x_r = |b|/a1 of the smooth terms.
    pub x_ref: f64,
    /// Velocity scale v_r = √a1 · x_r of the hysteresis term.
    pub v_ref: f64,
}

impl NonlinearTerms {
    /// True when both smooth terms vanish: the plant is then linear on every segment.
    pub fn is_linear(&self) -> bool {
        self.kappa == 0.0 && self.eta == 0.0
    }

    /// f_xb(x) of (3.2).
    pub fn f_xb(&self, x: [f64; 2]) -> [f64; 2] {
        [0.0, -self.k * x[0] - self.c * x[1] + self.smooth(x)]
    }

    /// f_u(x) of (3.2), per unit input.
    pub fn f_u(&self, x: [f64; 2]) -> [f64; 2] {
        [0.0, self.g * x[0]]
    }

    /// Hardening plus hysteresis-like terms of f_xb,2.
    pub(crate) fn smooth(&self, x: [f64; 2]) -> f64 {
        if self.is_linear() {
            return 0.0;
        }
        let p = self.x_ref * (x[0] / self.x_ref).tanh();
        -self.kappa * (x[0] - p) - self.eta * p * (x[1] / self.v_ref).tanh()
    }
}
