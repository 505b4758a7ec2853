//! Why a robot cannot be built: [`RobotError`], and the range check that names the
//! `plant.robot.*` key.

use thiserror::Error;

/// Errors building a [`super::RobotBody`].
#[derive(Debug, Error, PartialEq)]
pub enum RobotError {
    /// A parameter is out of range; `field` is the dotted scenario key.
    #[error("plant.robot.{field} = {value} is out of range: expected {range}")]
    OutOfRange {
        field: String,
        value: f64,
        range: String,
    },
    /// A list is longer than allowed.
    #[error("plant.robot.{field} has {count} entries; allowed: at most {max}")]
    TooMany {
        field: String,
        count: usize,
        max: usize,
    },
    /// The joint preset is not the companion-form second-order model the coupling needs.
    #[error(
        "joint preset {0}: the robot needs a second-order model ẍ = −a1·x − a2·ẋ + b·u with a1, a2, b > 0"
    )]
    UnsupportedPreset(String),
}

/// Checks `lo <= value <= hi` (and finite).
pub(crate) fn check(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), RobotError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(RobotError::OutOfRange {
            field: field.to_owned(),
            value,
            range: format!("[{lo}, {hi}]"),
        })
    }
}
