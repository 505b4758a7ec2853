//! Ranges of ∂y_f/∂τ_q at one switching vector τ: (3.53) with Appendix C's bounds.

use nalgebra::DMatrix;
use serde::Serialize;

use super::comparison::Comparison;
use super::linalg::{Ball, BallMat, Interval, abs, add, mm, mv, row_major};
use super::model::MinimaModel;
use crate::AnalysisError;
use crate::bounds::{BoundAnalyzer, BoundModel, Solver};
use crate::grid::{AbsKernel, OnOffSchedule, TimeGrid, Trajectory};
use crate::volterra::Volterra;

/// How the unknown parts (state error x_e and sensitivity error ∂ψ/∂x_b(0) − x_s) are bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GronwallForm {
    /// Appendix C as printed: the comparison systems (C.1) and (C.4), growth matrix
    /// |A| + C′_xb + u C′_u, forcing C|x| and C′|x_s|.
    Printed,
    /// The transition-kernel form of (3.25b): |x_e| ≤ ∫|e^{A(t−s)}| C̄ (|x| + |x_e|) ds (exactly
    /// [`BoundAnalyzer::error_bound`]), and the same with C̄′ and |x_s| for the sensitivities.
    /// Keeps the oscillation of A instead of |A|'s exponential growth.
    Kernel,
}

/// Which exact identity for ∂y_f/∂τ_q is bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DerivativeForm {
    /// (3.53)/(3.57): C Φ(t_f, τ_{q+1}) [−l₊(x_b(τ_{q+1})) + Φ(τ_{q+1}, τ_q) l₋(x_b(τ_q))].
    Printed,
    /// The jump form, (3.53) with the flow identity (∂Ψ/∂x0)·l(x0) = l(Ψ) applied to the
    /// l₊ term: (u₋ − u₊) C Φ(t_f, τ_q) (B + f_u(x_b(τ_q))); the f_xb parts cancel.
    Jump,
    /// Both enclosures intersected (each contains the true value).
    Intersection,
}

/// The range of one ∂y_f/∂τ_q (rad/s for a rad output).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwitchSensitivity {
    /// The nominal model's exact value (u₋ − u₊) C e^{A(t_f − τ_q)} B.
    pub nominal: f64,
    /// Enclosure from [`DerivativeForm::Printed`].
    pub printed: Interval,
    /// Enclosure from [`DerivativeForm::Jump`].
    pub jump: Interval,
}

impl SwitchSensitivity {
    /// The enclosure of `form`.
    pub fn range(&self, form: DerivativeForm) -> Interval {
        match form {
            DerivativeForm::Printed => self.printed,
            DerivativeForm::Jump => self.jump,
            DerivativeForm::Intersection => self.printed.intersect(&self.jump),
        }
    }
}

/// ∂y_f/∂τ_q ranges and the output range at one τ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSensitivity {
    /// τ_1..τ_Q (s).
    pub tau_s: Vec<f64>,
    /// Nominal y_f = C x(t_f).
    pub y_f_nominal: f64,
    /// y_f of every plant in the family: y_f_nominal ± |C|Δ(t_f).
    pub y_f: Interval,
    /// One entry per switching instant.
    pub switches: Vec<SwitchSensitivity>,
}

/// Evaluates [`PointSensitivity`] for one model, t_f and grid. Immutable; holds the kernels.
#[derive(Debug, Clone)]
pub struct SaaAnalyzer {
    model: MinimaModel,
    grid: TimeGrid,
    initial_on: bool,
    gronwall: GronwallForm,
    bounds: BoundAnalyzer,
    kernel: AbsKernel,
    /// e^{A i h}, i = 0..len, row-major blocks.
    signed: Vec<f64>,
    comparison: Comparison,
    m: Mats,
}

/// The model's matrices, row-major.
#[derive(Debug, Clone)]
struct Mats {
    a: Vec<f64>,
    abs_a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    c_xb: Vec<f64>,
    c_u: Vec<f64>,
    c_xb_p: Vec<f64>,
    c_u_p: Vec<f64>,
}

impl SaaAnalyzer {
    /// An analyzer for y_f = y(`t_f_s`) on the grid of step `step_s` (t_f must be a multiple of
    /// it; both s). `initial_on` is the level on [0, τ_1): `false` for (3.40).
    pub fn new(
        model: MinimaModel,
        t_f_s: f64,
        step_s: f64,
        initial_on: bool,
        gronwall: GronwallForm,
    ) -> Result<Self, AnalysisError> {
        let model = MinimaModel::new(model.model, model.bounds)?;
        let grid = TimeGrid::new(step_s, t_f_s)?;
        if !matches!(grid.node_of(t_f_s), Ok(k) if k == grid.len - 1) {
            return Err(AnalysisError::OutOfRange {
                name: "t_f_s",
                value: t_f_s,
                allowed: "a positive multiple of the grid step",
            });
        }
        let lm = &model.model;
        let bm = BoundModel::new(
            lm.clone(),
            model.bounds.c_xb.clone(),
            model.bounds.c_u.clone(),
        )?;
        let b = &model.bounds;
        let m = Mats {
            a: row_major(&lm.a),
            abs_a: row_major(&lm.a.abs()),
            b: lm.b.iter().copied().collect(),
            c: lm.c.iter().copied().collect(),
            c_xb: row_major(&b.c_xb),
            c_u: row_major(&b.c_u),
            c_xb_p: row_major(&b.c_xb_prime),
            c_u_p: row_major(&b.c_u_prime),
        };
        Ok(Self {
            bounds: BoundAnalyzer::new(bm, grid),
            kernel: AbsKernel::new(&lm.a, &grid),
            signed: signed_kernel(&lm.a, &grid),
            comparison: Comparison::new(&lm.a, &b.c_xb_prime, &b.c_u_prime, step_s),
            model,
            grid,
            initial_on,
            gronwall,
            m,
        })
    }

    /// The grid (its last node is t_f).
    pub fn grid(&self) -> &TimeGrid {
        &self.grid
    }

    fn order(&self) -> usize {
        self.model.model.order()
    }

    fn final_node(&self) -> usize {
        self.grid.len - 1
    }

    /// The grid nodes of τ: each instant must be a node, nondecreasing, within [0, t_f].
    pub(crate) fn nodes_of(&self, tau_s: &[f64]) -> Result<Vec<usize>, AnalysisError> {
        if tau_s.is_empty() {
            return Err(AnalysisError::OutOfRange {
                name: "Q (number of switching instants)",
                value: 0.0,
                allowed: ">= 1",
            });
        }
        OnOffSchedule {
            initial_on: self.initial_on,
            instants_s: tau_s.to_vec(),
        }
        .validate()?;
        tau_s
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                if t > self.grid.end() * (1.0 + 1e-12) {
                    return Err(AnalysisError::OutOfRange {
                        name: "tau_q",
                        value: t,
                        allowed: "within [0, t_f]",
                    });
                }
                self.grid
                    .node_of(t)
                    .map_err(|_| AnalysisError::InstantOffGrid {
                        q: i + 1,
                        value: t,
                        step: self.grid.step_s,
                    })
            })
            .collect()
    }

    /// The ranges of ∂y_f/∂τ_q, q = 1..Q, over every plant within the bounds, and of y_f.
    pub fn sensitivity(&self, tau_s: &[f64]) -> Result<PointSensitivity, AnalysisError> {
        let nodes = self.nodes_of(tau_s)?;
        self.at_nodes(&nodes)
    }

    /// The level (0 or 1) on the phase that instant `q` (0-based) ends.
    fn level_before(&self, q: usize) -> f64 {
        f64::from(u8::from(self.initial_on ^ (q % 2 == 1)))
    }

    pub(crate) fn at_nodes(&self, nodes: &[usize]) -> Result<PointSensitivity, AnalysisError> {
        let schedule = OnOffSchedule {
            initial_on: self.initial_on,
            instants_s: nodes.iter().map(|&k| self.grid.time(k)).collect(),
        };
        let traj = self.bounds.trajectory(&schedule)?;
        let delta = self.state_error(&traj);
        let starts: Vec<SensError> = nodes.iter().map(|&s| self.sens_error(&traj, s)).collect();
        let m = self.order();
        let kf = self.final_node();
        let switches = (0..nodes.len())
            .map(|q| self.switch(q, nodes, &traj, &delta, &starts))
            .collect();
        let z_f = traj.output(&self.m.c, kf);
        let cd: f64 = (0..m).map(|i| self.m.c[i].abs() * delta[kf * m + i]).sum();
        Ok(PointSensitivity {
            tau_s: schedule.instants_s,
            y_f_nominal: z_f,
            y_f: Interval::around(z_f, cd),
            switches,
        })
    }

    /// Δ(t_j) (nodes × M): (C.1) or (3.25b).
    fn state_error(&self, traj: &Trajectory) -> Vec<f64> {
        match self.gronwall {
            GronwallForm::Kernel => self.bounds.error_bound(traj, Solver::March).delta,
            GronwallForm::Printed => {
                let f0 = self.m.c_xb.clone();
                let f1 = add(&self.m.c_xb, &self.m.c_u);
                let g = abs(&traj.x);
                let mut w = vec![0.0; g.len()];
                let on = cells_on(traj);
                self.comparison
                    .march(0, self.final_node(), [&f0, &f1], &on, &g, &mut w);
                w
            }
        }
    }

    /// Bound on |∂ψ/∂x_b(τ_s) − e^{A(t − τ_s)}| for t at every node ≥ `s`, per column.
    fn sens_error(&self, traj: &Trajectory, s: usize) -> SensError {
        let m = self.order();
        let (len, kf) = (self.grid.len, self.final_node());
        let mut e = vec![0.0; len * m * m];
        let f0 = self.m.c_xb_p.clone();
        let f1 = add(&self.m.c_xb_p, &self.m.c_u_p);
        let on = cells_on(traj);
        let c_cell: Vec<f64> = traj
            .on_fraction
            .iter()
            .flat_map(|&f| f0.iter().zip(&self.m.c_u_p).map(move |(x, u)| x + f * u))
            .collect();
        for col in 0..m {
            let mut g = vec![0.0; len * m];
            for n in s..len {
                let k = self.kernel_block(n - s);
                for i in 0..m {
                    g[n * m + i] = k[i * m + col].abs();
                }
            }
            let mut d = vec![0.0; len * m];
            match self.gronwall {
                GronwallForm::Kernel => Volterra {
                    kernel: &self.kernel,
                    h: self.grid.step_s,
                    c_cell: &c_cell,
                    g: &g,
                }
                .march(s, kf, &vec![0.0; m], &mut d),
                GronwallForm::Printed => self.comparison.march(s, kf, [&f0, &f1], &on, &g, &mut d),
            }
            for n in s..len {
                for i in 0..m {
                    e[(n * m + i) * m + col] = d[n * m + i];
                }
            }
        }
        SensError { start: s, e }
    }

    /// e^{A i h}.
    fn kernel_block(&self, i: usize) -> &[f64] {
        let mm = self.order() * self.order();
        &self.signed[i * mm..(i + 1) * mm]
    }

    /// Φ(t_n, t_s) = e^{A(t_n − t_s)} ± the bound from `err` (which must start at s).
    fn transition(&self, err: &SensError, n: usize) -> BallMat {
        let mm = self.order() * self.order();
        BallMat {
            c: self.kernel_block(n - err.start).to_vec(),
            r: err.e[n * mm..(n + 1) * mm].to_vec(),
        }
    }

    /// l_u(x_b(t_k)) = A x_b + B u + f_xb(x_b) + f_u(x_b) u with x_b = x + x_e, |x_e| ≤ Δ:
    /// A x + B u ± (|A|Δ + (C_xb + u C_u)(|x| + Δ)) by (3.4).
    fn field(&self, traj: &Trajectory, delta: &[f64], k: usize, u: f64) -> Ball {
        let m = self.order();
        let x = &traj.x[k * m..(k + 1) * m];
        let d = &delta[k * m..(k + 1) * m];
        let mut c = mv(&self.m.a, x);
        c.iter_mut().zip(&self.m.b).for_each(|(v, b)| *v += b * u);
        let cb: Vec<f64> = self
            .m
            .c_xb
            .iter()
            .zip(&self.m.c_u)
            .map(|(x, y)| x + u * y)
            .collect();
        let r = add(&mv(&self.m.abs_a, d), &mv(&cb, &add(&abs(x), d)));
        Ball { c, r }
    }

    fn switch(
        &self,
        q: usize,
        nodes: &[usize],
        traj: &Trajectory,
        delta: &[f64],
        errs: &[SensError],
    ) -> SwitchSensitivity {
        let m = self.order();
        let kf = self.final_node();
        let (u_minus, u_plus) = (self.level_before(q), self.level_before(q + 1));
        let sign = u_minus - u_plus;
        let kq = nodes[q];
        let full = self.transition(&errs[q], kf);
        let nominal = sign * dot(&self.m.c, &mv(&full.c, &self.m.b));
        // Jump form: (u₋ − u₊)(B + f_u(x_b(τ_q))), |f_u| ≤ C_u(|x| + Δ).
        let x = &traj.x[kq * m..(kq + 1) * m];
        let d = &delta[kq * m..(kq + 1) * m];
        let jump = Ball {
            c: self.m.b.iter().map(|b| sign * b).collect(),
            r: mv(&self.m.c_u, &add(&abs(x), d)),
        };
        let jump = full.apply(&jump).dot(&self.m.c);
        // Printed form (3.53): the phase after τ_q ends at τ_{q+1} (t_f after τ_Q).
        let kn = nodes.get(q + 1).copied().unwrap_or(kf);
        let inner = self
            .transition(&errs[q], kn)
            .apply(&self.field(traj, delta, kq, u_minus))
            .plus(&self.field(traj, delta, kn, u_plus).neg());
        let printed = match errs.get(q + 1) {
            Some(next) => self.transition(next, kf).apply(&inner),
            None => inner,
        }
        .dot(&self.m.c);
        SwitchSensitivity {
            nominal,
            printed,
            jump,
        }
    }
}

/// The bound on the sensitivity error from node `start`, (nodes × M × M), row-major blocks.
struct SensError {
    start: usize,
    e: Vec<f64>,
}

fn dot(p: &[f64], q: &[f64]) -> f64 {
    p.iter().zip(q).map(|(a, b)| a * b).sum()
}

fn cells_on(traj: &Trajectory) -> Vec<bool> {
    traj.on_fraction.iter().map(|f| *f > 0.0).collect()
}

/// e^{A i h} for i = 0..len by repeated multiplication.
fn signed_kernel(a: &DMatrix<f64>, grid: &TimeGrid) -> Vec<f64> {
    let m = a.nrows();
    let e = row_major(&(a * grid.step_s).exp());
    let mut p = row_major(&DMatrix::<f64>::identity(m, m));
    let mut out = Vec::with_capacity(grid.len * m * m);
    for _ in 0..grid.len {
        out.extend_from_slice(&p);
        p = mm(&p, &e, m);
    }
    out
}
