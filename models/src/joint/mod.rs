//! Piezoelectric leg-joint models: the nominal linear model (3.1), the unknown true plant (3.2)
//! within the bounds (3.3)/(3.4), the dissertation's presets, and exact switching integration.
//!
//! Conventions: SI units throughout (seconds, volts, rad or normalised output); the plant input
//! is the normalised u = V/u_max, so the on-off input of (3.12) is 0 or 1 and u_max is folded
//! into B, as in (3.31) and (3.58).
//!
//! - [`linear`]: [`LinearModel`] (3.1) and its [`Mode`]s.
//! - [`presets`]: `macro-testbed` (3.31)/(3.33) and `mems-leg` (3.58)/Table 3.2.
//! - [`uncertainty`]: bounds, [`Deviations`], [`UncertaintySpec`] and draws.
//! - [`nonlinear`]: the family of true plants, the proof that it respects the bounds, and what
//!   a preset's bounds allow ([`limits`], [`corners`]).
//! - [`plant`]: [`TruePlant`] and [`JointState`]; `advance` integrates one constant-input span.
//! - `exact` (private) and [`adaptive`]: the closed-form linear path and the Dormand–Prince solver.
//! - [`schedule`]: [`simulate_on_off`] and schedule validation.

pub mod adaptive;
mod error;
mod exact;
pub mod linear;
pub mod nonlinear;
pub mod plant;
pub mod presets;
pub mod schedule;
pub mod uncertainty;

pub use error::ModelError;
pub use linear::{LinearModel, Mode};
pub use nonlinear::{NonlinearTerms, corners, limits};
pub use plant::{JointState, TruePlant};
pub use presets::{JointPreset, PRESET_NAMES, preset};
pub use schedule::{ScheduleError, simulate_on_off, validate_schedule};
pub use uncertainty::{
    CORNER_COUNT, DeviationLimits, Deviations, UncertaintyBounds, UncertaintySpec, draw_deviations,
};

#[cfg(test)]
mod tests;
