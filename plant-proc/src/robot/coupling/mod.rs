//! One piezo joint as a rapier joint motor.
//!
//! The joint model (3.58), θ'' = −a1·θ − a2·θ' + b·u, times the inertia I of the link the joint
//! moves (about its axis through the pivot) is the torque I·a1·((b/a1)·u − θ) − I·a2·θ': a
//! spring–damper towards (b/a1)·u, which rapier's ForceBased motor is, integrated its own way
//! per solver substep h = dt / substeps. Two couplings ([`CouplingKind`]):
//!
//! - **exact** (default, [`exact`]): the motor substep is a linear map of the joint's (θ, ω)
//!   derived from rapier's solver; stiffness and damping give it the poles of e^{A·h}, and the
//!   target carries the exact forced response of the input as applied over the step (switching
//!   instants inside a step weighted exactly, as [`TruePlant`] propagates them), with a rate
//!   offset the coupling keeps so that the angle at every step end is the joint model's.
//! - **averaged** (the coupling before issue 12): stiffness a1·I, damping (a2 − a1·h)·I,
//!   target (b/a1)·ū with ū the input averaged over [t − h/2, t + dt − h/2): first-order
//!   corrections of the implicit substep (its numerical damping ≈ a1·h, the force applied
//!   before the move); 3.8e-5 rad at dt 20 µs / 4 substeps, ~1e-3 at 100 µs.
//!
//! Both read the applied input from the joint's [`LaggedInput`].

pub mod exact;
mod lagged;

use models::joint::{JointPreset, JointState, LinearModel, TruePlant};
use nalgebra::{DMatrix, DVector, RowDVector};
use serde::Deserialize;

pub use exact::{SolverPasses, StepPlan};
pub use lagged::LaggedInput;

use super::error::RobotError;

/// How a joint model drives its rapier motor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingKind {
    /// Exact per step (see [`exact`]).
    #[default]
    Exact,
    /// Step-averaged input, first-order substep corrections (before issue 12).
    Averaged,
}

/// Motor settings for one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// Target angle (rad).
    pub target_rad: f64,
    /// Stiffness (N·m/rad).
    pub stiffness: f64,
    /// Damping (N·m·s/rad).
    pub damping: f64,
}

/// The inertias of the link a joint moves, about the joint's axis (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// About the axis through the pivot: what the joint model is scaled to.
    pub pivot: f64,
    /// 1 / (axisᵀ·I_c⁻¹·axis): what the motor row sees (I_c about the centre of mass).
    pub row: f64,
    /// axisᵀ·I_c·axis: the link's own part of `pivot` (the rest is m·r⊥²).
    pub own: f64,
}

/// A joint model scaled to the inertia it drives, with run-time deviations.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCoupling {
    a1: f64,
    a2: f64,
    b: f64,
    /// Inertia about the joint axis through the pivot of everything distal to it, at rest
    /// (kg·m²).
    inertia: f64,
    /// The motor row's J·I_p: the link's inverse inertia about its centre of mass along the
    /// axis, times `inertia` (≥ 1; see [`exact::motor_substep`]).
    r_j: f64,
    /// The share of `inertia` that is the link's mass at its lever arm, m·r⊥²/I_p (the rest
    /// is its own inertia about its centre of mass along the axis).
    lever: f64,
    /// Multiplies a1 (a stiffness deviation); the static gain b/a1 falls with it.
    stiffness_scale: f64,
    /// Multiplies b (a gain deviation).
    gain_scale: f64,
    /// The scaled model's exact propagator (the exact coupling's forced response).
    plant: TruePlant,
}

impl JointCoupling {
    /// From a preset whose model is companion form A = [[0, 1], [−a1, −a2]], B = [0, b];
    /// `inertia` [`LinkInertia`] of the link the joint moves.
    pub fn from_preset(preset: &JointPreset, link: LinkInertia) -> Result<Self, RobotError> {
        let LinkInertia {
            pivot: inertia,
            row: inertia_com,
            own,
        } = link;
        let m = &preset.model;
        let bad = || RobotError::UnsupportedPreset(preset.name.to_string());
        if m.a.nrows() != 2 || m.b.len() != 2 || m.c.len() != 2 {
            return Err(bad());
        }
        let companion = m.a[(0, 0)] == 0.0 && m.a[(0, 1)] == 1.0 && m.b[0] == 0.0;
        let output_is_angle = m.c[0] == 1.0 && m.c[1] == 0.0;
        let (a1, a2, b) = (-m.a[(1, 0)], -m.a[(1, 1)], m.b[1]);
        let positive = inertia > 0.0 && inertia_com > 0.0 && (0.0..=inertia).contains(&own);
        if !(companion && output_is_angle && a1 > 0.0 && a2 > 0.0 && b > 0.0 && positive) {
            return Err(bad());
        }
        Ok(JointCoupling {
            a1,
            a2,
            b,
            inertia,
            r_j: inertia / inertia_com,
            lever: 1.0 - own / inertia,
            stiffness_scale: 1.0,
            gain_scale: 1.0,
            plant: model_plant(a1, a2, b),
        })
    }

    /// Inertia the motor drives (kg·m²).
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    #[cfg(test)]
    pub(crate) fn r_j_for_tests(&self) -> f64 {
        self.r_j
    }

    /// The stiffness and gain deviations (multipliers of a1 and b).
    pub fn scales(&self) -> (f64, f64) {
        (self.stiffness_scale, self.gain_scale)
    }

    /// Sets the stiffness and gain deviations (allocates: not for inside a step).
    pub fn set_scales(&mut self, stiffness: f64, gain: f64) {
        self.stiffness_scale = stiffness;
        self.gain_scale = gain;
        self.plant = model_plant(self.a1 * stiffness, self.a2, self.b * gain);
    }

    /// The averaged coupling's motor for one step with substep `h_s` and averaged input `u_bar`.
    pub fn motor(&self, h_s: f64, u_bar: f64) -> MotorCommand {
        let a1 = self.a1 * self.stiffness_scale;
        MotorCommand {
            target_rad: self.b * self.gain_scale / a1 * u_bar,
            stiffness: a1 * self.inertia,
            damping: (self.a2 - a1 * h_s) * self.inertia,
        }
    }

    /// The exact coupling's plan for substep `h_s` and `m` substeps (a few µs: cached by the
    /// caller per step length).
    pub fn plan(
        &self,
        h_s: f64,
        m: usize,
        passes: SolverPasses,
        scratch: &mut JointState,
    ) -> StepPlan {
        // Φ's columns: the free responses from the unit states.
        let mut column = |x0: [f64; 2]| {
            scratch.x[0] = x0[0];
            scratch.x[1] = x0[1];
            self.plant.advance_exact(scratch, 0.0, h_s);
            [scratch.x[0], scratch.x[1]]
        };
        let (c0, c1) = (column([1.0, 0.0]), column([0.0, 1.0]));
        let phi = [[c0[0], c1[0]], [c0[1], c1[1]]];
        StepPlan::new(&phi, h_s, m, self.r_j, passes)
    }

    /// The exact motor for a step with `plan` and forcing q̃.
    pub fn exact_motor(&self, plan: &StepPlan, q: f64) -> MotorCommand {
        MotorCommand {
            target_rad: plan.target(q),
            stiffness: plan.kappa * self.inertia,
            damping: plan.delta * self.inertia,
        }
    }

    /// The unit step response S(τ) of the scaled model from rest (u = 1 held for τ s).
    pub fn step_response(&self, tau_s: f64, scratch: &mut JointState) -> [f64; 2] {
        scratch.x[0] = 0.0;
        scratch.x[1] = 0.0;
        self.plant.advance_exact(scratch, 1.0, tau_s);
        [scratch.x[0], scratch.x[1]]
    }
}

/// The joint model θ'' = −a1·θ − a2·θ' + b·u as a nominal [`TruePlant`] (u_max folded in).
fn model_plant(a1: f64, a2: f64, b: f64) -> TruePlant {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -a1, -a2]);
    let model = LinearModel::new(
        a,
        DVector::from_vec(vec![0.0, b]),
        RowDVector::from_vec(vec![1.0, 0.0]),
    );
    let model = model.expect("a1, a2 > 0: a stable second-order model");
    TruePlant::from_model(model, 1.0).expect("u_max 1 is valid")
}

/// What one joint's coupling carries from step to step: its input pieces and the exact
/// coupling's rate offset with the plan of the last step length.
#[derive(Debug, Clone)]
pub struct CouplingState {
    pub input: LaggedInput,
    /// The rate offset s of [`StepPlan`] (rad/s).
    offset: f64,
    /// The last plan, its key (step ns, scales) and S(dt) for a whole-step piece.
    cached: Option<(PlanKey, StepPlan, [f64; 2])>,
    scratch: JointState,
}

/// What a plan depends on besides the fixed solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PlanKey {
    dt_ns: u64,
    scales: (f64, f64),
}

impl Default for CouplingState {
    fn default() -> Self {
        CouplingState {
            input: LaggedInput::new(),
            offset: 0.0,
            cached: None,
            scratch: JointState::new(DVector::zeros(2)),
        }
    }
}

impl CouplingState {
    /// The exact motor for the step [t, t + dt) (window-relative s) of `dt_ns` in `m`
    /// substeps, with the joint's rapier (θ, ω) now in `now`.
    ///
    /// Besides the plan's forcing, the target also returns what rapier's joint loses to its
    /// kinematics each substep: the link's centre-of-mass velocity is left along the tangent of
    /// the previous substep's pose, and the locks' projection onto the new pose keeps only
    /// cos Δ of it (Δ ≈ h·ω the angle moved), so ω shrinks by ε = (m·r⊥²/I_p)·(1 − cos(h·ω))
    /// per substep: a damping cubic in ω (measured 2.7e-5 rad by 1.2 ms of a 0.3 rad swing at
    /// h = 20 µs). The impulse direction g is that of a rate change to within w ≪ 1, so adding
    /// ε·ω to q̃ cancels it.
    pub fn exact_step(
        &mut self,
        c: &JointCoupling,
        t_s: f64,
        dt_ns: u64,
        m: usize,
        passes: SolverPasses,
        now: (f64, f64),
    ) -> MotorCommand {
        let dt = dt_ns as f64 * 1e-9;
        let key = PlanKey {
            dt_ns,
            scales: c.scales(),
        };
        let (theta, omega) = now;
        if self.cached.is_none_or(|(k, _, _)| k != key) {
            let plan = c.plan(dt / m as f64, m, passes, &mut self.scratch);
            let whole = c.step_response(dt, &mut self.scratch);
            if let Some((_, old, _)) = self.cached {
                let rate = old.model_rate(theta, omega, self.offset);
                self.offset = plan.offset(theta, omega, rate);
            }
            self.cached = Some((key, plan, whole));
        }
        let (_, plan, whole) = self.cached.expect("set above");
        let gamma = self.forced_response(c, t_s, dt, whole);
        let (q, next) = plan.forcing(self.offset, gamma);
        self.offset = next;
        let lost = c.lever * (1.0 - (plan.h * omega).cos()) * omega;
        c.exact_motor(&plan, q + lost)
    }

    /// Γ over [t, t + dt): Σ u·(S(t_end − start) − S(t_end − end)) over the input's pieces.
    fn forced_response(&mut self, c: &JointCoupling, t: f64, dt: f64, whole: [f64; 2]) -> [f64; 2] {
        let end = t + dt;
        let mut gamma = [0.0, 0.0];
        let scratch = &mut self.scratch;
        self.input.for_each_in(t, end, |a, b, u| {
            let s_a = if a <= t {
                whole
            } else {
                c.step_response(end - a, scratch)
            };
            let s_b = if b >= end {
                [0.0, 0.0]
            } else {
                c.step_response(end - b, scratch)
            };
            gamma[0] += u * (s_a[0] - s_b[0]);
            gamma[1] += u * (s_a[1] - s_b[1]);
        });
        gamma
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use models::joint::{preset, simulate_on_off};

    const LINK: LinkInertia = LinkInertia {
        pivot: 2.0,
        row: 0.5,
        own: 0.5,
    };

    #[test]
    fn motor_matches_the_recipe() {
        let c = JointCoupling::from_preset(&preset("mems-leg").unwrap(), LINK).unwrap();
        let m = c.motor(5e-6, 0.5);
        assert!((m.stiffness - 2.0 * 3.06e6).abs() < 1e-6);
        assert!((m.damping - 2.0 * (51.0 - 3.06e6 * 5e-6)).abs() < 1e-9);
        assert!((m.target_rad - 0.5 * 6.9e5 / 3.06e6).abs() < 1e-15);
    }

    /// Γ of a step with a switching instant inside equals the model's response over it.
    #[test]
    fn forced_response_weights_instants_exactly() {
        let p = preset("mems-leg").unwrap();
        let c = JointCoupling::from_preset(&p, LINK).unwrap();
        let mut st = CouplingState::default();
        st.input.push(0.0, 13e-6);
        st.input.push(1.0, 37e-6);
        st.input.push(0.0, 50e-6);
        st.input.close(100e-6);
        let whole = c.step_response(50e-6, &mut st.scratch);
        let g = st.forced_response(&c, 0.0, 50e-6, whole);
        let want = simulate_on_off(&TruePlant::nominal(&p), false, &[13e-6], &[50e-6]);
        assert!((g[0] - want[0]).abs() < 1e-15, "{g:?} vs {want:?}");
        let g2 = st.forced_response(&c, 50e-6, 50e-6, whole);
        assert_eq!(g2, [0.0, 0.0]);
    }
}
