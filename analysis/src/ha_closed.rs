//! The closed-set test (3.29) of §3.3.2.3 for a reference r and adaptation gains: the part of
//! τ* (where (3.21) holds, [`crate::analyze_ha`]) that the adaptation law (3.18) cannot leave,
//! Figure 3.6's circle points.
//!
//! From a point of the set, one iteration of (3.18) moves each switching time by its gain times
//! the measured error, and the measured outputs lie anywhere in z ± CΔ:
//!
//! - τp ← τp + γp (r − z_p ± CΔ(t1)),
//! - τs ← τs + γs (z_s − z_p ± (CΔ(t2) + CΔ(t1))),
//! - τd ← τd + (γd/f_d)(r − z_d ± CΔ_d), CΔ_d the uncertainty of y_d as in [`crate::HaPoint`].
//!
//! Choices where the text leaves the grid reading open:
//! - The next switching times fill a box (one interval per axis). A point stays in the set only
//!   if every grid point nearest to some part of that box is in the set; a box reaching more than
//!   half a grid spacing past the end of an axis leaves the tested region (the text discards
//!   "candidate switching times from the margins of the tested region").
//! - The set is the largest such subset of τ*: points are removed until none is (the greatest
//!   fixed point), so the result does not depend on the order points are visited in.
//! - (3.29) also asks that r be reachable inside the set; the necessary condition below (3.29),
//!   some point with every output surely below r and another with every output surely above,
//!   is reported as [`HaClosedSet::brackets_r`], not used to empty the set.

use serde::Serialize;

use crate::AnalysisError;
use crate::ha_region::{HaPoint, HaRegion};

/// The reference and the gains of (3.18), s per unit output error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HaLaw {
    /// Reference r (output units).
    pub r: f64,
    /// γp.
    pub gamma_p: f64,
    /// γs.
    pub gamma_s: f64,
    /// The effective τd gain γd/f_d of (3.18).
    pub gamma_d_over_fd: f64,
}

impl HaLaw {
    /// r = 0.5 (Figure 3.6) with the gains of §3.3.4 (γd/f_d = 0.008 s per unit error).
    pub const SECTION_3_3_4: HaLaw = HaLaw {
        r: 0.5,
        gamma_p: 0.009,
        gamma_s: 0.008,
        gamma_d_over_fd: 0.008,
    };

    fn validate(&self) -> Result<(), AnalysisError> {
        if !self.r.is_finite() {
            return Err(AnalysisError::OutOfRange {
                name: "r",
                value: self.r,
                allowed: "finite",
            });
        }
        for (name, v) in [
            ("gamma_p", self.gamma_p),
            ("gamma_s", self.gamma_s),
            ("gamma_d_over_fd", self.gamma_d_over_fd),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AnalysisError::OutOfRange {
                    name,
                    value: v,
                    allowed: "finite and >= 0 (s per unit output error)",
                });
            }
        }
        Ok(())
    }
}

/// The result of [`closed_set`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaClosedSet {
    /// The law tested.
    pub law: HaLaw,
    /// Per grid point of the region (same order as [`HaRegion::points`]): in the closed set.
    pub members: Vec<bool>,
    /// Points in the closed set.
    pub count: usize,
    /// Removal passes until nothing changed.
    pub passes: usize,
    /// r lies inside the (3.30) range of τ*.
    pub r_in_range: bool,
    /// The closed set holds a point with every output surely below r and one with every output
    /// surely above (the necessary condition stated below (3.29)).
    pub brackets_r: bool,
    /// Each gain against its (3.34) bound (γp, γs, γd/f_d); all false when τ* is empty.
    pub gains_within_bounds: [bool; 3],
}

/// Index range of the grid points nearest to [lo, hi] on a sorted `axis`, or `None` if the
/// interval reaches more than half a spacing past either end.
fn nearest_range(axis: &[f64], lo: f64, hi: f64) -> Option<(usize, usize)> {
    let n = axis.len();
    let half = |a: usize, b: usize| (axis[b] - axis[a]).abs() / 2.0;
    let (below, above) = if n > 1 {
        (half(0, 1), half(n - 2, n - 1))
    } else {
        (0.0, 0.0)
    };
    if !(lo >= axis[0] - below && hi <= axis[n - 1] + above) {
        return None;
    }
    let nearest = |v: f64| {
        (0..n)
            .min_by(|&i, &j| (axis[i] - v).abs().total_cmp(&(axis[j] - v).abs()))
            .expect("non-empty axis")
    };
    Some((nearest(lo), nearest(hi)))
}

/// The box of next switching times from `p` under `law`, one (lo, hi) per axis (s).
fn next_box(p: &HaPoint, law: &HaLaw) -> [(f64, f64); 3] {
    let [tp, ts, td] = p.tau_s;
    let [zp, zs, zd] = p.z;
    let [cp, cs, cd] = p.c_delta;
    let span = |t: f64, g: f64, e: f64, u: f64| {
        let (a, b) = (t + g * (e - u), t + g * (e + u));
        (a.min(b), a.max(b))
    };
    [
        span(tp, law.gamma_p, law.r - zp, cp),
        span(ts, law.gamma_s, zs - zp, cs + cp),
        span(td, law.gamma_d_over_fd, law.r - zd, cd),
    ]
}

/// The largest subset of τ* that one iteration of (3.18) under `law` cannot leave, (3.29).
pub fn closed_set(region: &HaRegion, law: &HaLaw) -> Result<HaClosedSet, AnalysisError> {
    law.validate()?;
    let cfg = &region.config;
    let axes = [&cfg.tau_p_s, &cfg.tau_s_s, &cfg.tau_d_s];
    let (ns, nd) = (cfg.tau_s_s.len(), cfg.tau_d_s.len());
    let flat = |i: usize, j: usize, k: usize| (i * ns + j) * nd + k;
    let mut members: Vec<bool> = region.points.iter().map(HaPoint::in_region).collect();
    // Each point's reach, fixed: only the set it must land in shrinks.
    let reach: Vec<Option<[(usize, usize); 3]>> = region
        .points
        .iter()
        .map(|p| {
            let b = next_box(p, law);
            let mut r = [(0, 0); 3];
            for a in 0..3 {
                if axes[a].is_empty() {
                    return None;
                }
                r[a] = nearest_range(axes[a], b[a].0, b[a].1)?;
            }
            Some(r)
        })
        .collect();
    let mut passes = 0;
    loop {
        passes += 1;
        let keep: Vec<bool> = (0..members.len())
            .map(|n| {
                members[n]
                    && reach[n].is_some_and(|[(pa, pb), (sa, sb), (da, db)]| {
                        (pa..=pb)
                            .all(|i| (sa..=sb).all(|j| (da..=db).all(|k| members[flat(i, j, k)])))
                    })
            })
            .collect();
        if keep == members {
            break;
        }
        members = keep;
    }
    let set: Vec<&HaPoint> = region
        .points
        .iter()
        .zip(&members)
        .filter_map(|(p, m)| m.then_some(p))
        .collect();
    let below = set
        .iter()
        .any(|p| (0..3).all(|i| p.z[i] + p.c_delta[i] < law.r));
    let above = set
        .iter()
        .any(|p| (0..3).all(|i| p.z[i] - p.c_delta[i] > law.r));
    let gains_within_bounds = region.gains.map_or([false; 3], |g| {
        [
            law.gamma_p < g.gamma_p,
            law.gamma_s < g.gamma_s,
            law.gamma_d_over_fd < g.gamma_d_over_fd,
        ]
    });
    Ok(HaClosedSet {
        law: *law,
        count: set.len(),
        members,
        passes,
        r_in_range: region
            .r_bounds
            .is_some_and(|(lo, hi)| lo < law.r && law.r < hi),
        brackets_r: below && above,
        gains_within_bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_range_keeps_half_a_spacing_outside() {
        let axis = [1.0, 2.0, 3.0];
        assert_eq!(nearest_range(&axis, 0.6, 1.2), Some((0, 0)));
        assert_eq!(nearest_range(&axis, 1.6, 2.6), Some((1, 2)));
        assert_eq!(nearest_range(&axis, 0.4, 1.0), None);
        assert_eq!(nearest_range(&axis, 3.0, 3.6), None);
        assert_eq!(nearest_range(&[5.0], 5.0, 5.0), Some((0, 0)));
        assert_eq!(nearest_range(&[5.0], 5.0, 5.1), None);
    }
}
