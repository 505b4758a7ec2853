//! Small dense helpers on row-major M×M blocks, and midpoint-radius interval arithmetic.

use nalgebra::DMatrix;
use serde::Serialize;

/// A matrix as a row-major vector.
pub(crate) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let (r, c) = m.shape();
    (0..r * c).map(|k| m[(k / c, k % c)]).collect()
}

/// out += mat·v, mat row-major (out.len() × v.len()).
pub(crate) fn mv_add(mat: &[f64], v: &[f64], out: &mut [f64]) {
    let n = v.len();
    for (r, o) in out.iter_mut().enumerate() {
        *o += (0..n).map(|c| mat[r * n + c] * v[c]).sum::<f64>();
    }
}

/// mat·v.
pub(crate) fn mv(mat: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    mv_add(mat, v, &mut out);
    out
}

/// p·q of two row-major m×m blocks.
pub(crate) fn mm(p: &[f64], q: &[f64], m: usize) -> Vec<f64> {
    (0..m * m)
        .map(|k| (0..m).map(|l| p[(k / m) * m + l] * q[l * m + k % m]).sum())
        .collect()
}

/// Elementwise |v|.
pub(crate) fn abs(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.abs()).collect()
}

/// Elementwise sum.
pub(crate) fn add(p: &[f64], q: &[f64]) -> Vec<f64> {
    p.iter().zip(q).map(|(a, b)| a + b).collect()
}

/// A closed interval [lo, hi] of a scalar (here ∂y_f/∂τ_q in rad/s, or y_f in rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// [c − r, c + r].
    pub fn around(center: f64, radius: f64) -> Self {
        Self {
            lo: center - radius,
            hi: center + radius,
        }
    }

    /// Whether 0 ∈ [lo, hi].
    pub fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && 0.0 <= self.hi
    }

    /// Whether `v` ∈ [lo, hi].
    pub fn contains(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// hi − lo.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// The common part of two enclosures of the same quantity. Both contain the true value,
    /// so they overlap; if rounding made them disjoint, the hull of the gap is returned.
    pub fn intersect(&self, other: &Self) -> Self {
        let (lo, hi) = (self.lo.max(other.lo), self.hi.min(other.hi));
        if lo <= hi {
            Self { lo, hi }
        } else {
            Self { lo: hi, hi: lo }
        }
    }
}

/// A vector known to lie in c ± r elementwise (r ≥ 0).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ball {
    pub c: Vec<f64>,
    pub r: Vec<f64>,
}

/// An M×M matrix known to lie in c ± r elementwise, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BallMat {
    pub c: Vec<f64>,
    pub r: Vec<f64>,
}

impl BallMat {
    /// (N ± E)(c ± r) ⊆ N c ± (|N| r + E |c| + E r).
    pub(crate) fn apply(&self, v: &Ball) -> Ball {
        let c = mv(&self.c, &v.c);
        let mut r = mv(&abs(&self.c), &v.r);
        mv_add(&self.r, &add(&abs(&v.c), &v.r), &mut r);
        Ball { c, r }
    }
}

impl Ball {
    /// −v.
    pub(crate) fn neg(mut self) -> Self {
        self.c.iter_mut().for_each(|x| *x = -*x);
        self
    }

    /// Sum of two balls.
    pub(crate) fn plus(&self, o: &Ball) -> Ball {
        Ball {
            c: add(&self.c, &o.c),
            r: add(&self.r, &o.r),
        }
    }

    /// The scalar row·v as an interval.
    pub(crate) fn dot(&self, row: &[f64]) -> Interval {
        let c: f64 = row.iter().zip(&self.c).map(|(a, b)| a * b).sum();
        let r: f64 = row.iter().zip(&self.r).map(|(a, b)| a.abs() * b).sum();
        Interval::around(c, r)
    }
}
