//! `piezogait analyze bounds`: Δ(t) of (3.25b) around the nominal response to one schedule,
//! and the bounds Δ_DT, Δ_IC of (3.26)/(3.27) on the error in the change of response when the
//! schedule changes.
//!
//! [`plan`](mod@plan) resolves the flags against the preset's defaults,
//! [`compute`](mod@compute) runs the analysis, [`report`] and [`figure`] are what is printed
//! and drawn.
//!
//! ```no_run
//! use piezogait::analyze::args::Preset;
//! use piezogait::analyze::bounds::{BoundsArgs, analyze};
//!
//! let b = analyze(&BoundsArgs::new(Preset::MemsLeg))?;
//! let last = b.computed.y.len() - 1;
//! println!("y(t_f) {} ± {}", b.computed.y[last], b.computed.cd[last]);
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod compute;
pub mod figure;
pub mod plan;
pub mod report;

use std::path::PathBuf;

use analysis::Solver;
use anyhow::Result;
use serde_json::json;

use crate::analyze::args::Preset;
use crate::analyze::bounds::compute::{Computed, compute};
use crate::analyze::bounds::figure::BoundsFig;
use crate::analyze::bounds::plan::{Plan, plan};
use crate::analyze::report::{Report, print_and_write};
use crate::staging::Staging;

pub use crate::analyze::bounds::plan::{BoundsArgs, SolverKind};

/// `--help` of `analyze bounds`: the equations.
pub const LONG_ABOUT: &str = "Δ(t) of (3.25b) around the nominal response to one schedule, \
and the bounds Δ_DT, Δ_IC of (3.26)/(3.27) for a change of that schedule.\n\n\
Every plant within the bounds (3.3)/(3.4) of the preset, x_b' = A x_b + f_xb(x_b) + (B + \
f_u(x_b)) u with |f_xb| <= C_xb |x_b| and |f_u| <= C_u |x_b|, stays within Δ(t) of the nominal \
state x(t) (3.10):\n  Δ(t) = ∫₀ᵗ |e^{A(t−s)}| [C_xb + C_u u(s)] (|x(s)| + Δ(s)) ds   (3.25b)\n\
so its output lies in C x(t) ± |C|Δ(t). When the switching times change from iteration k to \
k+1, the true change of output differs from the nominal change z^{k+1} − z^k by at most \
|C|Δ_DT + |C|Δ_IC (3.27): Δ_DT from the moved switching instant, Δ_IC from the different state \
the later phases start from (Appendix B). A sample's direction of change is sure when \
|z^{k+1} − z^k| exceeds that bound: this is the test (3.28) the HA region is built from.";

/// `--help` of `analyze bounds`: defaults, outputs, examples.
pub const AFTER_HELP: &str = "Defaults: macro-testbed runs HA (3.20) with the ha-macro \
scenario's initial times τp 2 ms, τs 10 ms, τd 1 ms, f_d 150 Hz, input on at t = 0, over the \
step duration 50 ms of §3.3.4, samples every Ts = 8.3 ms, a 100 µs grid, and the change δτp = \
+100 µs (δτp,max of §3.3.3). mems-leg runs SAA (3.40) at the optimum of §3.4.3, τ = 0.5, 0.89, \
1.27 ms, input off at t = 0, to t_f = 2 ms, a 10 µs grid, and the change δτ1 = +50 µs (the SPSA \
perturbation c of §3.4.3).\n\n--shift gives one change per schedule parameter: (δτp, δτs, δτd) \
with --ha (or the macro-testbed default), one per instant with --schedule; missing ones are 0.\n\n\
Prints the largest |C|Δ(t), and per sample: nominal output z, its bound |C|Δ, the nominal change, \
|C|Δ_DT, |C|Δ_IC and whether the direction of change is sure. Writes bounds.json (every grid \
node: t, y, |C|Δ, Δ per state, the changed response, |C|Δ_IC; per switch |C|Δ_DT; per sample the \
table) and bounds.png/.svg: the nominal response with its ±|C|Δ(t) envelope above, the bounds \
below.\n\nExamples:\n  piezogait analyze bounds --preset macro-testbed\n  piezogait \
analyze bounds --preset macro-testbed --ha 0.001,0.009,0.003     # Figure 3.3's case\n  \
piezogait analyze bounds --preset mems-leg --shift 0,0.00002,-0.00002\n  piezogait analyze \
bounds --preset mems-leg --schedule 0.0007,0.0011,0.0017 --t-end 0.002";

/// One analysis: the plan it ran and what it computed.
#[derive(Debug, Clone)]
pub struct BoundsReport {
    pub preset: Preset,
    pub solver: SolverKind,
    pub plan: Plan,
    pub computed: Computed,
}

/// Resolves and checks the flags, then computes the bounds.
pub fn analyze(a: &BoundsArgs) -> Result<BoundsReport> {
    let plan = plan(a)?;
    BoundsReport::compute(a, plan)
}

/// `piezogait analyze bounds`: the report printed, `bounds.json` and the plot written.
pub fn command(a: &BoundsArgs) -> Result<()> {
    let plan = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-bounds"));
    print_and_write(&out, || BoundsReport::compute(a, plan)).map(drop)
}

impl BoundsReport {
    fn compute(a: &BoundsArgs, plan: Plan) -> Result<Self> {
        let solver = match a.solver {
            SolverKind::FixedPoint => Solver::default(),
            SolverKind::March => Solver::March,
        };
        let computed = compute(&plan, a.preset, solver)?;
        Ok(Self {
            preset: a.preset,
            solver: a.solver,
            plan,
            computed,
        })
    }

    /// The preset's output unit.
    pub fn unit(&self) -> &'static str {
        self.preset.joint().output_unit
    }

    /// The largest |C|Δ(t) over the interval.
    pub fn max_c_delta(&self) -> f64 {
        self.computed.cd.iter().copied().fold(0.0, f64::max)
    }

    /// `bounds.json`.
    pub fn json(&self) -> serde_json::Value {
        let (p, r) = (&self.plan, &self.computed);
        let switches: Vec<serde_json::Value> = r
            .instants
            .iter()
            .zip(&r.instants1)
            .zip(&r.dt_switch)
            .enumerate()
            .map(|(q, ((a, b), dt))| {
                json!({"q": q + 1, "tau_k_s": a, "tau_k1_s": b, "c_delta_dt": dt})
            })
            .collect();
        json!({
            "preset": self.preset.name(),
            "output_unit": self.unit(),
            "schedule": report::schedule_json(p, &r.instants),
            "changed_schedule": {"shift_s": p.shift, "instants_s": r.instants1},
            "grid": {"step_s": p.step, "t_end_s": p.t_end, "nodes": r.t.len()},
            "solver": self.solver.name(),
            "iterations": r.iterations,
            "max_c_delta": self.max_c_delta(),
            "samples": r.rows,
            "switches": switches,
            "series": {
                "t_s": r.t, "y": r.y, "c_delta": r.cd, "delta_state": r.delta_state,
                "y_changed": r.y1, "c_delta_changed": r.cd1, "c_delta_ic": r.ic,
            },
            "dissertation": "Figure 3.3 draws the bounds for macro-testbed at τp 1 ms, τs 9 ms, τd 3 ms; the text gives no values",
        })
    }
}

impl Report for BoundsReport {
    fn text(&self) -> String {
        report::text(
            &self.plan,
            self.preset,
            self.solver,
            &self.computed,
            self.unit(),
        )
    }

    /// `bounds.json` and `bounds.{png,svg}`.
    fn write(&self, staging: &Staging) -> Result<Vec<&'static str>> {
        staging.write("bounds.json", &serde_json::to_vec_pretty(&self.json())?)?;
        let fig = BoundsFig {
            r: &self.computed,
            unit: self.unit(),
            title: format!("{}: nominal output ± |C|Δ(t) (3.25b)", self.preset.name()),
        };
        crate::plot::write(&fig, staging.dir(), "bounds")?;
        Ok(vec!["bounds.json", "bounds.png", "bounds.svg"])
    }
}
