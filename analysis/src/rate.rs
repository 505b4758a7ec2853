//! Pieces shared by the Chapter 4 convergence-rate estimators ([`crate::rate_ha`],
//! [`crate::rate_saa`]): the kernel bound behind F (4.14), the error-bound map of (4.20)/(4.26),
//! the per-iteration result rows, and an in-process driver that runs a real controller against a
//! plant-proc joint without IPC.

use controllers::api::{JointController, Program};
use models::joint::{LinearModel, TruePlant, simulate_on_off};
use models::noise::SensorNoise;
use nalgebra::DMatrix;
use serde::Serialize;

use crate::AnalysisError;

/// How the unit-inconsistent parts of Chapter 4 are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Reading {
    /// Dimensionally consistent: F_{n,i} = ‖C e^{A(t_n−s)} B‖∞ on interval i (no factor t_n),
    /// the Hölder bound on |ε_n| itself, so FΓ is dimensionless; for SAA, E\[Γ\] is the step of
    /// (4.22) per unit error, Σ_q E|T_q|/|ε|, so that (4.9) holds with equality.
    Consistent,
    /// As printed: F_{n,i} = t_n·‖…‖∞ (4.14), which bounds the L¹ norm t_n|ε_n| over
    /// [t_0, t_n], with w then read as the bound on |ε| as (4.15)-(4.20) do; for SAA, E\[Γ\] is
    /// (4.22) itself (a step in seconds, with J = ½w² (4.27)) multiplied by w in (4.24). FΓ then
    /// carries units (seconds, or output units), so the result depends on the units; SI here.
    AsPrinted,
}

/// `v` if finite, else +∞: a diverging bound stays a (vacuous) bound instead of turning NaN.
pub(crate) fn finite_or_inf(v: f64) -> f64 {
    if v.is_finite() { v } else { f64::INFINITY }
}

/// One iteration of a predicted-versus-measured comparison, for JSON and plots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RatePoint {
    /// Iteration index (1-based).
    pub k: u64,
    /// The estimator's bound in this iteration (output units).
    pub predicted: f64,
    /// The measured error in this iteration (output units).
    pub measured: f64,
}

/// Pairs `predicted[k−1]` with `measured[k−1]` for every k both cover.
pub fn pair(predicted: &[f64], measured: &[f64]) -> Vec<RatePoint> {
    predicted
        .iter()
        .zip(measured)
        .enumerate()
        .map(|(i, (&p, &m))| RatePoint {
            k: i as u64 + 1,
            predicted: p,
            measured: m,
        })
        .collect()
}

/// The first iteration (1-based) whose value is at or below `target`, if any.
pub fn first_at_or_below(values: &[f64], target: f64) -> Option<u64> {
    values
        .iter()
        .position(|v| *v <= target)
        .map(|i| i as u64 + 1)
}

/// The error-bound map of (4.20) (and (4.26) with E\[Γ\]): w^{k+1}|max = (I − X + X²) w^k|max with
/// X = FΓ. With X ≥ 0 entrywise the Perron root ρ of X gives the asymptotic factor
/// 1 − ρ + ρ² ≥ 3/4, so the estimate can never contract faster than 3/4 per iteration.
pub fn error_map(x: &DMatrix<f64>) -> DMatrix<f64> {
    let n = x.nrows();
    DMatrix::identity(n, n) - x + x * x
}

/// sup over t ∈ [lo, hi] of |C e^{At} B|: the L∞ norm of the impulse response on one window,
/// the entries of F in (4.14). Found exactly (to rounding) from the window's ends and the zeros
/// of the derivative C A e^{At} B, which a grid finer than 1/16 of the fastest mode's half-period
/// cannot miss for a damped oscillator; each zero is refined by bisection.
pub fn impulse_sup(model: &LinearModel, lo: f64, hi: f64) -> f64 {
    let (a, b, c) = (&model.a, &model.b, &model.c);
    let h = |t: f64| (c * (a * t).exp() * b)[(0, 0)];
    let dh = |t: f64| (c * a * (a * t).exp() * b)[(0, 0)];
    let fastest = model
        .eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0_f64, f64::max);
    let width = hi - lo;
    if width <= 0.0 {
        return h(lo).abs();
    }
    let cells =
        ((width * fastest / std::f64::consts::PI * 16.0).ceil() as usize).clamp(16, 100_000);
    let step = width / cells as f64;
    let e = (a * step).exp();
    let mut x = (a * lo).exp() * b;
    let ca = c * a;
    let mut best = h(lo).abs().max(h(hi).abs());
    let mut d_prev = (&ca * &x)[(0, 0)];
    for j in 1..=cells {
        x = &e * &x;
        let d = (&ca * &x)[(0, 0)];
        if d_prev == 0.0 || d_prev.signum() != d.signum() {
            let (mut l, mut r) = (lo + (j - 1) as f64 * step, lo + j as f64 * step);
            for _ in 0..60 {
                let m = 0.5 * (l + r);
                if dh(m).signum() == dh(l).signum() {
                    l = m;
                } else {
                    r = m;
                }
            }
            best = best.max(h(0.5 * (l + r)).abs());
        }
        d_prev = d;
    }
    best
}

/// What one in-process iteration produced.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Motion {
    /// Noise-free output at each of the caller's evaluation times.
    pub z: Vec<f64>,
}

/// Runs iteration `k` of `ctrl` against `plant` from rest (3.8): the controller's program is
/// applied, each sample it asks for is the noise-free output plus one draw of `noise`, and the
/// noise-free output is also returned at `eval_s` (s), whether or not the controller measured
/// (sensing may be off). Only on-off programs set at the iteration start are supported, which
/// is what HA and SAA give.
pub(crate) fn run_motion(
    plant: &TruePlant,
    ctrl: &mut dyn JointController,
    k: u64,
    noise: &mut SensorNoise,
    eval_s: &[f64],
) -> Result<Motion, AnalysisError> {
    let plan = ctrl.begin_iteration(k);
    let Program::OnOff {
        initial_on,
        toggles_s,
    } = plan.program
    else {
        return Err(AnalysisError::Unsupported(
            "the controller's program is not on-off",
        ));
    };
    let offsets: Vec<u64> = (0..plan.samples.count)
        .map(|i| plan.samples.offset_ns(i))
        .collect();
    let times: Vec<f64> = offsets.iter().map(|&o| o as f64 * 1e-9).collect();
    let y = simulate_on_off(plant, initial_on, &toggles_s, &times);
    for (i, (&off, &yi)) in offsets.iter().zip(&y).enumerate() {
        let measured = if plan.samples.measure {
            yi + noise.sample()
        } else {
            f64::NAN
        };
        if ctrl.on_sample(i as u32, off, measured) != Program::Keep {
            return Err(AnalysisError::Unsupported(
                "the controller changed its program within an iteration",
            ));
        }
    }
    Ok(Motion {
        z: simulate_on_off(plant, initial_on, &toggles_s, eval_s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use models::joint::preset;

    #[test]
    fn impulse_sup_matches_a_dense_scan() {
        for name in ["macro-testbed", "mems-leg"] {
            let m = preset(name).unwrap().model;
            let span = 60.0 / m.eigenvalues()[0].norm();
            for (lo, hi) in [(0.0, span), (0.3 * span, 0.31 * span), (0.5 * span, span)] {
                let sup = impulse_sup(&m, lo, hi);
                let scan = (0..=20_000)
                    .map(|j| lo + (hi - lo) * j as f64 / 20_000.0)
                    .map(|t| (&m.c * (&m.a * t).exp() * &m.b)[(0, 0)].abs())
                    .fold(0.0, f64::max);
                assert!(
                    sup >= scan * (1.0 - 1e-12),
                    "{name} [{lo}, {hi}]: {sup} < {scan}"
                );
                assert!(
                    sup <= scan * (1.0 + 1e-6),
                    "{name} [{lo}, {hi}]: {sup} > {scan}"
                );
            }
        }
    }

    #[test]
    fn error_map_of_a_scalar() {
        let m = error_map(&DMatrix::from_element(1, 1, 0.5));
        assert!((m[(0, 0)] - 0.75).abs() < 1e-15);
    }

    #[test]
    fn first_at_or_below_is_one_based() {
        assert_eq!(first_at_or_below(&[0.3, 0.2, 0.01, 0.5], 0.01), Some(3));
        assert_eq!(first_at_or_below(&[0.3], 0.01), None);
    }
}
