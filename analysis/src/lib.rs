//! Offline analysis of the on-off controllers (issue 7).
//!
//! - [`bounds`]: the error bound Δ(t) of (3.25b) between the nominal model (3.1) and every
//!   plant within the bounds (3.4), and the bounds Δ_DT, Δ_IC of (3.26)/(3.27) (Appendix B) on
//!   the error in the change of response when switching times change.
//! - [`ha_region`]: the HA convergence analysis of §3.3.2-3.3.3: criterion (3.28) on a grid of
//!   switching times and shifts, the region where (3.21) holds, the reference range (3.30) and
//!   the gain bounds (3.34), next to the dissertation's figures.
//! - [`ha_closed`]: the closed-set test (3.29) for a reference and gains: the part of that
//!   region the adaptation law cannot leave (Figure 3.6's circle points).
//! - [`saa_minima`]: the SAA local-minimum analysis of §3.4.2.2, (3.50)-(3.57) and Appendix C:
//!   ranges of ∂y_f/∂τ_q over the plant family at one τ, and a grid scan giving the output
//!   range free of local minima and a box of initial switching times, next to the
//!   dissertation's figures.
//! - [`par`]: the work-sharing map the grid analyses (and the launcher's batches of
//!   co-simulations) run on: results in item order whatever the thread count.
//! - [`grid`]: the time grid, on-off schedules and exact nominal trajectories (3.10).
//!
//! SI units throughout: seconds, the model's state units, the normalised input u ∈ {0, 1}.
//! All bounds are computed numerically on a uniform grid (trapezoid rule for the state terms,
//! cell maximum of the kernel |e^{Aτ}|, conservative to first order in h); tests check them
//! against true responses of plant-family members (corners and random draws).

pub mod bounds;
mod error;
pub mod grid;
pub mod ha_closed;
pub mod ha_region;
pub mod par;
pub mod saa_minima;
mod volterra;

// Chapter 4: convergence-rate estimation for HA (rate_ha) and SAA (rate_saa), and the pieces
// they share (rate).
pub mod rate;
pub mod rate_ha;
pub mod rate_saa;
pub use rate::{RatePoint, Reading};
pub use rate_ha::{
    GammaSupport, HaInitial, HaMeasured, HaRateComparison, HaRateConfig, HaRateEstimate,
    compare_ha, estimate_ha, ha_iterations_to_target, measure_ha,
};
pub use rate_saa::{
    SaaInitial, SaaMeasured, SaaRateComparison, SaaRateConfig, SaaRateEstimate, compare_saa,
    estimate_saa, measure_saa, saa_iterations_to_target,
};

pub use bounds::{BoundAnalyzer, BoundModel, ChangeBound, ErrorBound, SampleChange, Solver};
pub use error::AnalysisError;
pub use grid::{OnOffSchedule, TimeGrid, Trajectory, nominal_trajectory};
pub use ha_closed::{HaClosedSet, HaLaw, closed_set};
pub use ha_region::{HaConfig, HaPoint, HaRegion, analyze_ha, analyze_ha_with_progress};
pub use saa_minima::{
    DerivativeForm, GronwallForm, MinimaModel, PointSensitivity, SaaAnalyzer, SaaMinima,
    SaaMinimaConfig, SaaMinimaSummary, analyze_saa_minima,
};
