//! Why a robot cannot be built: [`RobotError`], and the range check that names the
//! `plant.robot.*` key and takes its range from the key's row.

use thiserror::Error;

/// Errors building a [`super::RobotBody`].
#[derive(Debug, Error, PartialEq)]
pub enum RobotError {
    /// A parameter is out of range; `field` is the dotted scenario key.
    #[error("plant.robot.{field}: is {value}; allowed: {range}")]
    OutOfRange {
        field: String,
        value: f64,
        range: String,
    },
    /// A list is longer than allowed.
    #[error("plant.robot.{field}: has {count} entries; allowed: at most {max}")]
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

/// `value` against row `key` of `table` (one of the key tables in [`crate::config::keys`]),
/// the row's derived bounds from `value_of`: the error names `plant.robot.<name><key>` and
/// the row's range, so the reference and the check cannot differ.
pub(crate) fn check(
    table: &[models::keys::KeyDef],
    name: &str,
    key: &str,
    value: f64,
    value_of: &dyn Fn(&str) -> f64,
) -> Result<(), RobotError> {
    models::keys::def(table, key)
        .check(value, value_of)
        .map_err(|range| RobotError::OutOfRange {
            field: format!("{name}{key}"),
            value,
            range,
        })
}
