//! `piezogait analyze saa-minima`: the SAA local-minimum analysis of §3.4.2.2 on a grid of
//! switching times, the free output range and the initial box, and two plots.
//!
//! [`plan`](mod@plan) turns the flags into the analysis configuration, [`report`] and [`figures`] are
//! what is printed and drawn.
//!
//! ```no_run
//! use piezogait::analyze::saa_minima::{SaaMinimaArgs, analyze};
//!
//! let m = analyze(&SaaMinimaArgs { tau_step: 2e-4, ..SaaMinimaArgs::new() })?;
//! println!("free y_f {:?}", m.result.summary.free_output_range);
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod figures;
pub mod plan;
pub mod report;

use std::path::PathBuf;

use analysis::{MinimaModel, SaaMinima, SaaMinimaConfig, analyze_saa_minima};
use anyhow::Result;

use crate::analyze::comparison::Comparison;
use crate::analyze::report::{Report, print_and_write};
use crate::analyze::saa_minima::figures::{Outputs, Slice};
use crate::analyze::saa_minima::plan::plan;
use crate::staging::Staging;

pub use crate::analyze::saa_minima::plan::{Form, Gronwall, SaaMinimaArgs, SaaPreset};

/// `--help` of `analyze saa-minima`: the equations.
pub const LONG_ABOUT: &str = "The SAA local-minimum analysis of §3.4.2.2 for mems-leg.\n\n\
SAA minimises J = ½(y_f − r)² (3.41) over the switching times τ_1..τ_Q of (3.40). Since \
∂J/∂τ = (∂y_f/∂τ)ᵀ(y_f − r) (3.50), a minimum other than y_f = r can only sit where every \
∂y_f/∂τ_q vanishes. At every ordered grid point the range of each ∂y_f/∂τ_q over all plants \
within Table 3.2's bounds is computed from (3.53)/(3.57) with Appendix C's bounds (C.1)/(C.4); a \
point where every range contains 0 (or the sign flips to a grid neighbour) is a possible \
stationary point. The outputs no possible stationary point can produce form the free output \
range: targets r there have no local minimum to trap the descent. A box of initial switching \
times with no possible stationary point inside is then a safe start for the targets its level \
sets cross.";

/// `--help` of `analyze saa-minima`: defaults, outputs, examples.
pub const AFTER_HELP: &str = "Defaults: Q = 3 instants, t_f = 2 ms, each τ_q on 0.05 .. \
1.95 ms by 0.05 ms (9139 ordered points), a 10 µs grid, the printed forms (3.53) and (C.1)/(C.4). \
--gronwall kernel bounds the unknown parts with the transition kernel of (3.25b) instead; --form \
jump uses the jump identity of ∂y_f/∂τ_q, intersection both.\n\nPrints the counts of possible \
stationary and sign-certain points, the reachable and free output ranges, the largest box free \
of possible stationary points, the model's verdict on the dissertation's box, and a table next \
to the dissertation's figures (free y_f 0.12-0.43 rad; box τ1 0.1-0.8, τ2 1-1.4, τ3 1.6-1.8 ms \
reaching 0.12-0.42 rad; Figure 3.11's split below 0.15 and above 0.42 rad), marking lines more \
than 5% apart. Writes saa-minima.json (configuration, summary, comparison, every point's \
∂y_f/∂τ_q and y_f ranges), saa-minima-slice.png/.svg (Figure 3.11-like: nominal y_f over τ2, τ3 \
at the τ1 nearest 0.5 ms, cells where ∂y_f/∂τ2 and ∂y_f/∂τ3 may both vanish outlined, possible \
stationary points crossed; Q = 3 only) and saa-minima-outputs.png/.svg (the y_f range of every \
possible stationary point against τ1, with the model's and the dissertation's free ranges).\n\n\
Examples:\n  piezogait analyze saa-minima --preset mems-leg\n  piezogait analyze saa-minima \
--preset mems-leg --gronwall kernel --form jump\n  piezogait analyze saa-minima --preset mems-leg \
--tau-step 0.0001     # a coarser, faster grid";

/// One analysis: the scan, its wall time and the model-vs-dissertation table.
#[derive(Debug, Clone)]
pub struct SaaMinimaReport {
    pub result: SaaMinima,
    pub elapsed_s: f64,
    pub comparison: Vec<Comparison>,
    /// The τ axes' spacing (s) and the bounding choices it ran with.
    pub tau_step_s: f64,
    pub gronwall: Gronwall,
    pub form: Form,
}

/// Checks the flags and runs the scan (a progress bar on a terminal).
pub fn analyze(a: &SaaMinimaArgs) -> Result<SaaMinimaReport> {
    scan(a, &plan(a)?)
}

fn scan(a: &SaaMinimaArgs, cfg: &SaaMinimaConfig) -> Result<SaaMinimaReport> {
    let model = MinimaModel::from_preset(&models::joint::preset("mems-leg").expect("built-in"));
    let (result, elapsed_s) =
        crate::progress::grid(|progress| analyze_saa_minima(&model, cfg, progress));
    let result = result?;
    let comparison = report::comparison(&result);
    Ok(SaaMinimaReport {
        result,
        elapsed_s,
        comparison,
        tau_step_s: a.tau_step,
        gronwall: a.gronwall,
        form: a.form,
    })
}

/// `piezogait analyze saa-minima`: the report printed, `saa-minima.json` and the plots
/// written.
pub fn command(a: &SaaMinimaArgs) -> Result<()> {
    let cfg = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-saa-minima"));
    print_and_write(&out, || scan(a, &cfg)).map(drop)
}

impl SaaMinimaReport {
    /// `saa-minima.json`.
    pub fn json(&self) -> serde_json::Value {
        let r = &self.result;
        serde_json::json!({
            "preset": "mems-leg",
            "elapsed_s": self.elapsed_s,
            "config": r.config,
            "summary": r.summary,
            "comparison": self.comparison,
            "points": r.points,
        })
    }
}

impl Report for SaaMinimaReport {
    fn text(&self) -> String {
        let (r, step) = (&self.result, self.tau_step_s);
        report::text(
            r,
            step,
            self.gronwall,
            self.form,
            self.elapsed_s,
            &self.comparison,
        )
    }

    /// `saa-minima.json`, `saa-minima-outputs.{png,svg}` and (Q = 3) the slice.
    fn write(&self, staging: &Staging) -> Result<Vec<&'static str>> {
        let r = &self.result;
        staging.write("saa-minima.json", &serde_json::to_vec(&self.json())?)?;
        let mut files = vec!["saa-minima.json"];
        if let Some(fig) = Slice::new(r) {
            crate::plot::write(&fig, staging.dir(), "saa-minima-slice")?;
            files.extend(["saa-minima-slice.png", "saa-minima-slice.svg"]);
        }
        crate::plot::write(&Outputs { r }, staging.dir(), "saa-minima-outputs")?;
        files.extend(["saa-minima-outputs.png", "saa-minima-outputs.svg"]);
        Ok(files)
    }
}
