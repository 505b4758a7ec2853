//! SAA local-minimum analysis, §3.4.2.2: (3.50)–(3.57) and Appendix C.
//!
//! J = ½(y_f − r)² (3.41) has ∂J/∂τ = (∂y_f/∂τ)ᵀ(y_f − r) (3.50), so besides y_f = r a minimum
//! can only sit where every ∂y_f/∂τ_q vanishes. For each τ we bound ∂y_f/∂τ_q over every plant
//! within (3.3)/(3.4) ([`SaaAnalyzer::sensitivity`]); a grid scan ([`analyze_saa_minima`])
//! finds where all of them may vanish, the output range free of such points and a box of initial
//! switching times whose targets cover it.
//!
//! # The derivative, (3.53)
//!
//! With x_b the true state, Φ(t, s) = ∂x_b(t)/∂x_b(s) (the product of the phase Jacobians
//! ∂Ψ_i/∂x_b(0) of (3.53)) and l₋, l₊ the fields of (3.2) before and after τ_q:
//!
//! ∂y_f/∂τ_q = C Φ(t_f, τ_{q+1}) [−l₊(x_b(τ_{q+1})) + Φ(τ_{q+1}, τ_q) l₋(x_b(τ_q))],
//! τ_{Q+1} ≡ t_f ([`DerivativeForm::Printed`]). For q = Q this is (3.57)/(C.5).
//!
//! Choices where the printed equations are inconsistent:
//! - **Input convention.** (3.53)/(3.54) are written for an input that is on on [0, τ_1) and off
//!   after τ_Q; (3.40) (which the project's SAA controller follows) starts off, and for odd Q
//!   ends on. We use each instant's actual levels u₋, u₊ (`initial_on` selects the convention),
//!   which turns (3.53) into the line above for every q.
//! - **The τ_1 line of (3.53)** prints only the Φ·l₁(x_b(τ_1)) term; the −l(x_b(τ_2)) term the
//!   other lines carry is missing. We keep it (without it the nominal value is wrong).
//! - **(3.57)/(C.5) omit b** from l₁: its bracket is −a1 x_b1 − a2 x_b2 + f_xb + f_u, the field
//!   of the 'on' phase without its input term. We use l₁ = A x_b + B + f_xb + f_u (tests check
//!   the nominal value against finite differences of the exact response).
//! - **Phase products.** The product of phase Jacobians in (3.53) is Φ over several phases;
//!   we bound Φ(t, τ_q) once over the whole interval (the variational equation (C.2) with the
//!   piecewise input) rather than bounding each factor and multiplying the bounds.
//!
//! The same identity with (∂Ψ/∂x0)·l(x0) = l(Ψ) applied to the l₊ term gives the jump form
//! ∂y_f/∂τ_q = (u₋ − u₊) C Φ(t_f, τ_q) (B + f_u(x_b(τ_q))): the f_xb parts cancel
//! ([`DerivativeForm::Jump`]). Both are exact, so both enclosures hold and so does their
//! intersection; their widths differ. Nominally both are (u₋ − u₊) C e^{A(t_f − τ_q)} B: the
//! jump of ẋ at τ_q carried to t_f.
//!
//! # The unknown parts, Appendix C
//!
//! x_b = x + x_e with |x_e| ≤ Δ, Φ = e^{A(t−s)} + E with |E| ≤ Ē; f_xb, f_u are bounded by (3.4),
//! C(|x| + Δ); midpoint-radius interval arithmetic combines them.
//! - [`GronwallForm::Printed`]: (C.1) for Δ and (C.4) for Ē, generalised to order M as
//!   d/dt w ≤ (|A| + C′_xb + u C′_u) w + forcing. (C.4) prints its coupling without δ′_u u, which
//!   the variational equation (C.2) has; we include it.
//! - [`GronwallForm::Kernel`]: (3.25b) for Δ, and the same Volterra form with C̄′ and |x_s| for Ē.
//!
//! # Grid
//!
//! Bounds are computed on a uniform grid whose nodes include t_f and every τ_q (an instant off
//! the grid is an error), so each cell has one input level.
//!
//! # From signs to ranges
//!
//! At every strictly ordered grid point each ∂y_f/∂τ_q is positive, negative or may vanish (a
//! sign change to a grid neighbour also counts as may-vanish). A point where all may vanish is a
//! possible stationary point (interior only: minima on the ordering constraints of (3.41) are
//! not considered). The free output range is the widest part of the reachable outputs no
//! possible stationary point's y_f range covers. As in the dissertation, a possible stationary
//! point below that range is taken to be a local minimum of y_f and one above a local maximum, so
//! that neither traps a target inside it; the bounds carry no second-order information to check
//! this.
//!
//! Initial switching times: the dissertation's box is one "sufficient to reach" its target range.
//! We read that as: the largest axis-aligned box of grid points holding no possible stationary
//! point (no minimum of J but y_f = r inside), whose targets are the r for which every plant's
//! level set y_f = r crosses it, (min over the box of the y_f upper bound, max of the lower
//! bound). A stronger box is also reported: one certain sign pattern throughout, so y_f is
//! monotone along every axis for every plant; it is chosen to cover the free range most. For
//! neither is it checked that the descent path stays inside the box.
//!
//! The defaults are the printed forms ((3.53)/(3.57) with (C.1)/(C.4)); the others are options.
//!
//! # What it gives for `mems-leg` (default grid, 9139 points; `tests/saa_minima.rs`, ignored)
//!
//! | Gronwall / derivative | stationary | free y_f (rad) | dissertation box: targets (rad) |
//! |-----------------------|-----------:|----------------|---------------------------------|
//! | printed / printed     | 214        | 0.084 – 0.345  | 0.088 – 0.349                   |
//! | printed / jump        | 120        | −0.023 – 0.366 | 0.088 – 0.349                   |
//! | kernel / printed      | 5          | −0.009 – 0.416 | 0.087 – 0.368                   |
//! | kernel / jump         | 10         | −0.009 – 0.419 | 0.087 – 0.368                   |
//!
//! The dissertation reports 0.12 – 0.43 rad free and 0.12 – 0.42 rad reachable from its box
//! (τ_1 0.1–0.8, τ_2 1–1.4, τ_3 1.6–1.8 ms), which holds no possible stationary point in any
//! variant but is not sign-certain (∂y_f/∂τ_1 changes sign near τ_1 = t_f − half a period ≈
//! 0.2 ms). The possible stationary points sit at τ_1 ≤ 0.3 ms: with τ_3 near t_f (outputs
//! below ≈ 0.08 rad) or with all instants early (above ≈ 0.35 rad). The largest box free of them,
//! τ_1 0.05–0.65, τ_2 0.7–1.3, τ_3 1.35–1.95 ms, is bounded only by the ordering of the axes.

mod comparison;
mod linalg;
mod model;
mod regions;
mod scan;
mod sensitivity;

use serde::Serialize;

pub use linalg::Interval;
pub use model::MinimaModel;
pub use regions::{BoxCheck, InitialBox};
pub use scan::{GridPoint, SaaMinimaConfig, Sign, axis};
pub use sensitivity::{
    DerivativeForm, GronwallForm, PointSensitivity, SaaAnalyzer, SwitchSensitivity,
};

use crate::AnalysisError;

/// The dissertation's figures for `mems-leg` with Table 3.2, Q = 3, t_f = 2 ms (§3.4.2.2,
/// §3.4.3). Times in s, outputs in rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DissertationSaaMinima {
    /// "the range of outputs between 0.12 rad and 0.43 rad are free of local minima".
    pub free_output_rad: Interval,
    /// Initial τ_1: "0.1 < τ_1 < 0.8 ms".
    pub tau1_s: Interval,
    /// Initial τ_2: "1 < τ_2 < 1.4 ms".
    pub tau2_s: Interval,
    /// Initial τ_3: "1.6 < τ_3 < 1.8 ms".
    pub tau3_s: Interval,
    /// Targets reachable from that box: "between 0.12 rad and 0.42 rad".
    pub box_targets_rad: Interval,
    /// Figure 3.11 (τ_1 = 0.5 ms, ∂τ_2 and ∂τ_3 only): possible stationary outputs lie
    /// "below 0.15 rad and above 0.42 rad".
    pub figure_3_11_split_rad: Interval,
    /// Initial guess used in §3.4.3.
    pub initial_guess_s: [f64; 3],
    /// Optimum reported in §3.4.3 for r = 0.3 rad.
    pub optimum_s: [f64; 3],
}

/// The figures of §3.4.2.2/§3.4.3.
pub const DISSERTATION_SAA_MINIMA: DissertationSaaMinima = DissertationSaaMinima {
    free_output_rad: Interval { lo: 0.12, hi: 0.43 },
    tau1_s: Interval {
        lo: 0.1e-3,
        hi: 0.8e-3,
    },
    tau2_s: Interval {
        lo: 1.0e-3,
        hi: 1.4e-3,
    },
    tau3_s: Interval {
        lo: 1.6e-3,
        hi: 1.8e-3,
    },
    box_targets_rad: Interval { lo: 0.12, hi: 0.42 },
    figure_3_11_split_rad: Interval { lo: 0.15, hi: 0.42 },
    initial_guess_s: [0.7e-3, 1.1e-3, 1.7e-3],
    optimum_s: models::defaults::SAA_REPORTED_OPTIMUM_S,
};

/// The result of [`analyze_saa_minima`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaMinima {
    /// The configuration used.
    pub config: SaaMinimaConfig,
    /// Every strictly ordered grid point, axis 1 slowest.
    pub points: Vec<GridPoint>,
    /// The headline figures, next to the dissertation's.
    pub summary: SaaMinimaSummary,
}

/// Computed figures and the dissertation's, side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaMinimaSummary {
    /// Grid points analysed.
    pub points: usize,
    /// Possible stationary points (every ∂y_f/∂τ_q may vanish).
    pub stationary_points: usize,
    /// Points with every sign certain.
    pub certain_points: usize,
    /// Outputs some plant reaches on the grid.
    pub reachable_output: Option<Interval>,
    /// Outputs no possible stationary point can produce, widest first.
    pub free_output_gaps: Vec<Interval>,
    /// The widest of them: the output range free of local minima.
    pub free_output_range: Option<Interval>,
    /// The largest box of initial switching times holding no possible stationary point.
    pub initial_box: Option<InitialBox>,
    /// The box with one certain sign pattern whose targets cover the free range most.
    pub monotone_box: Option<InitialBox>,
    /// Figure 3.11's slice (τ_1 = 0.5 ms, Q = 3, when on the grid): the widest output gap
    /// between points where ∂y_f/∂τ_2 and ∂y_f/∂τ_3 may both vanish.
    pub figure_3_11_gap: Option<Interval>,
    /// The model's verdict on the dissertation's box (Q = 3 only).
    pub dissertation_box: Option<BoxCheck>,
    /// The ranges at the dissertation's initial guess, when it is on the grid (Q = 3).
    pub at_initial_guess: Option<PointSensitivity>,
    /// The ranges at the reported optimum, when it is on the grid (Q = 3).
    pub at_optimum: Option<PointSensitivity>,
    /// What the dissertation reports.
    pub dissertation: DissertationSaaMinima,
}

/// Figure 3.11: on the slice τ_1 = 0.5 ms, points where ∂y_f/∂τ_2 and ∂y_f/∂τ_3 may vanish.
fn figure_3_11_gap(
    scan: &scan::Scan,
    config: &SaaMinimaConfig,
    reachable: Option<Interval>,
) -> Option<Interval> {
    let axis1 = config.axes_s.first()?;
    let i = axis1.iter().position(|t| (t - 0.5e-3).abs() < 1e-9)?;
    if config.axes_s.len() != 3 {
        return None;
    }
    let pts = scan
        .points
        .iter()
        .filter(|p| p.index[0] == i && p.possibly_zero[1] && p.possibly_zero[2]);
    regions::free_gaps(pts, reachable?).first().copied()
}

/// Runs the scan of [`SaaMinimaConfig`] for `model` and derives the free output range and the
/// initial box. `progress(done, total)` is called from the workers after every grid point.
/// The result does not depend on the thread count.
pub fn analyze_saa_minima(
    model: &MinimaModel,
    config: &SaaMinimaConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SaaMinima, AnalysisError> {
    let scan = scan::scan(model, config, progress)?;
    let reachable = regions::reachable(&scan.points);
    let stationary = || scan.points.iter().filter(|p| p.possibly_stationary());
    let gaps = reachable.map_or_else(Vec::new, |r| regions::free_gaps(stationary(), r));
    let free = gaps.first().copied();
    let initial_box = regions::free_box(&scan, &config.axes_s, free);
    let monotone_box = regions::monotone_box(&scan, &config.axes_s, free);
    let d = DISSERTATION_SAA_MINIMA;
    let q3 = config.axes_s.len() == 3;
    let dissertation_box =
        q3.then(|| regions::check_box(&scan, &config.axes_s, &[d.tau1_s, d.tau2_s, d.tau3_s]));
    let at = |tau: [f64; 3]| {
        q3.then(|| {
            SaaAnalyzer::new(
                model.clone(),
                config.t_f_s,
                config.step_s,
                config.initial_on,
                config.gronwall,
            )
            .and_then(|an| an.sensitivity(&tau))
            .ok()
        })
        .flatten()
    };
    let summary = SaaMinimaSummary {
        points: scan.points.len(),
        stationary_points: scan
            .points
            .iter()
            .filter(|p| p.possibly_stationary())
            .count(),
        certain_points: scan
            .points
            .iter()
            .filter(|p| p.certain_pattern().is_some())
            .count(),
        reachable_output: reachable,
        free_output_gaps: gaps,
        free_output_range: free,
        initial_box,
        monotone_box,
        figure_3_11_gap: figure_3_11_gap(&scan, config, reachable),
        dissertation_box,
        at_initial_guess: at(d.initial_guess_s),
        at_optimum: at(d.optimum_s),
        dissertation: d,
    };
    Ok(SaaMinima {
        config: config.clone(),
        points: scan.points,
        summary,
    })
}
