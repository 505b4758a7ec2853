//! Time grid, on-off schedules and the exact nominal trajectory (3.10) sampled on the grid.

use models::joint::{LinearModel, TruePlant, validate_schedule};
use nalgebra::DMatrix;

use crate::AnalysisError;

/// A uniform time grid t_j = j·`step_s`, j = 0..`len` (s). Nodes, not cells: `len` nodes span
/// `len − 1` cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// Grid step h (s).
    pub step_s: f64,
    /// Number of nodes.
    pub len: usize,
}

impl TimeGrid {
    /// The grid of step `step_s` whose last node is the first at or after `end_s` (both s).
    pub fn new(step_s: f64, end_s: f64) -> Result<Self, AnalysisError> {
        if !(step_s > 0.0 && step_s.is_finite()) {
            return Err(AnalysisError::BadStep(step_s));
        }
        if !(end_s.is_finite() && end_s >= step_s) {
            return Err(AnalysisError::BadEnd(end_s));
        }
        let cells = (end_s / step_s - 1e-9).ceil() as usize;
        Ok(Self {
            step_s,
            len: cells + 1,
        })
    }

    /// Time of node `j` (s).
    pub fn time(&self, j: usize) -> f64 {
        j as f64 * self.step_s
    }

    /// Time of the last node (s).
    pub fn end(&self) -> f64 {
        self.time(self.len - 1)
    }

    /// The node at time `t_s`, if `t_s` is a node within 1e-6 of a step.
    pub fn node_of(&self, t_s: f64) -> Result<usize, AnalysisError> {
        let r = t_s / self.step_s;
        let j = r.round();
        if !(j >= 0.0 && (r - j).abs() <= 1e-6 && (j as usize) < self.len) {
            return Err(AnalysisError::SampleOffGrid(t_s));
        }
        Ok(j as usize)
    }
}

/// An on-off input (3.12)-(3.14): level `initial_on` on [0, τ1), toggled at every instant τq (s).
#[derive(Debug, Clone, PartialEq)]
pub struct OnOffSchedule {
    /// Level on [0, τ1): `true` for the HA input (3.14)/(3.20), `false` for SAA (3.40).
    pub initial_on: bool,
    /// Switching instants τ1 ≤ τ2 ≤ … (s).
    pub instants_s: Vec<f64>,
}

impl OnOffSchedule {
    /// Checks the instants as (3.13) requires (finite, ≥ 0, nondecreasing).
    pub fn validate(&self) -> Result<(), AnalysisError> {
        validate_schedule(&self.instants_s, &[])?;
        Ok(())
    }

    /// Number of instants τq ≤ `t_s`.
    fn switches_before(&self, t_s: f64) -> usize {
        self.instants_s.partition_point(|&q| q <= t_s)
    }

    /// The input level u(t) ∈ {0, 1} just after `t_s` (right-continuous).
    pub fn level_at(&self, t_s: f64) -> f64 {
        let on = self.initial_on ^ (self.switches_before(t_s) % 2 == 1);
        if on { 1.0 } else { 0.0 }
    }

    /// ∫ₐᵇ u(t) dt / (b − a): the fraction of [a, b] (s) on which the input is on; `level_at(a)`
    /// for an empty interval.
    pub fn on_fraction(&self, a: f64, b: f64) -> f64 {
        if b <= a {
            return self.level_at(a);
        }
        let mut t = a;
        let mut on_time = 0.0;
        let mut level = self.level_at(a);
        for &q in &self.instants_s[self.switches_before(a)..] {
            if q >= b {
                break;
            }
            on_time += level * (q - t);
            t = q;
            level = 1.0 - level;
        }
        on_time += level * (b - t);
        on_time / (b - a)
    }

    /// Index (1-based, as in (3.27)) of the most recent instant strictly before `t_s`:
    /// Q_n = max(q | τq < t_n); 0 if none.
    pub fn last_switch_before(&self, t_s: f64) -> usize {
        self.instants_s.partition_point(|&q| q < t_s)
    }
}

/// The nominal state x(t) of (3.10) at every grid node, from rest (3.8), and the on-fraction
/// of each cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The grid.
    pub grid: TimeGrid,
    /// Model order M.
    pub order: usize,
    /// x(t_j), node-major: x[j·M + i] is state i at node j (SI units of the model).
    pub x: Vec<f64>,
    /// Fraction of cell j = [t_j, t_{j+1}] with u = 1 (len − 1 entries).
    pub on_fraction: Vec<f64>,
}

impl Trajectory {
    /// State `i` at node `j`.
    pub fn state(&self, j: usize, i: usize) -> f64 {
        self.x[j * self.order + i]
    }

    /// Output C x(t_j) at node `j`.
    pub fn output(&self, c: &[f64], j: usize) -> f64 {
        (0..self.order).map(|i| c[i] * self.state(j, i)).sum()
    }

    /// Elementwise max_j |x(t_j)|: the state bound x_max of (3.11) taken from the nominal response.
    pub fn abs_max(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.order];
        for (k, v) in self.x.iter().enumerate() {
            let i = k % self.order;
            m[i] = f64::max(m[i], v.abs());
        }
        m
    }
}

/// The exact nominal response (3.10) of `model` from x(0) = 0 (3.8) to `schedule`, at every node
/// of `grid`: each cell is split at the switching instants inside it and propagated in closed
/// form (plant_proc's exact path).
pub fn nominal_trajectory(
    model: &LinearModel,
    schedule: &OnOffSchedule,
    grid: &TimeGrid,
) -> Result<Trajectory, AnalysisError> {
    schedule.validate()?;
    let plant =
        TruePlant::from_model(model.clone(), 1.0).expect("u_max = 1 V is positive and finite");
    let m = model.order();
    let mut state = plant.rest_state();
    let mut x = Vec::with_capacity(grid.len * m);
    x.extend(state.x.iter());
    let mut on_fraction = Vec::with_capacity(grid.len.saturating_sub(1));
    let mut next = 0;
    for j in 0..grid.len - 1 {
        let (a, b) = (grid.time(j), grid.time(j + 1));
        on_fraction.push(schedule.on_fraction(a, b));
        let mut t = a;
        while next < schedule.instants_s.len() && schedule.instants_s[next] < b {
            let q = schedule.instants_s[next].max(t);
            plant.advance_exact(&mut state, schedule.level_at(t), q - t);
            t = q;
            next += 1;
        }
        plant.advance_exact(&mut state, schedule.level_at(t), b - t);
        x.extend(state.x.iter());
    }
    Ok(Trajectory {
        grid: *grid,
        order: m,
        x,
        on_fraction,
    })
}

/// The elementwise-absolute transition kernel |e^{A·i·h}| at i = 0..len, row-major M×M blocks,
/// and its cell maxima max(|e^{A i h}|, |e^{A (i+1) h}|).
#[derive(Debug, Clone, PartialEq)]
pub struct AbsKernel {
    /// Model order M.
    pub order: usize,
    /// Blocks, `mats[i·M² + r·M + c]` = |e^{A i h}|(r, c).
    pub mats: Vec<f64>,
    /// Elementwise max of blocks i and i+1 (len − 1 blocks).
    pub cell_maxima: Vec<f64>,
}

impl AbsKernel {
    /// |e^{A i h}| for i = 0..`grid.len` by repeated multiplication of e^{A h}.
    pub fn new(a: &DMatrix<f64>, grid: &TimeGrid) -> Self {
        let m = a.nrows();
        let e = (a * grid.step_s).exp();
        let mut p = DMatrix::<f64>::identity(m, m);
        let mut mats = Vec::with_capacity(grid.len * m * m);
        for _ in 0..grid.len {
            for r in 0..m {
                for c in 0..m {
                    mats.push(p[(r, c)].abs());
                }
            }
            p = &p * &e;
        }
        let mm = m * m;
        let cell_maxima = (0..grid.len.saturating_sub(1) * mm)
            .map(|k| mats[k].max(mats[k + mm]))
            .collect();
        Self {
            order: m,
            mats,
            cell_maxima,
        }
    }

    /// Cell block i: elementwise max(|e^{A i h}|, |e^{A (i+1) h}|).
    pub fn cell_max(&self, i: usize) -> &[f64] {
        let mm = self.order * self.order;
        &self.cell_maxima[i * mm..(i + 1) * mm]
    }

    /// Block i.
    pub fn block(&self, i: usize) -> &[f64] {
        let mm = self.order * self.order;
        &self.mats[i * mm..(i + 1) * mm]
    }
}

/// |e^{A t}| for an arbitrary `t_s` (s), row-major.
pub(crate) fn abs_expm(a: &DMatrix<f64>, t_s: f64) -> Vec<f64> {
    let e = (a * t_s).exp();
    let m = a.nrows();
    (0..m * m).map(|k| e[(k / m, k % m)].abs()).collect()
}
