//! Adaptive Dormand–Prince 5(4) integrator for the nonlinear plant members.
//!
//! The classic embedded pair (Dormand & Prince 1980, as in Hairer–Nørsett–Wanner's DOPRI5) with
//! FSAL, a per-component mixed error norm and Hairer's initial-step heuristic. It works on
//! slices with a caller-owned [`RkWork`], so a step allocates nothing; the input is constant over
//! a call, so the field is autonomous.

/// Error tolerances of one integration: a component j is accurate enough when its local error
/// is below `atol[j] + rtol·|y_j|`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance per component, in the component's unit.
    pub atol: Vec<f64>,
}

/// Counters of one [`integrate`] call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RkStats {
    /// Accepted steps.
    pub accepted: u32,
    /// Rejected steps.
    pub rejected: u32,
}

/// Scratch for [`integrate`]: stage derivatives and trial states for a dimension n.
#[derive(Debug, Clone, PartialEq)]
pub struct RkWork {
    n: usize,
    buf: Vec<f64>,
}

impl RkWork {
    /// Scratch for states of dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            buf: vec![0.0; 10 * n],
        }
    }

    /// The state dimension this scratch was sized for.
    pub fn dim(&self) -> usize {
        self.n
    }
}

// Dormand–Prince 5(4) tableau (the nodes c_i are not needed: the field is autonomous).
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// 5th-order weights (also the 7th stage's row, which makes the last stage FSAL).
const B5: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// 5th minus 4th-order weights, for stages 1..7.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

/// Integrates the autonomous `ẏ = f(y)` from `y` over `duration` seconds in place.
///
/// `h` carries the step size between calls: pass 0 (or a non-positive value) to start with
/// Hairer's heuristic; on return it holds the step proposed for the next call. `f(y, out)`
/// writes ẏ into `out`. A non-positive or non-finite `duration` is a no-op.
///
/// # Panics
/// If `y.len()` differs from `work.dim()` or from `tol.atol.len()`.
pub fn integrate<F>(
    mut f: F,
    y: &mut [f64],
    duration: f64,
    h: &mut f64,
    tol: &Tolerance,
    work: &mut RkWork,
) -> RkStats
where
    F: FnMut(&[f64], &mut [f64]),
{
    let n = work.n;
    assert!(
        y.len() == n && tol.atol.len() == n,
        "state, scratch and tolerance dimensions differ"
    );
    let mut stats = RkStats::default();
    if !(duration > 0.0 && duration.is_finite()) {
        return stats;
    }
    let (ks, rest) = work.buf.split_at_mut(7 * n);
    let (y1, ytmp) = rest.split_at_mut(n);
    let ytmp = &mut ytmp[..n];
    let mut stages = ks.chunks_exact_mut(n);
    let mut next = || stages.next().expect("seven stages");
    let (k1, k2, k3, k4, k5, k6, k7) = (next(), next(), next(), next(), next(), next(), next());

    f(y, k1);
    let mut h_try = if *h > 0.0 && h.is_finite() {
        *h
    } else {
        initial_step(&mut f, y, k1, duration, tol, ytmp, k2)
    };
    // Below this the step is accepted whatever its error, so a pathological field cannot hang us.
    let h_floor = duration * 1e-14;
    let mut t = 0.0;
    let mut rejected_last = false;
    loop {
        let remaining = duration - t;
        // Stretch a step by up to 1e-9 of itself rather than leave a sliver at the end.
        let is_last = h_try >= remaining * (1.0 - 1e-9);
        let step = if is_last { remaining } else { h_try };

        stage(ytmp, y, step, &A2, &[&*k1]);
        f(ytmp, k2);
        stage(ytmp, y, step, &A3, &[&*k1, &*k2]);
        f(ytmp, k3);
        stage(ytmp, y, step, &A4, &[&*k1, &*k2, &*k3]);
        f(ytmp, k4);
        stage(ytmp, y, step, &A5, &[&*k1, &*k2, &*k3, &*k4]);
        f(ytmp, k5);
        stage(ytmp, y, step, &A6, &[&*k1, &*k2, &*k3, &*k4, &*k5]);
        f(ytmp, k6);
        stage(y1, y, step, &B5, &[&*k1, &*k2, &*k3, &*k4, &*k5, &*k6]);
        f(y1, k7);

        let mut sum = 0.0;
        for j in 0..n {
            let e = step
                * (E[0] * k1[j]
                    + E[2] * k3[j]
                    + E[3] * k4[j]
                    + E[4] * k5[j]
                    + E[5] * k6[j]
                    + E[6] * k7[j]);
            let sc = tol.atol[j] + tol.rtol * y[j].abs().max(y1[j].abs());
            sum += (e / sc) * (e / sc);
        }
        let err = (sum / n as f64).sqrt();
        let err = if err.is_finite() { err } else { f64::INFINITY };

        let fac_max = if rejected_last { 1.0 } else { FAC_MAX };
        let factor = (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, fac_max);
        if err <= 1.0 || step <= h_floor {
            stats.accepted += 1;
            y.copy_from_slice(y1);
            k1.copy_from_slice(k7);
            t += step;
            rejected_last = false;
            let proposal = step * factor;
            if is_last {
                // A final step shortened to fit says little about the step the dynamics allow.
                *h = if step < h_try {
                    proposal.max(h_try)
                } else {
                    proposal
                };
                return stats;
            }
            h_try = proposal;
        } else {
            stats.rejected += 1;
            rejected_last = true;
            h_try = (step * factor).max(h_floor);
        }
    }
}

/// `out = y + h Σ_i a_i k_i`.
fn stage(out: &mut [f64], y: &[f64], h: f64, a: &[f64], k: &[&[f64]]) {
    for j in 0..y.len() {
        let mut acc = 0.0;
        for (ai, ki) in a.iter().zip(k) {
            acc += ai * ki[j];
        }
        out[j] = y[j] + h * acc;
    }
}

/// Hairer's starting step (HNW I, II.4): balances the size of y and of its first and second
/// derivatives against the tolerance. `f0 = f(y)`; `ytmp`, `f1` are scratch.
fn initial_step<F>(
    f: &mut F,
    y: &[f64],
    f0: &[f64],
    duration: f64,
    tol: &Tolerance,
    ytmp: &mut [f64],
    f1: &mut [f64],
) -> f64
where
    F: FnMut(&[f64], &mut [f64]),
{
    let n = y.len() as f64;
    let sc = |j: usize| tol.atol[j] + tol.rtol * y[j].abs();
    let rms =
        |v: &dyn Fn(usize) -> f64| ((0..y.len()).map(|j| v(j).powi(2)).sum::<f64>() / n).sqrt();
    let d0 = rms(&|j| y[j] / sc(j));
    let d1 = rms(&|j| f0[j] / sc(j));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(duration);
    for j in 0..y.len() {
        ytmp[j] = y[j] + h0 * f0[j];
    }
    f(ytmp, f1);
    let d2 = rms(&|j| (f1[j] - f0[j]) / sc(j)) / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(0.2)
    };
    (100.0 * h0).min(h1).min(duration)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tol(n: usize) -> Tolerance {
        Tolerance {
            rtol: 1e-10,
            atol: vec![1e-12; n],
        }
    }

    #[test]
    fn exponential_decay_matches_closed_form() {
        let mut y = [1.0];
        let mut h = 0.0;
        let mut work = RkWork::new(1);
        let stats = integrate(
            |y, d| d[0] = -3.0 * y[0],
            &mut y,
            2.0,
            &mut h,
            &tol(1),
            &mut work,
        );
        assert!((y[0] - (-6.0f64).exp()).abs() < 1e-11, "{}", y[0]);
        assert!(stats.accepted > 10 && h > 0.0);
    }

    #[test]
    fn harmonic_oscillator_keeps_phase_over_many_periods() {
        let w = 2.0 * std::f64::consts::PI * 100.0;
        let mut y = [1.0, 0.0];
        let mut h = 0.0;
        let mut work = RkWork::new(2);
        integrate(
            |y, d| {
                d[0] = y[1];
                d[1] = -w * w * y[0];
            },
            &mut y,
            0.1234,
            &mut h,
            &Tolerance {
                rtol: 1e-10,
                atol: vec![1e-12, 1e-12 * w],
            },
            &mut work,
        );
        assert!((y[0] - (w * 0.1234).cos()).abs() < 2e-9, "{}", y[0]);
        assert!((y[1] + w * (w * 0.1234).sin()).abs() < 2e-9 * w);
    }

    #[test]
    fn bad_durations_are_no_ops() {
        let mut y = [1.0];
        let mut h = 0.0;
        let mut work = RkWork::new(1);
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let s = integrate(|_, out| out[0] = 1.0, &mut y, d, &mut h, &tol(1), &mut work);
            assert_eq!((s.accepted, y[0]), (0, 1.0));
        }
    }
}
