//! Typed errors of the offline analyses.

use thiserror::Error;

/// Why an analysis input was rejected. Every message names the offending quantity.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// The grid step must be positive and finite (s).
    #[error("grid step {0} s must be positive and finite")]
    BadStep(f64),
    /// The grid end must be positive, finite and at least one step (s).
    #[error("grid end {0} s must be finite and at least one grid step")]
    BadEnd(f64),
    /// A bound matrix does not match the model order, or has a negative or non-finite entry.
    #[error("bound matrix {what}: {reason}")]
    Bounds {
        /// Which matrix ("C_xb" or "C_u").
        what: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A switching schedule is not finite, non-negative and nondecreasing (3.13).
    #[error("schedule: {0}")]
    Schedule(#[from] models::joint::ScheduleError),
    /// The schedules of iterations k and k+1 must start at the same level and have the same
    /// number of instants, so that instant q of one corresponds to instant q of the other.
    #[error("schedules k and k+1 differ in initial level or number of instants ({k} vs {k1})")]
    MismatchedSchedules {
        /// Instants in iteration k.
        k: usize,
        /// Instants in iteration k+1.
        k1: usize,
    },
    /// A sample time is not (within rounding) a node of the time grid.
    #[error("sample time {0} s is not a node of the time grid")]
    SampleOffGrid(f64),
    /// A configuration value is out of range.
    #[error("configuration: {0}")]
    Config(&'static str),
    /// A named parameter is outside its allowed range.
    #[error("{name} = {value}: allowed {allowed}")]
    OutOfRange {
        /// The parameter, as the API or configuration names it.
        name: &'static str,
        /// The rejected value (a count is converted to f64).
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A switching instant is not (within rounding) a node of the analysis grid.
    #[error("switching instant tau_{q} = {value} s is not a multiple of the grid step {step} s")]
    InstantOffGrid {
        /// 1-based instant index q.
        q: usize,
        /// The instant (s).
        value: f64,
        /// The grid step (s).
        step: f64,
    },
    /// The controller rejected its parameters.
    #[error("controller parameters: {0}")]
    Controller(#[from] controllers::config::ConfigError),
    /// The controller asked for something the in-process driver does not do (an analog
    /// program, or a new program in the middle of an iteration).
    #[error("in-process driver: {0}")]
    Unsupported(&'static str),
}

impl AnalysisError {
    /// `Err(OutOfRange)` unless `lo < value ≤ hi` (finite).
    pub(crate) fn open_closed(
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
        allowed: &'static str,
    ) -> Result<(), AnalysisError> {
        Self::require(value > lo && value <= hi, name, value, allowed)
    }

    /// `Err(OutOfRange)` unless `lo ≤ value ≤ hi` (finite).
    pub(crate) fn closed(
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
        allowed: &'static str,
    ) -> Result<(), AnalysisError> {
        Self::require(value >= lo && value <= hi, name, value, allowed)
    }

    fn require(
        ok: bool,
        name: &'static str,
        value: f64,
        allowed: &'static str,
    ) -> Result<(), AnalysisError> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(AnalysisError::OutOfRange {
                name,
                value,
                allowed,
            })
        }
    }
}
