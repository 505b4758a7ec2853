//! Gaits as per-leg phase offsets, fractions of the step period in [0, 1): leg `i` starts its
//! step `offset[i] · period` after leg 0's. Leg numbering as in [`super`]: pair `k = i / 2`
//! from the front, right side for even `i`.

use serde::Deserialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GaitKind {
    /// Two alternating tripods: neighbours (along a side and across) half a period apart.
    Tripod,
    /// One leg at a time, rear to front, right side then left: offsets rank / N.
    Wave,
    /// A rear-to-front wave on each side (spacing 1 / (N/2)), the sides half a period apart.
    Ripple,
}

/// Phase offsets for `legs` legs (even, ≥ 2).
pub fn phase_offsets(kind: GaitKind, legs: usize) -> Vec<f64> {
    let pairs = (legs / 2).max(1);
    (0..legs)
        .map(|i| {
            let (k, side) = (i / 2, i % 2);
            let from_rear = (pairs - 1 - k) as f64;
            match kind {
                GaitKind::Tripod => 0.5 * ((k + side) % 2) as f64,
                GaitKind::Wave => (from_rear + (side * pairs) as f64) / legs as f64,
                GaitKind::Ripple => (from_rear / pairs as f64 + 0.5 * side as f64).fract(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hexapod_tripod_alternates() {
        assert_eq!(
            phase_offsets(GaitKind::Tripod, 6),
            vec![0.0, 0.5, 0.5, 0.0, 0.0, 0.5]
        );
    }

    #[test]
    fn wave_and_ripple_cover_distinct_phases() {
        let mut w = phase_offsets(GaitKind::Wave, 6);
        w.sort_by(f64::total_cmp);
        assert_eq!(w, (0..6).map(|r| r as f64 / 6.0).collect::<Vec<_>>());
        let r = phase_offsets(GaitKind::Ripple, 6);
        assert!((r[4] - 0.0).abs() < 1e-12 && (r[5] - 0.5).abs() < 1e-12);
        assert!((r[0] - 2.0 / 3.0).abs() < 1e-12);
    }
}
