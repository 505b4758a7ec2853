//! A joint's recent drive input as constant pieces: what both couplings read the applied
//! input from (the averaged coupling over a window lagged by half a substep, the exact one
//! over each step).

use std::collections::VecDeque;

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
        self.for_each_in(a, b, |t0, t1, u| sum += u * (t1 - t0));
        sum / (b - a)
    }

    /// Calls `f(start, end, u)` for every piece's overlap with [a, b) that has a positive
    /// length and a non-zero input, in time order (uncovered time counts as u = 0, so it is
    /// skipped too).
    pub fn for_each_in(&self, a: f64, b: f64, mut f: impl FnMut(f64, f64, f64)) {
        for &(t0, t1, u) in &self.pieces {
            if t0 >= b {
                break;
            }
            let (s, e) = (t0.max(a), t1.min(b));
            if e > s && u != 0.0 {
                f(s, e, u);
            }
        }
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

    #[test]
    fn pieces_are_clipped_to_the_interval() {
        let mut l = LaggedInput::new();
        l.push(1.0, 1e-3);
        l.push(0.0, 1e-3);
        l.push(0.5, 1e-3);
        l.close(3e-3);
        let mut got = Vec::new();
        l.for_each_in(0.5e-3, 2.5e-3, |a, b, u| got.push((a, b, u)));
        assert_eq!(got, vec![(0.5e-3, 1e-3, 1.0), (2e-3, 2.5e-3, 0.5)]);
    }
}
