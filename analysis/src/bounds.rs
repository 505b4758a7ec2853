//! Error bounds between the nominal model and any plant within the bounds: Δ(t) of (3.25b),
//! and the bounds Δ_DT, Δ_IC on the error in the *change* of response when switching times
//! change from iteration k to k+1, (3.26)/(3.27) with Appendix B (B.4)-(B.9).

use models::joint::{JointPreset, LinearModel};
use nalgebra::DMatrix;

use crate::AnalysisError;
use crate::grid::{AbsKernel, OnOffSchedule, TimeGrid, Trajectory, abs_expm, nominal_trajectory};
use crate::volterra::Volterra;

/// The nominal model (3.1) with the magnitude bounds C_xb, C_u of (3.4).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundModel {
    /// Nominal model (A, B, C).
    pub model: LinearModel,
    /// C_xb of (3.4), M×M, non-negative.
    pub c_xb: DMatrix<f64>,
    /// C_u of (3.4), M×M, non-negative, per unit of normalised input.
    pub c_u: DMatrix<f64>,
}

impl BoundModel {
    /// Checks shapes and signs of the bounds.
    pub fn new(
        model: LinearModel,
        c_xb: DMatrix<f64>,
        c_u: DMatrix<f64>,
    ) -> Result<Self, AnalysisError> {
        let m = model.order();
        for (what, c) in [("C_xb", &c_xb), ("C_u", &c_u)] {
            if c.shape() != (m, m) {
                return Err(AnalysisError::Bounds {
                    what,
                    reason: "must be M x M for the model order M",
                });
            }
            if !c.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(AnalysisError::Bounds {
                    what,
                    reason: "entries must be finite and non-negative",
                });
            }
        }
        Ok(Self { model, c_xb, c_u })
    }

    /// The preset's nominal model and (3.4) bounds.
    pub fn from_preset(preset: &JointPreset) -> Self {
        Self {
            model: preset.model.clone(),
            c_xb: preset.bounds.c_xb.clone(),
            c_u: preset.bounds.c_u.clone(),
        }
    }

    /// The same model with both bound matrices multiplied by `factor` ≥ 0.
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            model: self.model.clone(),
            c_xb: &self.c_xb * factor,
            c_u: &self.c_u * factor,
        }
    }
}

/// How (3.25b) is solved on the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Fixed-point (Picard) iteration of the discretised inequality, as §3.3.2.2 describes,
    /// starting from Δ ≡ `initial_factor`·x_max (x_max of (3.11) taken as the nominal
    /// trajectory's elementwise maximum) and stopping when the largest change is below
    /// `rel_tol`·max Δ, or after `max_iterations`.
    FixedPoint {
        /// Multiple of x_max used as the initial guess (the dissertation suggests 2).
        initial_factor: f64,
        /// Relative stopping tolerance.
        rel_tol: f64,
        /// Iteration cap.
        max_iterations: usize,
    },
    /// Forward marching of the same discrete equations: their fixed point in one pass
    /// (tests check it equals `FixedPoint`'s limit). Used by the grid analyses for speed.
    March,
}

impl Default for Solver {
    /// `FixedPoint` from 2·x_max to 1e-12.
    fn default() -> Self {
        Solver::FixedPoint {
            initial_factor: 2.0,
            rel_tol: 1e-12,
            max_iterations: 1000,
        }
    }
}

/// Δ(t) of (3.25b) at every grid node: |x_b(t) − x(t)| ≤ Δ(t) elementwise for every plant
/// within the bounds, in the model's state units.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorBound {
    /// Model order M.
    pub order: usize,
    /// Δ(t_j), node-major (nodes × M).
    pub delta: Vec<f64>,
    /// Picard iterations used (1 for `March`).
    pub iterations: usize,
}

impl ErrorBound {
    /// Δ at node `j`.
    pub fn at(&self, j: usize) -> &[f64] {
        &self.delta[j * self.order..(j + 1) * self.order]
    }
}

/// The bound on the change of response of (3.26)/(3.27) for one pair of schedules.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangeBound {
    /// Δ_DT(τ_q^{k+1}) of (B.4)/(B.10) for q = 1..Q, each an M-vector (state units).
    pub dt_at_switches: Vec<Vec<f64>>,
    /// Δ_IC(t) of (B.7)-(B.9) at every node (nodes × M), phase by phase on the k schedule.
    pub ic: Vec<f64>,
    /// Rate bound |A|Δ^{k+1} + C_xb(|x^{k+1}| + Δ^{k+1}) at every node (nodes × M), u = 0.
    rate_off: Vec<f64>,
    /// The same with C_u(|x^{k+1}| + Δ^{k+1}) added (u = 1).
    rate_on: Vec<f64>,
    /// Shifts δτ_q = τ_q^{k+1} − τ_q^k (s).
    shifts: Vec<f64>,
    schedule_k: OnOffSchedule,
    schedule_k1: OnOffSchedule,
}

/// |C|·Δ and the two parts of the change bound at one measurement time, in output units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleChange {
    /// |C| Δ_DT(t_n) of (3.27).
    pub dt: f64,
    /// |C| Δ_IC(t_n) of (3.27).
    pub ic: f64,
}

/// Evaluates the bounds of §3.3.2.2-3 for one model on one grid. Immutable; holds the
/// precomputed kernel |e^{A i h}|.
#[derive(Debug, Clone)]
pub struct BoundAnalyzer {
    model: BoundModel,
    grid: TimeGrid,
    kernel: AbsKernel,
    abs_a: Vec<f64>,
    c_xb: Vec<f64>,
    c_u: Vec<f64>,
    abs_c: Vec<f64>,
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    (0..n * n).map(|k| m[(k / n, k % n)]).collect()
}

/// out = mat·v (row-major).
fn mv(mat: &[f64], v: &[f64]) -> Vec<f64> {
    let m = v.len();
    (0..m)
        .map(|r| (0..m).map(|c| mat[r * m + c] * v[c]).sum())
        .collect()
}

impl BoundAnalyzer {
    /// Precomputes |e^{A i h}| on `grid`.
    pub fn new(model: BoundModel, grid: TimeGrid) -> Self {
        let kernel = AbsKernel::new(&model.model.a, &grid);
        Self {
            abs_a: flat(&model.model.a.abs()),
            c_xb: flat(&model.c_xb),
            c_u: flat(&model.c_u),
            abs_c: model.model.c.iter().map(|v| v.abs()).collect(),
            kernel,
            grid,
            model,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &TimeGrid {
        &self.grid
    }

    /// The model and bounds.
    pub fn model(&self) -> &BoundModel {
        &self.model
    }

    fn m(&self) -> usize {
        self.model.model.order()
    }

    /// The exact nominal trajectory (3.10) under `schedule` on this grid.
    pub fn trajectory(&self, schedule: &OnOffSchedule) -> Result<Trajectory, AnalysisError> {
        nominal_trajectory(&self.model.model, schedule, &self.grid)
    }

    /// |C|·v: the output bound of a state bound v (output units).
    pub fn output_bound(&self, v: &[f64]) -> f64 {
        self.abs_c.iter().zip(v).map(|(c, x)| c * x).sum()
    }

    /// C̄_j = C_xb + C_u·(on-fraction of cell j) for every cell of `traj`.
    fn cell_bounds(&self, traj: &Trajectory) -> Vec<f64> {
        traj.on_fraction
            .iter()
            .flat_map(|&f| self.c_xb.iter().zip(&self.c_u).map(move |(x, u)| x + f * u))
            .collect()
    }

    /// Δ(t) of (3.25b) with t0 = 0 and Δ(0) = 0 (3.8):
    /// Δ(t) = ∫₀ᵗ |e^{A(t−s)}| [C_xb(|x(s)| + Δ(s)) + C_u(|x(s)| + Δ(s)) u(s)] ds,
    /// with |e^{A(t−s)}| elementwise-absolute (which makes it a valid bound; (3.25b) as printed
    /// omits the bars) and x the nominal trajectory `traj`. State units of the model.
    pub fn error_bound(&self, traj: &Trajectory, solver: Solver) -> ErrorBound {
        let m = self.m();
        let c_cell = self.cell_bounds(traj);
        let g: Vec<f64> = traj.x.iter().map(|v| v.abs()).collect();
        let v = Volterra {
            kernel: &self.kernel,
            h: self.grid.step_s,
            c_cell: &c_cell,
            g: &g,
        };
        let end = self.grid.len - 1;
        let zero = vec![0.0; m];
        let mut delta = vec![0.0; self.grid.len * m];
        let iterations = match solver {
            Solver::March => {
                v.march(0, end, &zero, &mut delta);
                1
            }
            Solver::FixedPoint {
                initial_factor,
                rel_tol,
                max_iterations,
            } => {
                let x_max = traj.abs_max();
                for (k, d) in delta.iter_mut().enumerate().skip(m) {
                    *d = initial_factor * x_max[k % m];
                }
                let mut it = 0;
                while it < max_iterations {
                    it += 1;
                    let change = v.picard_sweep(0, end, &zero, &mut delta);
                    let scale = delta.iter().fold(0.0_f64, |a, d| a.max(*d));
                    if change <= rel_tol * scale {
                        break;
                    }
                }
                it
            }
        };
        ErrorBound {
            order: m,
            delta,
            iterations,
        }
    }

    /// Rate bound of (B.4) at every node: |A|Δ + C_xb(|x| + Δ) (+ C_u(|x| + Δ) for `on`).
    fn rates(&self, traj: &Trajectory, delta: &ErrorBound, on: bool) -> Vec<f64> {
        let m = self.m();
        let mut out = Vec::with_capacity(self.grid.len * m);
        for j in 0..self.grid.len {
            let d = delta.at(j);
            let s: Vec<f64> = (0..m).map(|i| traj.state(j, i).abs() + d[i]).collect();
            let a = mv(&self.abs_a, d);
            let b = mv(&self.c_xb, &s);
            let u = mv(&self.c_u, &s);
            for i in 0..m {
                out.push(a[i] + b[i] + if on { u[i] } else { 0.0 });
            }
        }
        out
    }

    /// Δ_DT and Δ_IC of (3.26)/(3.27), Appendix B, for iteration k (`schedule_k`, nominal
    /// `traj_k`) followed by iteration k+1 (`schedule_k1`, `traj_k1`, with its Δ^{k+1}
    /// `delta_k1`). Instant q of one schedule is paired with instant q of the other.
    ///
    /// - Δ_DT(τ_q^{k+1}) = max over t between τ_q^k + δτ_{q−1} and τ_q^{k+1} of
    ///   [|A|Δ^{k+1} + C_xb(|x^{k+1}| + Δ^{k+1}) + C_u(|x^{k+1}| + Δ^{k+1}) u^{k+1}]·|δτ_q − δτ_{q−1}|,
    ///   (B.4), with δτ_0 = 0; the maximum is over the grid nodes of the cells covering that
    ///   interval, u = 1 if the k+1 input is on anywhere in it.
    /// - Δ_IC on phase q (from τ_q^k to τ_{q+1}^k) solves (B.7) with initial value
    ///   Δ_DT(τ_q^{k+1}) + Δ_IC(τ_q^k) (B.8)/(B.9) and g = |x^{k+1} − x^k|; Δ_IC ≡ 0 before τ_1
    ///   (B.9). This is the recursive form of (B.8)/(B.9); the sum over all earlier q printed in
    ///   (B.10)/(3.26) re-adds propagated terms that Δ_IC(τ_q^k) already contains, so it is not
    ///   used. Each phase starts at the first node at or after τ_q^k, its initial value carried
    ///   there by |e^{A(t_j − τ_q^k)}|.
    pub fn change_bound(
        &self,
        schedule_k: &OnOffSchedule,
        traj_k: &Trajectory,
        schedule_k1: &OnOffSchedule,
        traj_k1: &Trajectory,
        delta_k1: &ErrorBound,
    ) -> Result<ChangeBound, AnalysisError> {
        let (nk, nk1) = (schedule_k.instants_s.len(), schedule_k1.instants_s.len());
        if nk != nk1 || schedule_k.initial_on != schedule_k1.initial_on {
            return Err(AnalysisError::MismatchedSchedules { k: nk, k1: nk1 });
        }
        schedule_k.validate()?;
        schedule_k1.validate()?;
        let m = self.m();
        let h = self.grid.step_s;
        let rate_off = self.rates(traj_k1, delta_k1, false);
        let rate_on = self.rates(traj_k1, delta_k1, true);
        let shifts: Vec<f64> = schedule_k
            .instants_s
            .iter()
            .zip(&schedule_k1.instants_s)
            .map(|(a, b)| b - a)
            .collect();
        let mut cb = ChangeBound {
            dt_at_switches: Vec::with_capacity(nk),
            ic: vec![0.0; self.grid.len * m],
            rate_off,
            rate_on,
            shifts,
            schedule_k: schedule_k.clone(),
            schedule_k1: schedule_k1.clone(),
        };
        for q in 0..nk {
            let prev = if q == 0 { 0.0 } else { cb.shifts[q - 1] };
            let a = schedule_k.instants_s[q] + prev;
            let b = schedule_k1.instants_s[q];
            let width = (cb.shifts[q] - prev).abs();
            let r = cb.window_max(&self.grid, a.min(b), a.max(b));
            cb.dt_at_switches
                .push(r.iter().map(|v| v * width).collect());
        }
        // Δ_IC, phase by phase on the k schedule.
        let c_cell = self.cell_bounds(traj_k);
        let g: Vec<f64> = traj_k1
            .x
            .iter()
            .zip(&traj_k.x)
            .map(|(p, q)| (p - q).abs())
            .collect();
        let vol = Volterra {
            kernel: &self.kernel,
            h,
            c_cell: &c_cell,
            g: &g,
        };
        let last = self.grid.len - 1;
        let start_node = |t: f64| ((t / h - 1e-9).ceil().max(0.0) as usize).min(last);
        for q in 0..nk {
            let tau = schedule_k.instants_s[q];
            if tau > self.grid.end() {
                break;
            }
            let s = start_node(tau);
            // Δ_IC(τ_q^k) as the previous phase left it at node s (0 before τ_1, (B.9)).
            let prev_val: Vec<f64> = cb.ic[s * m..(s + 1) * m].to_vec();
            let lead = self.grid.time(s) - tau;
            let mut e0 = if lead > 0.0 {
                mv(&abs_expm(&self.model.model.a, lead), &cb.dt_at_switches[q])
            } else {
                cb.dt_at_switches[q].clone()
            };
            for i in 0..m {
                e0[i] += prev_val[i];
            }
            let end = if q + 1 < nk {
                start_node(schedule_k.instants_s[q + 1])
            } else {
                last
            };
            vol.march(s, end.max(s), &e0, &mut cb.ic);
        }
        Ok(cb)
    }
}

impl ChangeBound {
    /// Elementwise max of the rate bound over nodes of the cells covering [a, b] (s), with the
    /// 'on' rate wherever the k+1 input is on somewhere in [a, b].
    fn window_max(&self, grid: &TimeGrid, a: f64, b: f64) -> Vec<f64> {
        let m = self.rate_on.len() / grid.len;
        let h = grid.step_s;
        let last = grid.len - 1;
        let lo = ((a / h).floor().max(0.0) as usize).min(last);
        let hi = ((b / h).ceil().max(0.0) as usize).min(last);
        let on = self.schedule_k1.on_fraction(a, b) > 0.0 || self.schedule_k1.level_at(a) > 0.0;
        let rates = if on { &self.rate_on } else { &self.rate_off };
        let mut out = vec![0.0_f64; m];
        for j in lo..=hi {
            for i in 0..m {
                out[i] = out[i].max(rates[j * m + i]);
            }
        }
        out
    }

    /// |C|Δ_DT(t_n) and |C|Δ_IC(t_n) of (3.27) at a measurement time `t_s` on the grid:
    /// Q_n = max(q | τ_q^k < t_n); Δ_DT(t_n) = max of the rate bound between t_n and
    /// t_n + δτ_{Q_n}, times |δτ_{Q_n}| (0 if no switch precedes t_n); Δ_IC(t_n) from the
    /// phase Q_n. Output units.
    pub fn at_sample(&self, an: &BoundAnalyzer, t_s: f64) -> Result<SampleChange, AnalysisError> {
        let j = an.grid.node_of(t_s)?;
        let m = self.rate_on.len() / an.grid.len;
        let qn = self.schedule_k.last_switch_before(t_s);
        let dt = if qn == 0 {
            0.0
        } else {
            let d = self.shifts[qn - 1];
            let r = self.window_max(&an.grid, t_s.min(t_s + d), t_s.max(t_s + d));
            an.output_bound(&r) * d.abs()
        };
        let ic = an.output_bound(&self.ic[j * m..(j + 1) * m]);
        Ok(SampleChange { dt, ic })
    }
}
