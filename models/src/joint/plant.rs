//! The true plant (3.2) of one joint and its state.

use nalgebra::{DMatrix, DVector};
use rand_chacha::ChaCha8Rng;

use super::adaptive::{self, RkWork, Tolerance};
use super::exact::Segment;
use super::nonlinear::{Family, NonlinearTerms};
use super::uncertainty::{self, Deviations, UncertaintySpec};
use super::{JointPreset, LinearModel, ModelError};

/// Relative tolerance of the adaptive path.
pub const ADAPTIVE_RTOL: f64 = 1e-10;
/// Absolute tolerance of the adaptive path, relative to each state's natural scale
/// (x_r for positions, √a1·x_r for velocities).
pub const ADAPTIVE_ATOL_REL: f64 = 1e-12;

/// The state of one joint: x_b of (3.2) plus the integrator's scratch. Cloning it snapshots
/// everything a later [`TruePlant::advance`] depends on, so a restored clone replays bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// The plant state x_b (for the presets: x1 = output, x2 = its rate, SI units).
    pub x: DVector<f64>,
    /// Step size the adaptive solver proposed last (s); 0 = not yet known.
    h_hint: f64,
    work: RkWork,
}

impl JointState {
    /// A state at `x`, with fresh scratch.
    pub fn new(x: DVector<f64>) -> Self {
        let n = x.len();
        Self {
            x,
            h_hint: 0.0,
            work: RkWork::new(n),
        }
    }

    /// Back to the rest state x_b = 0 of (3.8), in place: equal to the plant's
    /// [`TruePlant::rest_state`] (the scratch carries nothing between calls), without
    /// allocating — the plant resets every leg at every iteration start.
    pub fn reset_to_rest(&mut self) {
        self.x.fill(0.0);
        self.h_hint = 0.0;
    }
}

/// One joint's true plant: the nominal model (3.1) plus, when drawn, the unknown terms of
/// (3.2). Immutable; all changing values live in [`JointState`].
#[derive(Debug, Clone, PartialEq)]
pub struct TruePlant {
    model: LinearModel,
    u_max_v: f64,
    deviations: Deviations,
    terms: Option<NonlinearTerms>,
    /// A + ΔA: the linear part at u = 0.
    a_off: DMatrix<f64>,
    /// Exact propagators of the linear part at u = 0 and u = 1.
    off: Segment,
    on: Segment,
    tol: Tolerance,
}

impl TruePlant {
    /// The nominal plant f_xb = f_u = 0 of `preset`: the exact linear path.
    pub fn nominal(preset: &JointPreset) -> Self {
        Self::build(preset.model.clone(), preset.u_max_v, Deviations::ZERO, None)
    }

    /// The nominal plant of a custom model; errors if `u_max_v` is not positive and finite.
    pub fn from_model(model: LinearModel, u_max_v: f64) -> Result<Self, ModelError> {
        check_u_max(u_max_v)?;
        Ok(Self::build(model, u_max_v, Deviations::ZERO, None))
    }

    /// The plant a scenario asks for. `Draw` consumes five `u64`s from `rng` (see
    /// [`uncertainty::draw_deviations`]); other specs leave `rng` untouched. Errors if the
    /// preset has no family but the spec is not `None`, if `Explicit` exceeds the bounds, or if
    /// a corner index is out of range.
    pub fn from_spec(
        preset: &JointPreset,
        spec: &UncertaintySpec,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self, ModelError> {
        check_u_max(preset.u_max_v)?;
        if let UncertaintySpec::None = spec {
            return Ok(Self::nominal(preset));
        }
        let family = Family::of(&preset.model, &preset.bounds)?;
        let limits = family.limits();
        let d = match *spec {
            UncertaintySpec::None => unreachable!("handled above"),
            UncertaintySpec::Draw => uncertainty::draw_deviations(&limits, rng),
            UncertaintySpec::Corner(index) => {
                let corners = super::nonlinear::corners(preset)?;
                *corners.get(index).ok_or(ModelError::CornerIndex {
                    index,
                    count: corners.len(),
                })?
            }
            UncertaintySpec::Explicit(d) => {
                d.check(&limits)?;
                d
            }
        };
        let terms = family.terms(&d);
        Ok(Self::build(
            preset.model.clone(),
            preset.u_max_v,
            d,
            Some(terms),
        ))
    }

    fn build(
        model: LinearModel,
        u_max_v: f64,
        deviations: Deviations,
        terms: Option<NonlinearTerms>,
    ) -> Self {
        let mut a_off = model.a.clone();
        if let Some(t) = &terms {
            a_off[(1, 0)] -= t.k;
            a_off[(1, 1)] -= t.c;
        }
        let g = terms.map_or(0.0, |t| t.g);
        let mut a_on = a_off.clone();
        if g != 0.0 {
            a_on[(1, 0)] += g;
        }
        let off = Segment::new(&a_off, &(&model.b * 0.0));
        let on = Segment::new(&a_on, &model.b);
        let tol = tolerance(&model, &terms);
        Self {
            model,
            u_max_v,
            deviations,
            terms,
            a_off,
            off,
            on,
            tol,
        }
    }

    /// The deviations this plant was built with (zero for the nominal plant).
    pub fn deviations(&self) -> Deviations {
        self.deviations
    }

    /// The drawn coefficients of (3.2), `None` for a nominal plant.
    pub fn terms(&self) -> Option<&NonlinearTerms> {
        self.terms.as_ref()
    }

    /// True when the plant is linear on each constant-input segment (no smooth terms), so
    /// [`Self::advance`] is exact.
    pub fn is_linear(&self) -> bool {
        self.terms.is_none_or(|t| t.is_linear())
    }

    /// The state order M.
    pub fn order(&self) -> usize {
        self.model.order()
    }

    /// The rest state x_b = 0 of (3.8).
    pub fn rest_state(&self) -> JointState {
        JointState::new(DVector::zeros(self.order()))
    }

    /// Holds the normalised input `u` (u = V/u_max; the on-off input is 0 or 1) for `dt`
    /// seconds. Linear plants (including parameter-deviation-only draws) are propagated exactly
    /// by the closed-form solution of (3.10); plants with smooth terms by the adaptive
    /// Dormand–Prince solver (rtol [`ADAPTIVE_RTOL`]). The bounds (3.3)/(3.4) of the drawn
    /// terms hold for u ∈ [0, 1]; other values are applied as given.
    ///
    /// A non-positive or non-finite `dt`, or a non-finite `u`, is a no-op. Allocation-free for
    /// orders 1 and 2 at u ∈ {0, 1} and on the adaptive path; a fractional `u` on the exact path
    /// and orders ≥ 3 allocate.
    ///
    /// # Panics
    /// If `state.x` does not have length [`Self::order`] (a state of another plant).
    pub fn advance(&self, state: &mut JointState, u: f64, dt: f64) {
        if self.is_linear() {
            self.advance_exact(state, u, dt);
        } else {
            self.advance_adaptive(state, u, dt);
        }
    }

    /// [`Self::advance`] through the exact path, ignoring any smooth terms. For tests and for
    /// comparing against the nominal response.
    pub fn advance_exact(&self, state: &mut JointState, u: f64, dt: f64) {
        if !self.accepts(state, u, dt) {
            return;
        }
        if u == 0.0 {
            self.off.propagate(&mut state.x, dt);
        } else if u == 1.0 {
            self.on.propagate(&mut state.x, dt);
        } else {
            self.segment(u).propagate(&mut state.x, dt);
        }
    }

    /// [`Self::advance`] through the adaptive solver even when the plant is linear, the
    /// cross-check of the exact path. Orders other than 2 have no smooth terms and use the
    /// exact path.
    pub fn advance_adaptive(&self, state: &mut JointState, u: f64, dt: f64) {
        if !self.accepts(state, u, dt) {
            return;
        }
        if self.order() != 2 {
            self.advance_exact(state, u, dt);
            return;
        }
        let field = self.field2(u);
        let field = |x: &[f64], dx: &mut [f64]| field.eval(x, dx);
        let JointState { x, h_hint, work } = state;
        if work.dim() != 2 {
            *work = RkWork::new(2);
        }
        adaptive::integrate(field, x.as_mut_slice(), dt, h_hint, &self.tol, work);
    }

    /// The right-hand side l_u(x) of (3.2): A x + f_xb(x) + (B + f_u(x)) u — exactly what
    /// [`Self::advance`] integrates. Allocates; for analysis and tests.
    ///
    /// # Panics
    /// If `x` does not have length [`Self::order`].
    pub fn vector_field(&self, x: &DVector<f64>, u: f64) -> DVector<f64> {
        assert_eq!(
            x.len(),
            self.order(),
            "state length differs from plant order"
        );
        if self.order() == 2 {
            let mut dx = DVector::zeros(2);
            self.field2(u).eval(x.as_slice(), dx.as_mut_slice());
            dx
        } else {
            &self.model.a * x + &self.model.b * u
        }
    }

    /// The second-order field at input level `u`, coefficients gathered once per segment.
    fn field2(&self, u: f64) -> Field2 {
        let a = &self.a_off;
        let g = self.terms.map_or(0.0, |t| t.g);
        Field2 {
            a: [[a[(0, 0)], a[(0, 1)]], [a[(1, 0)] + g * u, a[(1, 1)]]],
            bu: [self.model.b[0] * u, self.model.b[1] * u],
            terms: self.terms.filter(|t| !t.is_linear()),
        }
    }

    fn accepts(&self, state: &JointState, u: f64, dt: f64) -> bool {
        assert_eq!(
            state.x.len(),
            self.order(),
            "JointState of order {} used with a plant of order {}",
            state.x.len(),
            self.order()
        );
        dt > 0.0 && dt.is_finite() && u.is_finite()
    }

    /// The exact segment at a fractional input level.
    fn segment(&self, u: f64) -> Segment {
        let mut a = self.a_off.clone();
        if let Some(t) = &self.terms {
            a[(1, 0)] += t.g * u;
        }
        Segment::new(&a, &(&self.model.b * u))
    }

    /// The noise-free output z = C x_b of (3.5).
    pub fn output(&self, state: &JointState) -> f64 {
        self.model
            .c
            .iter()
            .zip(state.x.iter())
            .map(|(c, x)| c * x)
            .sum()
    }

    /// The 'on' voltage u_max (V).
    pub fn u_max_v(&self) -> f64 {
        self.u_max_v
    }

    /// The nominal model (3.1).
    pub fn model(&self) -> &LinearModel {
        &self.model
    }
}

/// ẋ = A_u x + B u + [0, smooth(x)] for a second-order plant, A_u = A + ΔA + u G.
struct Field2 {
    a: [[f64; 2]; 2],
    bu: [f64; 2],
    terms: Option<NonlinearTerms>,
}

impl Field2 {
    fn eval(&self, x: &[f64], dx: &mut [f64]) {
        let smooth = self.terms.map_or(0.0, |t| t.smooth([x[0], x[1]]));
        dx[0] = self.a[0][0] * x[0] + self.a[0][1] * x[1] + self.bu[0];
        dx[1] = self.a[1][0] * x[0] + self.a[1][1] * x[1] + self.bu[1] + smooth;
    }
}

fn check_u_max(u_max_v: f64) -> Result<(), ModelError> {
    if u_max_v > 0.0 && u_max_v.is_finite() {
        Ok(())
    } else {
        Err(ModelError::InvalidUMax(u_max_v))
    }
}

/// Adaptive tolerances scaled to the plant: positions by the full-on deflection x_r, velocities
/// by √|det A|·x_r, so that zero crossings of one state do not force needlessly tiny steps.
fn tolerance(model: &LinearModel, terms: &Option<NonlinearTerms>) -> Tolerance {
    let m = model.order();
    let atol = if m == 2 {
        let (x_ref, v_ref) = match terms {
            Some(t) => (t.x_ref, t.v_ref),
            None => {
                let a = &model.a;
                let det = (a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]).abs();
                let x = model.static_gain().abs().max(f64::MIN_POSITIVE);
                (x, det.sqrt() * x)
            }
        };
        vec![ADAPTIVE_ATOL_REL * x_ref, ADAPTIVE_ATOL_REL * v_ref]
    } else {
        vec![ADAPTIVE_ATOL_REL; m]
    };
    Tolerance {
        rtol: ADAPTIVE_RTOL,
        atol,
    }
}
