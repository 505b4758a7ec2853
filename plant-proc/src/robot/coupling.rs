//! One piezo joint as a rapier joint motor.
//!
//! The joint model (3.58), θ'' = −a1·θ − a2·θ' + b·u, times the inertia I of the links the joint
//! moves (about its axis) is the torque I·a1·((b/a1)·u − θ) − I·a2·θ': a spring–damper towards
//! (b/a1)·u. rapier's ForceBased motor is exactly that, but integrated implicitly per solver
//! substep h = dt / substeps, which adds numerical damping ≈ a1·h, and it applies the force
//! before moving, which lags the input by h/2. Hence (measured, see
//! shared/notes/rapier-piezo-coupling.md: 3.8e-5 rad max error at dt 20 µs):
//!
//! - stiffness a1·I, damping (a2 − a1·h)·I (negative for h > a2/a1 ≈ 17 µs; still stable),
//! - target (b/a1)·ū, ū the input averaged over [t − h/2, t + dt − h/2).
//!
//! Averaging (rather than sampling) makes a switching instant inside a step count with its
//! exact time. The lagged window reaches h/2 into the previous rendezvous window, so each joint
//! keeps its input pieces in a [`LaggedInput`].

use std::collections::VecDeque;

use models::joint::JointPreset;

use super::error::RobotError;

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

/// A joint model scaled to the inertia it drives, with run-time deviations.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCoupling {
    a1: f64,
    a2: f64,
    b: f64,
    /// Inertia about the joint axis of everything distal to it, at rest (kg·m²).
    inertia: f64,
    /// Multiplies a1 (a stiffness deviation); the static gain b/a1 falls with it.
    pub stiffness_scale: f64,
    /// Multiplies b (a gain deviation).
    pub gain_scale: f64,
}

impl JointCoupling {
    /// From a preset whose model is companion form A = [[0, 1], [−a1, −a2]], B = [0, b].
    pub fn from_preset(preset: &JointPreset, inertia: f64) -> Result<Self, RobotError> {
        let m = &preset.model;
        let bad = || RobotError::UnsupportedPreset(preset.name.to_string());
        if m.a.nrows() != 2 || m.b.len() != 2 || m.c.len() != 2 {
            return Err(bad());
        }
        let companion = m.a[(0, 0)] == 0.0 && m.a[(0, 1)] == 1.0 && m.b[0] == 0.0;
        let output_is_angle = m.c[0] == 1.0 && m.c[1] == 0.0;
        let (a1, a2, b) = (-m.a[(1, 0)], -m.a[(1, 1)], m.b[1]);
        if !(companion && output_is_angle && a1 > 0.0 && a2 > 0.0 && b > 0.0) {
            return Err(bad());
        }
        Ok(JointCoupling {
            a1,
            a2,
            b,
            inertia,
            stiffness_scale: 1.0,
            gain_scale: 1.0,
        })
    }

    /// Inertia the motor drives (kg·m²).
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// The motor for one step with substep `h_s` and averaged input `u_bar`.
    pub fn motor(&self, h_s: f64, u_bar: f64) -> MotorCommand {
        let a1 = self.a1 * self.stiffness_scale;
        MotorCommand {
            target_rad: self.b * self.gain_scale / a1 * u_bar,
            stiffness: a1 * self.inertia,
            damping: (self.a2 - a1 * h_s) * self.inertia,
        }
    }
}

/// A joint's recent input as constant pieces `(start, end, u)`, times in seconds relative to
/// the current rendezvous window's start (re-based each window, so they stay small and
/// precise). Time not covered, before the first piece, counts as u = 0 (the joint is at rest,
/// off, before the run starts).
#[derive(Debug, Clone, Default)]
pub struct LaggedInput {
    pieces: VecDeque<(f64, f64, f64)>,
    cursor: f64,
}

impl LaggedInput {
    pub fn new() -> Self {
        LaggedInput {
            pieces: VecDeque::with_capacity(16),
            cursor: 0.0,
        }
    }

    /// Appends the next drive piece of the current window.
    pub fn push(&mut self, u: f64, dt_s: f64) {
        let end = self.cursor + dt_s;
        self.pieces.push_back((self.cursor, end, u));
        self.cursor = end;
    }

    /// Ends the current window at `window_s`: snaps the last piece's end there (the drive's
    /// pieces sum to the window up to rounding) so windows tile exactly.
    pub fn close(&mut self, window_s: f64) {
        if let Some(last) = self.pieces.back_mut() {
            last.1 = window_s;
        }
        self.cursor = window_s;
    }

    /// Mean input over [a, b) (b > a).
    pub fn average(&self, a: f64, b: f64) -> f64 {
        let mut sum = 0.0;
        for &(t0, t1, u) in &self.pieces {
            if t0 >= b {
                break;
            }
            let overlap = t1.min(b) - t0.max(a);
            if overlap > 0.0 {
                sum += u * overlap;
            }
        }
        sum / (b - a)
    }

    /// Drops pieces that end at or before `t` (no later window starts before `t`).
    pub fn discard_before(&mut self, t: f64) {
        while self.pieces.front().is_some_and(|p| p.1 <= t) {
            self.pieces.pop_front();
        }
    }

    /// Moves the time origin to `window_s` (the next window's start).
    pub fn rebase(&mut self, window_s: f64) {
        for p in &mut self.pieces {
            p.0 -= window_s;
            p.1 -= window_s;
        }
        self.cursor = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use models::joint::preset;

    #[test]
    fn motor_matches_the_recipe() {
        let c = JointCoupling::from_preset(&preset("mems-leg").unwrap(), 2.0).unwrap();
        let m = c.motor(5e-6, 0.5);
        assert!((m.stiffness - 2.0 * 3.06e6).abs() < 1e-6);
        assert!((m.damping - 2.0 * (51.0 - 3.06e6 * 5e-6)).abs() < 1e-9);
        assert!((m.target_rad - 0.5 * 6.9e5 / 3.06e6).abs() < 1e-15);
    }

    #[test]
    fn lagged_average_spans_windows() {
        let mut l = LaggedInput::new();
        l.push(0.0, 1e-3);
        l.push(1.0, 1e-3);
        l.close(2e-3);
        // Before time 0 the input is 0.
        assert_eq!(l.average(-1e-3, 1e-3), 0.0);
        assert!((l.average(0.5e-3, 1.5e-3) - 0.5).abs() < 1e-12);
        l.discard_before(1.5e-3);
        l.rebase(2e-3);
        l.push(0.0, 1e-3);
        l.close(1e-3);
        assert!((l.average(-0.5e-3, 0.5e-3) - 0.5).abs() < 1e-12);
    }
}
