//! Uncertainty bounds (3.3)/(3.4) and the scenario's choice of plant within them: the bound
//! matrices, a member's [`Deviations`], their [`DeviationLimits`], the [`UncertaintySpec`] and
//! seeded draws. What a preset's bounds allow (its limits and corners) is the family's to say:
//! [`super::nonlinear`].

use nalgebra::DMatrix;
use rand::Rng;

use super::ModelError;

/// The non-negative M×M bound matrices of (3.3) (Lipschitz, primed) and (3.4) (magnitude):
/// `|f_xb(x)| ≤ C_xb |x|`, `|f_u(x)| ≤ C_u |x|`,
/// `|f_xb(x) − f_xb(y)| ≤ C′_xb |x − y|`, `|f_u(x) − f_u(y)| ≤ C′_u |x − y|`, elementwise.
/// C_u and C′_u are per unit of normalised input, like B.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyBounds {
    /// C_xb of (3.4).
    pub c_xb: DMatrix<f64>,
    /// C_u of (3.4).
    pub c_u: DMatrix<f64>,
    /// C′_xb of (3.3).
    pub c_xb_prime: DMatrix<f64>,
    /// C′_u of (3.3).
    pub c_u_prime: DMatrix<f64>,
}

impl UncertaintyBounds {
    /// All-zero bounds of order `m`: the plant must equal its nominal model.
    pub fn zero(m: usize) -> Self {
        let z = DMatrix::zeros(m, m);
        Self {
            c_xb: z.clone(),
            c_u: z.clone(),
            c_xb_prime: z.clone(),
            c_u_prime: z,
        }
    }

    /// Checks that every matrix is `m`×`m`, finite and non-negative.
    pub fn validate(&self, m: usize) -> Result<(), ModelError> {
        for (what, c) in [
            ("C_xb", &self.c_xb),
            ("C_u", &self.c_u),
            ("C_xb'", &self.c_xb_prime),
            ("C_u'", &self.c_u_prime),
        ] {
            if c.shape() != (m, m) {
                return Err(ModelError::InvalidBounds {
                    what,
                    reason: "must be M x M for the model order M",
                });
            }
            if !c.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(ModelError::InvalidBounds {
                    what,
                    reason: "entries must be finite and non-negative",
                });
            }
        }
        Ok(())
    }
}

/// One member of the plant family of [`super::nonlinear`], as deviations from the nominal model.
///
/// `stiffness`, `damping` and `gain` are relative parameter deviations (0.05 = +5 %), limited by
/// [`DeviationLimits`]; they keep the plant linear on each constant-input segment.
/// `hardening` and `hysteresis` are the smooth nonlinear terms, as fractions in [−1, 1] of the
/// budget that the bounds leave after the stiffness deviation (see [`super::nonlinear`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviations {
    /// Relative deviation of the stiffness a1 (positive: stiffer).
    pub stiffness: f64,
    /// Relative deviation of the damping a2 (positive: more damped).
    pub damping: f64,
    /// Relative deviation of the actuation gain B + f_u at the nominal full-on deflection
    /// x1 = b/a1, i.e. b·(1 + gain) there (positive: stronger).
    pub gain: f64,
    /// Stiffness-hardening term, fraction of its allowed maximum (negative: softening).
    pub hardening: f64,
    /// Hysteresis-like (direction-dependent stiffness) term, fraction of its allowed maximum.
    pub hysteresis: f64,
}

impl Deviations {
    /// The nominal plant.
    pub const ZERO: Self = Self {
        stiffness: 0.0,
        damping: 0.0,
        gain: 0.0,
        hardening: 0.0,
        hysteresis: 0.0,
    };

    /// Whether a smooth nonlinear term is present (the plant then needs the adaptive solver).
    pub fn has_smooth_terms(&self) -> bool {
        self.hardening != 0.0 || self.hysteresis != 0.0
    }

    /// Errors unless every field is finite and within `limits` (smooth terms within [−1, 1]).
    pub fn check(&self, limits: &DeviationLimits) -> Result<(), ModelError> {
        for (name, value, max) in [
            ("stiffness", self.stiffness, limits.stiffness),
            ("damping", self.damping, limits.damping),
            ("gain", self.gain, limits.gain),
            ("hardening", self.hardening, 1.0),
            ("hysteresis", self.hysteresis, 1.0),
        ] {
            if value.is_nan() || value.abs() > max {
                return Err(ModelError::DeviationOutOfRange { name, value, max });
            }
        }
        Ok(())
    }
}

/// The largest relative parameter deviations a preset's bounds allow
/// (|stiffness| ≤ C_xb(2,1)/a1, |damping| ≤ C_xb(2,2)/a2, |gain| ≤ C_u(2,1)/a1).
///
/// For the presets: `macro-testbed` 4.77 %, 19.8 %, 0.578 %; `mems-leg` 1.99 %, 19.6 %, 0.915 %.
/// A constant relative change of B is not in the family at all: (3.4) forces f_u(0) = 0, so the
/// gain deviation can only be the position-dependent f_u = g x1. The "5 % uncertainty in gain"
/// of §3.3.3 is what the 5 % stiffness bound does to the static gain b/a1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationLimits {
    /// Max |relative stiffness deviation|.
    pub stiffness: f64,
    /// Max |relative damping deviation|.
    pub damping: f64,
    /// Max |relative gain deviation|.
    pub gain: f64,
}

/// Which plant a scenario runs against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UncertaintySpec {
    /// The nominal model: f_xb = f_u = 0.
    None,
    /// A draw from the family, uniform within the bounds (see [`draw_deviations`]).
    Draw,
    /// Corner `i` of [`super::nonlinear::corners`].
    Corner(usize),
    /// Given deviations; rejected if outside the preset's bounds.
    Explicit(Deviations),
}

/// Number of corners returned by [`super::nonlinear::corners`].
pub const CORNER_COUNT: usize = 8;

/// Draws deviations uniformly in the box allowed by `limits`, consuming exactly five `u64`s from
/// `rng` in the fixed order stiffness, damping, gain, hardening, hysteresis. The conversion
/// u64 → f64 is written here (53 high bits), so a draw depends only on the generator's stream,
/// not on a `rand` version's sampling code.
pub fn draw_deviations<R: Rng + ?Sized>(limits: &DeviationLimits, rng: &mut R) -> Deviations {
    let mut sym = |max: f64| max * (2.0 * unit_f64(rng.next_u64()) - 1.0);
    Deviations {
        stiffness: sym(limits.stiffness),
        damping: sym(limits.damping),
        gain: sym(limits.gain),
        hardening: sym(1.0),
        hysteresis: sym(1.0),
    }
}

/// Maps a `u64` to [0, 1) using its 53 high bits.
pub(crate) fn unit_f64(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
