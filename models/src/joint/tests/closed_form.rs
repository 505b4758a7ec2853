//! mems-leg against an independent hand-written closed form, and switching-time sensitivities.

use super::{SAA_INSTANTS, T_F, nominal};
use crate::joint::simulate_on_off;

/// Underdamped second-order constants from the (3.58) matrix entries.
struct Oscillator {
    gain: f64,
    sigma: f64,
    wd: f64,
    b: f64,
}

impl Oscillator {
    fn of_mems() -> Self {
        let m = nominal("mems-leg").model().clone();
        let (a1, a2, b) = (-m.a[(1, 0)], -m.a[(1, 1)], m.b[1]);
        let wn = a1.sqrt();
        let zeta = a2 / (2.0 * wn);
        Self {
            gain: b / a1,
            sigma: zeta * wn,
            wd: wn * (1.0 - zeta * zeta).sqrt(),
            b,
        }
    }

    /// Unit-step response of x1 from rest.
    fn step(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        let decay = (-self.sigma * t).exp();
        self.gain
            * (1.0 - decay * ((self.wd * t).cos() + self.sigma / self.wd * (self.wd * t).sin()))
    }

    /// Impulse response C e^{At} B.
    fn impulse(&self, t: f64) -> f64 {
        self.b / self.wd * (-self.sigma * t).exp() * (self.wd * t).sin()
    }

    /// y(t_f) for the input starting off, toggled at each instant: superposed steps.
    fn response(&self, instants: &[f64], t: f64) -> f64 {
        instants
            .iter()
            .enumerate()
            .map(|(q, &tau)| if q % 2 == 0 { 1.0 } else { -1.0 } * self.step(t - tau))
            .sum()
    }
}

fn y_f(instants: &[f64]) -> f64 {
    simulate_on_off(&nominal("mems-leg"), false, instants, &[T_F])[0]
}

#[test]
fn mems_saa_output_matches_hand_closed_form() {
    let osc = Oscillator::of_mems();
    let expected = osc.response(&SAA_INSTANTS, T_F);
    let got = y_f(&SAA_INSTANTS);
    assert!(
        (got - expected).abs() < 1e-9,
        "got {got}, expected {expected}"
    );
    // Sanity: the reported optimum lands near, not exactly on, the 0.3 rad target.
    assert!((got - 0.3).abs() < 0.05, "{got}");
}

#[test]
fn switching_time_derivatives_match_impulse_response() {
    let osc = Oscillator::of_mems();
    let h = 1e-6;
    for q in 0..SAA_INSTANTS.len() {
        let shifted = |d: f64| {
            let mut tau = SAA_INSTANTS;
            tau[q] += d;
            y_f(&tau)
        };
        let (lo, mid, hi) = (shifted(-h), shifted(0.0), shifted(h));
        let central = (hi - lo) / (2.0 * h);
        // Rising edges (q even: off → on) lose on-time when delayed.
        let sign = if q % 2 == 0 { -1.0 } else { 1.0 };
        let analytic = sign * osc.impulse(T_F - SAA_INSTANTS[q]);
        assert!(
            (central - analytic).abs() < 1e-3 * analytic.abs(),
            "tau_{}: central {central}, analytic {analytic}",
            q + 1
        );
        // Smooth: forward and backward slopes agree to first order in h.
        let (fwd, bwd) = ((hi - mid) / h, (mid - lo) / h);
        assert!(
            (fwd - bwd).abs() < 1e-2 * analytic.abs(),
            "tau_{}: {fwd} vs {bwd}",
            q + 1
        );
    }
}

#[test]
fn step_response_peak_is_the_quoted_maximum_displacement() {
    // The "0.45 rad maximum displacement" of §3.4.3 is the overshoot peak of (3.58)'s step
    // response (static gain 0.2255 rad), near 1.8 ms.
    let times: Vec<f64> = (0..4000).map(|i| i as f64 * 1e-6).collect();
    let y = simulate_on_off(&nominal("mems-leg"), true, &[], &times);
    let (i, peak) = y
        .iter()
        .enumerate()
        .fold((0, 0.0), |m, (i, &v)| if v > m.1 { (i, v) } else { m });
    assert!(
        (peak - 0.44).abs() < 0.01 && (times[i] - 1.8e-3).abs() < 0.1e-3,
        "{peak} at {}",
        times[i]
    );
}
