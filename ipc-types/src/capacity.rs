//! Fixed capacities of the messages. Exceeding one is an error ([`CapacityError`]), never a
//! silent truncation.

use thiserror::Error;

/// Legs one run may have (the robot supports any even count up to this).
pub const MAX_LEGS: usize = 48;
/// Joints per leg (lift, swing, and one spare).
pub const MAX_JOINTS_PER_LEG: usize = 3;
/// Switching instants one joint program may carry (a 37 kHz PWM tick of 1 ms needs 74).
pub const MAX_TOGGLES: usize = 128;
/// Power-truth events (edges, analog updates, samples) batched in one monitor message.
pub const POWER_EVENTS_PER_MSG: usize = 64;
/// Controller processes one run may have.
pub const MAX_CONTROLLER_PROCS: usize = MAX_LEGS;

#[derive(Debug, Error, PartialEq, Eq)]
#[error("{what} needs {needed} but the message capacity is {capacity} (constant {constant})")]
pub struct CapacityError {
    pub what: String,
    pub needed: usize,
    pub capacity: usize,
    pub constant: &'static str,
}

/// Checks `needed <= capacity`, naming the quantity and the constant on failure.
pub fn check_capacity(
    what: impl Into<String>,
    needed: usize,
    capacity: usize,
    constant: &'static str,
) -> Result<(), CapacityError> {
    if needed <= capacity {
        Ok(())
    } else {
        Err(CapacityError {
            what: what.into(),
            needed,
            capacity,
            constant,
        })
    }
}
