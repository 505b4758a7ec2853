//! What `analyze bounds` computes for a plan: the nominal responses of the schedule and the
//! changed one, Δ(t) of (3.25b) for both, and Δ_DT, Δ_IC of (3.27) at the switches and
//! samples.

use analysis::{BoundAnalyzer, BoundModel, OnOffSchedule, Solver, TimeGrid};
use anyhow::Result;
use serde_json::json;

use crate::analyze::args::Preset;
use crate::analyze::bounds::plan::Plan;

/// Everything the table, the JSON and the plot need: per grid node, the nominal output and
/// its bound for the schedule (iteration k) and the changed one (k+1); per sample, the
/// table row of (3.27).
#[derive(Debug, Clone)]
pub struct Computed {
    /// Grid node times (s).
    pub t: Vec<f64>,
    /// Nominal output z(t), iteration k.
    pub y: Vec<f64>,
    /// |C|Δ(t) of (3.25b), iteration k.
    pub cd: Vec<f64>,
    /// Nominal output, changed schedule.
    pub y1: Vec<f64>,
    /// |C|Δ(t), changed schedule.
    pub cd1: Vec<f64>,
    /// |C|Δ_IC of the phase each node falls in (NaN where none).
    pub ic: Vec<f64>,
    /// Switching instants, iteration k and k+1 (s).
    pub instants: Vec<f64>,
    pub instants1: Vec<f64>,
    /// |C|Δ_DT at each switch.
    pub dt_switch: Vec<f64>,
    /// Per sample: t_s, z, c_delta, z_changed, c_delta_changed, dz, c_delta_dt, c_delta_ic,
    /// sure_direction.
    pub rows: Vec<serde_json::Value>,
    /// Δ per state, per node.
    pub delta_state: Vec<Vec<f64>>,
    /// Iterations the solver took.
    pub iterations: usize,
}

/// The bounds of plan `p` on `preset`, by `solver`.
pub fn compute(p: &Plan, preset: Preset, solver: Solver) -> Result<Computed> {
    let joint = preset.joint();
    let grid = TimeGrid::new(p.step, p.t_end)?;
    let an = BoundAnalyzer::new(BoundModel::from_preset(&joint), grid);
    let count = p.form.count(p.t_end);
    let params = p.form.params();
    let shifted: Vec<f64> = params.iter().zip(&p.shift).map(|(a, b)| a + b).collect();
    let sk = OnOffSchedule {
        initial_on: p.initial_on,
        instants_s: p.form.instants(&params, count),
    };
    let sk1 = OnOffSchedule {
        initial_on: p.initial_on,
        instants_s: p.form.instants(&shifted, count),
    };
    let traj = an.trajectory(&sk)?;
    let traj1 = an.trajectory(&sk1)?;
    let (d, d1) = (
        an.error_bound(&traj, solver),
        an.error_bound(&traj1, solver),
    );
    let cb = an.change_bound(&sk, &traj, &sk1, &traj1, &d1)?;
    let c: Vec<f64> = an.model().model.c.iter().copied().collect();
    let nodes = 0..grid.len;
    let mut r = Computed {
        t: nodes.clone().map(|j| grid.time(j)).collect(),
        y: nodes.clone().map(|j| traj.output(&c, j)).collect(),
        cd: nodes.clone().map(|j| an.output_bound(d.at(j))).collect(),
        y1: nodes.clone().map(|j| traj1.output(&c, j)).collect(),
        cd1: nodes.clone().map(|j| an.output_bound(d1.at(j))).collect(),
        // Δ_IC of the phase each node falls in, as (3.27) reads it at a sample there.
        ic: (0..grid.len)
            .map(|j| cb.at_sample(&an, grid.time(j)).map_or(f64::NAN, |s| s.ic))
            .collect(),
        delta_state: nodes.map(|j| d.at(j).to_vec()).collect(),
        instants: sk.instants_s.clone(),
        instants1: sk1.instants_s.clone(),
        dt_switch: cb
            .dt_at_switches
            .iter()
            .map(|v| an.output_bound(v))
            .collect(),
        rows: Vec::new(),
        iterations: d.iterations,
    };
    for &t in &p.samples {
        let j = grid.node_of(t)?;
        let s = cb.at_sample(&an, t)?;
        let dz = r.y1[j] - r.y[j];
        r.rows.push(json!({
            "t_s": t,
            "z": r.y[j],
            "c_delta": r.cd[j],
            "z_changed": r.y1[j],
            "c_delta_changed": r.cd1[j],
            "dz": dz,
            "c_delta_dt": s.dt,
            "c_delta_ic": s.ic,
            "sure_direction": dz.abs() > s.dt + s.ic,
        }));
    }
    Ok(r)
}
