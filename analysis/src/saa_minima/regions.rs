//! From the scanned signs to the dissertation's two conclusions: the output range free of
//! local minima and a box of initial switching times (§3.4.2.2, Figure 3.11).

use serde::Serialize;

use super::linalg::Interval;
use super::scan::{GridPoint, Scan, Sign};

/// The outputs some plant can reach on the grid: [min (z − CΔ), max (z + CΔ)].
pub(crate) fn reachable(points: &[GridPoint]) -> Option<Interval> {
    let lo = points
        .iter()
        .map(|p| p.sensitivity.y_f.lo)
        .reduce(f64::min)?;
    let hi = points
        .iter()
        .map(|p| p.sensitivity.y_f.hi)
        .reduce(f64::max)?;
    Some(Interval { lo, hi })
}

/// The parts of `within` that none of `points`' output ranges covers, widest first.
///
/// As in §3.4.2.2, a possible stationary point with output v is taken to trap only targets on
/// the far side of v from the gap (those below a gap as local minima of y_f, those above as
/// local maxima): the bounds carry no second-order information to check that classification.
pub(crate) fn free_gaps<'a>(
    points: impl Iterator<Item = &'a GridPoint>,
    within: Interval,
) -> Vec<Interval> {
    let mut covered: Vec<Interval> = points.map(|p| p.sensitivity.y_f).collect();
    covered.sort_by(|a, b| a.lo.total_cmp(&b.lo));
    let mut gaps = Vec::new();
    let mut edge = within.lo;
    for c in covered {
        if c.lo > edge {
            gaps.push(Interval {
                lo: edge,
                hi: c.lo.min(within.hi),
            });
        }
        edge = edge.max(c.hi);
    }
    if within.hi > edge {
        gaps.push(Interval {
            lo: edge,
            hi: within.hi,
        });
    }
    gaps.retain(|g| g.width() > 0.0);
    gaps.sort_by(|a, b| b.width().total_cmp(&a.width()));
    gaps
}

/// A box of grid points (one index range per axis).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InitialBox {
    /// Range of τ_q covered, per axis (s).
    pub tau_ranges_s: Vec<Interval>,
    /// Sign of each ∂y_f/∂τ_q in the whole box, when one certain pattern holds throughout.
    pub signs: Option<Vec<Sign>>,
    /// Grid points in the box.
    pub points: usize,
    /// Targets r whose level set y_f = r certainly crosses the box, for every plant:
    /// (min over the box of the upper y_f bound, max of the lower bound).
    pub targets: Option<Interval>,
    /// `targets` ∩ the free output range, when both exist and overlap.
    pub free_targets: Option<Interval>,
}

/// What the model says about a given box (the dissertation's).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxCheck {
    /// The box asked for (s).
    pub tau_ranges_s: Vec<Interval>,
    /// Grid points inside it.
    pub points: usize,
    /// Possible stationary points inside it.
    pub stationary_points: usize,
    /// Points where some ∂y_f/∂τ_q may vanish.
    pub uncertain_sign_points: usize,
    /// The targets its level sets certainly cross, if it holds no possible stationary point.
    pub targets: Option<Interval>,
}

/// Index ranges [a_q, b_q] per axis.
type Ranges = Vec<(usize, usize)>;

/// Counts of good points, as Q-dimensional inclusive prefix sums.
struct Prefix {
    sums: Vec<u32>,
}

impl Prefix {
    fn new(scan: &Scan, good: impl Fn(&GridPoint) -> bool) -> Self {
        let l = &scan.layout;
        let mut sums: Vec<u32> = scan
            .dense
            .iter()
            .map(|p| u32::from(p.is_some_and(|i| good(&scan.points[i]))))
            .collect();
        for (axis, &stride) in l.strides.iter().enumerate() {
            for k in 0..sums.len() {
                if (k / stride) % l.dims[axis] > 0 {
                    sums[k] += sums[k - stride];
                }
            }
        }
        Self { sums }
    }

    /// Good points in the box, by inclusion–exclusion over its 2^Q lower corners.
    fn count(&self, scan: &Scan, r: &Ranges) -> i64 {
        let q = r.len();
        let mut total = 0i64;
        'corners: for mask in 0..1usize << q {
            let mut k = 0;
            for (axis, &(a, b)) in r.iter().enumerate() {
                let i = if mask >> axis & 1 == 1 {
                    if a == 0 {
                        continue 'corners;
                    }
                    a - 1
                } else {
                    b
                };
                k += i * scan.layout.strides[axis];
            }
            let sign = if mask.count_ones() % 2 == 0 { 1 } else { -1 };
            total += sign * i64::from(self.sums[k]);
        }
        total
    }
}

fn volume(r: &Ranges) -> usize {
    r.iter().map(|(a, b)| b - a + 1).product()
}

fn point_at<'a>(scan: &'a Scan, idx: &[usize]) -> Option<&'a GridPoint> {
    scan.dense[scan.layout.flat(idx)].map(|i| &scan.points[i])
}

/// The box's targets for sign pattern `pattern`: y_f is monotone along every axis in the box
/// for every plant, so it is least at the corner that takes each τ_q at the end where ∂y_f/∂τ_q
/// pushes it down, and greatest at the opposite corner.
fn targets(scan: &Scan, r: &Ranges, pattern: u32) -> Option<Interval> {
    let corner = |high: bool| -> Vec<usize> {
        r.iter()
            .enumerate()
            .map(|(q, &(a, b))| {
                if (pattern >> q & 1 == 1) == high {
                    b
                } else {
                    a
                }
            })
            .collect()
    };
    let lo = point_at(scan, &corner(false))?.sensitivity.y_f.hi;
    let hi = point_at(scan, &corner(true))?.sensitivity.y_f.lo;
    (lo < hi).then_some(Interval { lo, hi })
}

/// Targets of any box: with no stationary point inside, y_f's extremes over the box are at
/// least as far apart as those on its grid points, for every plant.
fn scanned_targets(scan: &Scan, r: &Ranges) -> Option<Interval> {
    let inside = scan
        .points
        .iter()
        .filter(|p| p.index.iter().zip(r).all(|(i, &(a, b))| a <= *i && *i <= b));
    let (lo, hi) = inside.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.sensitivity.y_f.hi), hi.max(p.sensitivity.y_f.lo))
    });
    (lo < hi).then_some(Interval { lo, hi })
}

fn make_box(
    axes: &[Vec<f64>],
    r: &Ranges,
    signs: Option<Vec<Sign>>,
    targets: Option<Interval>,
    free: Option<Interval>,
) -> InitialBox {
    InitialBox {
        tau_ranges_s: r
            .iter()
            .enumerate()
            .map(|(q, &(a, b))| Interval {
                lo: axes[q][a],
                hi: axes[q][b],
            })
            .collect(),
        signs,
        points: volume(r),
        targets,
        free_targets: targets.zip(free).and_then(|(t, f)| {
            let i = Interval {
                lo: t.lo.max(f.lo),
                hi: t.hi.min(f.hi),
            };
            (i.lo < i.hi).then_some(i)
        }),
    }
}

/// The dissertation's criterion: the largest box (all points strictly ordered) containing no
/// possible stationary point, so no minimum of J other than y_f = r in it (grid caveat); ties
/// go to the first found. Its targets are scanned over its points.
pub(crate) fn free_box(
    scan: &Scan,
    axes: &[Vec<f64>],
    free: Option<Interval>,
) -> Option<InitialBox> {
    let prefix = Prefix::new(scan, |p| !p.possibly_stationary());
    let mut best: Option<Ranges> = None;
    enumerate(axes, &mut Vec::new(), &mut |r| {
        if prefix.count(scan, r) != volume(r) as i64 {
            return false;
        }
        if best.as_ref().is_none_or(|b| volume(r) > volume(b)) {
            best = Some(r.clone());
        }
        true
    });
    let r = best?;
    Some(make_box(axes, &r, None, scanned_targets(scan, &r), free))
}

/// A stronger box: one certain sign pattern throughout (y_f monotone along every axis for every
/// plant, so the gradient of J keeps its direction pattern in the box), whose targets overlap
/// `free` the most (or are widest, without `free`); ties go to the larger box.
pub(crate) fn monotone_box(
    scan: &Scan,
    axes: &[Vec<f64>],
    free: Option<Interval>,
) -> Option<InitialBox> {
    let mut patterns: Vec<u32> = scan
        .points
        .iter()
        .filter_map(|p| p.certain_pattern())
        .collect();
    patterns.sort_unstable();
    patterns.dedup();
    let mut best: Option<(f64, usize, Ranges, u32, Interval)> = None;
    for &pattern in &patterns {
        let prefix = Prefix::new(scan, |p| p.certain_pattern() == Some(pattern));
        enumerate(axes, &mut Vec::new(), &mut |r| {
            if prefix.count(scan, r) != volume(r) as i64 {
                return false;
            }
            if let Some(t) = targets(scan, r, pattern) {
                let score = match free {
                    Some(f) => (t.hi.min(f.hi) - t.lo.max(f.lo)).max(0.0),
                    None => t.width(),
                };
                let v = volume(r);
                let better = best
                    .as_ref()
                    .is_none_or(|(s, bv, ..)| score > *s || (score == *s && v > *bv));
                if better {
                    best = Some((score, v, r.clone(), pattern, t));
                }
            }
            true
        });
    }
    let (_, _, r, pattern, t) = best?;
    let signs = (0..r.len())
        .map(|q| {
            if pattern >> q & 1 == 1 {
                Sign::Positive
            } else {
                Sign::Negative
            }
        })
        .collect();
    Some(make_box(axes, &r, Some(signs), Some(t), free))
}

/// Every box of strictly ordered axis ranges (max of axis q below min of axis q+1). `visit`
/// returns false when the box fails, which ends the growth of the last range (a larger box
/// contains the failing one).
fn enumerate(axes: &[Vec<f64>], r: &mut Ranges, visit: &mut dyn FnMut(&Ranges) -> bool) {
    let q = r.len();
    let floor = r.last().map(|&(_, b)| axes[q - 1][b]);
    for a in 0..axes[q].len() {
        if floor.is_some_and(|f| axes[q][a] <= f) {
            continue;
        }
        for b in a..axes[q].len() {
            r.push((a, b));
            let ok = if q + 1 == axes.len() {
                visit(r)
            } else {
                enumerate(axes, r, visit);
                true
            };
            r.pop();
            if !ok {
                break;
            }
        }
    }
}

/// The model's verdict on the box `ranges` (s, one per axis, inclusive within 1e-9 s).
pub(crate) fn check_box(scan: &Scan, axes: &[Vec<f64>], ranges: &[Interval]) -> BoxCheck {
    let inside = |p: &GridPoint| {
        p.index
            .iter()
            .enumerate()
            .all(|(q, &i)| ranges[q].lo - 1e-9 <= axes[q][i] && axes[q][i] <= ranges[q].hi + 1e-9)
    };
    let pts: Vec<&GridPoint> = scan.points.iter().filter(|p| inside(p)).collect();
    let r: Ranges = (0..axes.len())
        .map(|q| {
            let idx = pts.iter().map(|p| p.index[q]);
            (idx.clone().min().unwrap_or(0), idx.max().unwrap_or(0))
        })
        .collect();
    let stationary = pts.iter().filter(|p| p.possibly_stationary()).count();
    let targets = (!pts.is_empty() && stationary == 0)
        .then(|| scanned_targets(scan, &r))
        .flatten();
    BoxCheck {
        tau_ranges_s: ranges.to_vec(),
        points: pts.len(),
        stationary_points: stationary,
        uncertain_sign_points: pts
            .iter()
            .filter(|p| p.possibly_zero.iter().any(|b| *b))
            .count(),
        targets,
    }
}
