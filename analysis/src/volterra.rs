//! The linear Volterra equation shared by (3.25b) and (B.7), discretised by the trapezoid rule
//! on a uniform grid:
//!
//! D(t) = |e^{A(t−t_s)}| e0 + ∫_{t_s}^t |e^{A(t−s)}| C̄(s) (g(s) + D(s)) ds,
//!
//! with C̄ constant on each grid cell (C̄_j = C_xb + C_u·(on-fraction of cell j), exact for the
//! cell-averaged input), g + D integrated by the trapezoid rule on each cell and the kernel
//! replaced on each cell by the elementwise max of its end values. The kernel maximum makes the
//! rule err on the safe side by O(h); the plain trapezoid rule fell short of a true corner-plant
//! error by 5e-5 (relative) at t1, where |e^{At}| has no sign changes and the bound is tight.
//! All quantities are non-negative, so the solution is non-negative and monotone in C̄, g, e0.

use crate::grid::AbsKernel;

/// One Volterra problem on nodes `start..=end` of a grid of step `h` (s).
pub(crate) struct Volterra<'a> {
    pub kernel: &'a AbsKernel,
    pub h: f64,
    /// C̄_j per cell, row-major M×M blocks (cells × M²).
    pub c_cell: &'a [f64],
    /// g(t_j) per node (nodes × M).
    pub g: &'a [f64],
}

/// out += scale · mat · v, mat row-major m×m.
fn mv_add(mat: &[f64], v: &[f64], scale: f64, out: &mut [f64]) {
    let m = v.len();
    for r in 0..m {
        let mut acc = 0.0;
        for c in 0..m {
            acc += mat[r * m + c] * v[c];
        }
        out[r] += scale * acc;
    }
}

/// Solves (I − α C) y = rhs in place (C row-major m×m, α C small), Gaussian elimination with
/// partial pivoting.
fn solve_shifted(c: &[f64], alpha: f64, rhs: &mut [f64]) {
    let m = rhs.len();
    if m == 1 {
        rhs[0] /= 1.0 - alpha * c[0];
        return;
    }
    let mut a: Vec<f64> = (0..m * m)
        .map(|k| f64::from(u8::from(k / m == k % m)) - alpha * c[k])
        .collect();
    for col in 0..m {
        let p = (col..m)
            .max_by(|&i, &j| a[i * m + col].abs().total_cmp(&a[j * m + col].abs()))
            .expect("non-empty range");
        if p != col {
            for k in 0..m {
                a.swap(col * m + k, p * m + k);
            }
            rhs.swap(col, p);
        }
        let d = a[col * m + col];
        for r in col + 1..m {
            let f = a[r * m + col] / d;
            for k in col..m {
                a[r * m + k] -= f * a[col * m + k];
            }
            rhs[r] -= f * rhs[col];
        }
    }
    for r in (0..m).rev() {
        let mut s = rhs[r];
        for k in r + 1..m {
            s -= a[r * m + k] * rhs[k];
        }
        rhs[r] = s / a[r * m + r];
    }
}

impl Volterra<'_> {
    fn m(&self) -> usize {
        self.kernel.order
    }

    fn c(&self, cell: usize) -> &[f64] {
        let mm = self.m() * self.m();
        &self.c_cell[cell * mm..(cell + 1) * mm]
    }

    /// y_j = C̄_j (g_j + D_j + g_{j+1} + D_{j+1}) for cell j.
    fn cell_term(&self, j: usize, dj: &[f64], dj1: &[f64], out: &mut [f64]) {
        let m = self.m();
        let v: Vec<f64> = (0..m)
            .map(|i| self.g[j * m + i] + dj[i] + self.g[(j + 1) * m + i] + dj1[i])
            .collect();
        out.iter_mut().for_each(|o| *o = 0.0);
        mv_add(self.c(j), &v, 1.0, out);
    }

    /// K[n−s] e0 + (h/2) Σ_{j=s}^{upto−1} K̂[n−1−j] y_j, where K̂[i] is the elementwise max of
    /// |e^{Aτ}| at the ends of τ ∈ [ih, (i+1)h]: the kernel is bounded above on each cell, which
    /// makes the rule conservative to first order in h where the trapezoid alone could fall short.
    fn rhs(&self, start: usize, n: usize, upto: usize, e0: &[f64], y: &[f64], out: &mut [f64]) {
        let m = self.m();
        out.iter_mut().for_each(|o| *o = 0.0);
        mv_add(self.kernel.block(n - start), e0, 1.0, out);
        for j in start..upto {
            mv_add(
                self.kernel.cell_max(n - 1 - j),
                &y[j * m..(j + 1) * m],
                0.5 * self.h,
                out,
            );
        }
    }

    /// Forward marching: the exact solution of the discrete equations, node by node, the last
    /// cell's implicit term solved as an M×M system. Writes D at nodes start..=end into `d`
    /// (nodes × M).
    pub fn march(&self, start: usize, end: usize, e0: &[f64], d: &mut [f64]) {
        let m = self.m();
        let mut y = vec![0.0; d.len()];
        d[start * m..(start + 1) * m].copy_from_slice(e0);
        let zero = vec![0.0; m];
        let mut rhs = vec![0.0; m];
        let mut tmp = vec![0.0; m];
        for n in start + 1..=end {
            self.rhs(start, n, n - 1, e0, &y, &mut rhs);
            // Last cell with D_n = 0, then the implicit part (h/2) K̂[0] C̄_{n−1} D_n.
            let dprev = d[(n - 1) * m..n * m].to_vec();
            self.cell_term(n - 1, &dprev, &zero, &mut tmp);
            let k0 = self.kernel.cell_max(0);
            mv_add(k0, &tmp, 0.5 * self.h, &mut rhs);
            let c = self.c(n - 1);
            let kc: Vec<f64> = (0..m * m)
                .map(|k| (0..m).map(|l| k0[(k / m) * m + l] * c[l * m + k % m]).sum())
                .collect();
            solve_shifted(&kc, 0.5 * self.h, &mut rhs);
            d[n * m..(n + 1) * m].copy_from_slice(&rhs);
            self.cell_term(n - 1, &dprev, &rhs, &mut tmp);
            y[(n - 1) * m..n * m].copy_from_slice(&tmp);
        }
    }

    /// One Picard sweep D ← T(D) of the discrete equations on nodes start..=end: the same fixed
    /// point as [`Self::march`]. Returns the largest absolute change.
    pub fn picard_sweep(&self, start: usize, end: usize, e0: &[f64], d: &mut [f64]) -> f64 {
        let m = self.m();
        let mut y = vec![0.0; d.len()];
        let mut tmp = vec![0.0; m];
        for j in start..end {
            let (dj, dj1) = (
                d[j * m..(j + 1) * m].to_vec(),
                d[(j + 1) * m..(j + 2) * m].to_vec(),
            );
            self.cell_term(j, &dj, &dj1, &mut tmp);
            y[j * m..(j + 1) * m].copy_from_slice(&tmp);
        }
        let mut new = vec![0.0; d.len()];
        new[start * m..(start + 1) * m].copy_from_slice(e0);
        let mut rhs = vec![0.0; m];
        for n in start + 1..=end {
            self.rhs(start, n, n, e0, &y, &mut rhs);
            new[n * m..(n + 1) * m].copy_from_slice(&rhs);
        }
        let mut change: f64 = 0.0;
        for k in start * m..(end + 1) * m {
            change = change.max((new[k] - d[k]).abs());
            d[k] = new[k];
        }
        change
    }
}
