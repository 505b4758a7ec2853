//! The comparison systems of Appendix C, (C.1) and (C.4), generalised from the companion form of
//! (3.55) to any order M:
//!
//! d/dt w ≤ (|A| + C′_xb + u C′_u) w + F_u g(t),   w(t_s) = w0,
//!
//! with w = |x_e| and F_u g = (C_xb + u C_u)|x| for (C.1), and w = |∂ψ/∂x_b(0) − x_s| (one
//! column) and F_u g = (C′_xb + u C′_u)|x_s| for (C.4). All coefficients are non-negative, so the
//! solution of the equality bounds every solution of the inequality (comparison lemma for
//! quasi-monotone systems).
//!
//! On each grid cell the input is constant and g is replaced by the elementwise maximum of its
//! end values, which makes the cell update exact for that forcing:
//! w_{k+1} = e^{G h} w_k + (∫₀ʰ e^{G s} ds) F_u max(g_k, g_{k+1}). Where g peaks inside a cell this
//! falls short by O(h²) of the peak; the bound's own looseness (|A| in place of A) dwarfs that.

use nalgebra::DMatrix;

use super::linalg::{mv_add, row_major};

/// Precomputed cell propagators of the comparison system for u = 0 and u = 1.
#[derive(Debug, Clone)]
pub(crate) struct Comparison {
    m: usize,
    /// e^{G_u h}, row-major, G_u = |A| + C′_xb + u C′_u.
    prop: [Vec<f64>; 2],
    /// ∫₀ʰ e^{G_u s} ds, row-major.
    integ: [Vec<f64>; 2],
}

impl Comparison {
    /// The propagators for step `h_s` (s). C′_u enters the coupling at u = 1: (C.4) prints the
    /// coupling without it, but the variational equation (C.2) carries df_u/dx·u in the same
    /// place as df_xb/dx, so it is kept (the bound is then valid, and only larger).
    pub(crate) fn new(
        a: &DMatrix<f64>,
        c_xb_prime: &DMatrix<f64>,
        c_u_prime: &DMatrix<f64>,
        h_s: f64,
    ) -> Self {
        let m = a.nrows();
        let one = |u: f64| {
            let g = a.abs() + c_xb_prime + c_u_prime * u;
            let mut aug = DMatrix::<f64>::zeros(2 * m, 2 * m);
            aug.view_mut((0, 0), (m, m)).copy_from(&(g * h_s));
            aug.view_mut((0, m), (m, m))
                .copy_from(&(DMatrix::<f64>::identity(m, m) * h_s));
            let e = aug.exp();
            (
                row_major(&e.view((0, 0), (m, m)).into_owned()),
                row_major(&e.view((0, m), (m, m)).into_owned()),
            )
        };
        let (p0, i0) = one(0.0);
        let (p1, i1) = one(1.0);
        Self {
            m,
            prop: [p0, p1],
            integ: [i0, i1],
        }
    }

    /// Marches nodes `start..=end` into `w` (nodes × M), from w0 = 0 at `start`. `forcing[u]` is
    /// F_u (row-major), `on[j]` whether cell j has the input on anywhere (the 'on' coefficients
    /// dominate, so a partly-on cell is treated as on), `g` the non-negative g(t_j) (nodes × M).
    pub(crate) fn march(
        &self,
        start: usize,
        end: usize,
        forcing: [&[f64]; 2],
        on: &[bool],
        g: &[f64],
        w: &mut [f64],
    ) {
        let m = self.m;
        w[start * m..(start + 1) * m].fill(0.0);
        let mut gmax = vec![0.0; m];
        let mut fg = vec![0.0; m];
        for j in start..end {
            let u = usize::from(on[j]);
            for i in 0..m {
                gmax[i] = g[j * m + i].max(g[(j + 1) * m + i]);
            }
            fg.fill(0.0);
            mv_add(forcing[u], &gmax, &mut fg);
            let (prev, next) = w.split_at_mut((j + 1) * m);
            let next = &mut next[..m];
            next.fill(0.0);
            mv_add(&self.prop[u], &prev[j * m..], next);
            mv_add(&self.integ[u], &fg, next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar w' = γ w + f g with constant g: w(t) = f g (e^{γt} − 1)/γ exactly.
    #[test]
    fn scalar_constant_forcing_is_exact() {
        let (a, cp, f, g0, h) = (-3.0, 0.5, 2.0, 0.7, 0.01);
        let cmp = Comparison::new(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, cp),
            &DMatrix::zeros(1, 1),
            h,
        );
        let n = 101;
        let g = vec![g0; n];
        let mut w = vec![0.0; n];
        cmp.march(0, n - 1, [&[f], &[f]], &vec![false; n - 1], &g, &mut w);
        let gamma: f64 = 3.0 + 0.5; // |A| + C′
        let t = (n - 1) as f64 * h;
        let exact = f * g0 * ((gamma * t).exp() - 1.0) / gamma;
        assert!(
            (w[n - 1] - exact).abs() <= 1e-12 * exact,
            "{} vs {exact}",
            w[n - 1]
        );
    }
}
