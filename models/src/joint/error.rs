//! Errors of model construction and plant drawing.

use thiserror::Error;

/// Why a [`LinearModel`](super::LinearModel), a [`TruePlant`](super::TruePlant) or an
/// uncertainty specification was rejected. Every message names the offending quantity.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// The state dimension M of (3.1) is zero.
    #[error("model order must be at least 1 (A is 0x0)")]
    EmptyModel,
    /// A matrix or vector has the wrong shape for the model order.
    #[error("{what} has shape {got}, expected {expected}")]
    Shape {
        /// Which matrix or vector (e.g. "B").
        what: &'static str,
        /// The shape it must have, e.g. "2x1".
        expected: String,
        /// The shape it has.
        got: String,
    },
    /// A matrix or parameter contains NaN or an infinity.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which matrix or parameter.
        what: &'static str,
    },
    /// (3.1)/(3.7) require an asymptotically stable nominal model.
    #[error("{what} is not asymptotically stable: eigenvalue {re} + {im}i has Re >= 0")]
    Unstable {
        /// Which system matrix.
        what: &'static str,
        /// Real part of the offending eigenvalue (1/s).
        re: f64,
        /// Imaginary part of the offending eigenvalue (rad/s).
        im: f64,
    },
    /// The input level u_max must be a positive finite voltage.
    #[error("u_max must be a positive finite voltage, got {0} V")]
    InvalidUMax(f64),
    /// An uncertainty bound matrix of (3.3)/(3.4) is malformed.
    #[error("uncertainty bound {what}: {reason}")]
    InvalidBounds {
        /// Which bound matrix (e.g. "C_xb'").
        what: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The drawn-plant family needs a structure this model does not have.
    #[error(
        "no uncertainty family for this model: {reason}; only `UncertaintySpec::None` is allowed"
    )]
    NoFamily {
        /// Which structural requirement failed.
        reason: &'static str,
    },
    /// An explicit deviation exceeds what the preset's bounds allow.
    #[error("deviation `{name}` = {value} is outside the allowed range [-{max}, {max}]")]
    DeviationOutOfRange {
        /// Field of [`Deviations`](super::Deviations).
        name: &'static str,
        /// The requested value.
        value: f64,
        /// The largest magnitude allowed by (3.3)/(3.4) for this preset.
        max: f64,
    },
    /// `UncertaintySpec::Corner(i)` with `i` past the last corner.
    #[error("corner index {index} is out of range: there are {count} corners (0..{count})")]
    CornerIndex {
        /// Requested index.
        index: usize,
        /// Number of corners.
        count: usize,
    },
}
