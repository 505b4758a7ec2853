//! The column conventions every CSV of a run follows (issue 17), in one place so that the
//! writers (plant, controller hosts, launcher) and the readers agree:
//!
//! - a value with a unit carries it as the column name's suffix (`time_s`, `truth_rad`,
//!   `energy_j`); a dimensionless value says `_1` when it is a joint output (the macro
//!   testbed's normalised output: `truth_1`), and stays bare when it is a count, a flag, a
//!   level or a scale factor (`iteration`, `converged`, `level`, `gain`);
//! - `joint` holds the joint's name ([`JointName`]: `lift`/`swing` on a robot, `joint0`… on a
//!   single-joint plant) and `joint_index` its number, so nothing loses information;
//! - one value per cell: lists go to long-format files (one row per element).

use std::fmt;

use serde::{Deserialize, Serialize};

/// The unit of a joint's output y = C x (the preset's `output_unit`): an angle, or the
/// normalised output of the macro testbed and of custom models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputUnit {
    #[default]
    Rad,
    Normalised,
}

impl OutputUnit {
    /// From a preset's `output_unit` ("rad", or "1" for a normalised output).
    pub fn from_preset(unit: &str) -> Option<OutputUnit> {
        match unit {
            "rad" => Some(OutputUnit::Rad),
            "1" => Some(OutputUnit::Normalised),
            _ => None,
        }
    }

    /// Column suffix of an output value (`truth_rad`, `truth_1`).
    pub fn suffix(self) -> &'static str {
        match self {
            OutputUnit::Rad => "rad",
            OutputUnit::Normalised => "1",
        }
    }

    /// Column suffix of a squared output value (`cost_sq_rad2`, `cost_sq_1`).
    pub fn squared(self) -> &'static str {
        match self {
            OutputUnit::Rad => "rad2",
            OutputUnit::Normalised => "1",
        }
    }
}

/// The robot's joint names by joint index (joint 0 lifts the leg, joint 1 swings it).
pub const ROBOT_JOINTS: [&str; 2] = ["lift", "swing"];

/// A joint's name in a `joint` column: the robot's own names, else `joint<index>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointName {
    pub robot: bool,
    pub index: usize,
}

impl fmt::Display for JointName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.robot, ROBOT_JOINTS.get(self.index)) {
            (true, Some(n)) => f.write_str(n),
            _ => write!(f, "joint{}", self.index),
        }
    }
}

/// Exact seconds of an integer ns time, as `time_s` cells of integer-time files print them
/// (`1.000000000`: nine decimals, so no digit of `t_ns` is lost).
pub fn seconds(t_ns: u64) -> impl fmt::Display {
    struct S(u64);
    impl fmt::Display for S {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(
                f,
                "{}.{:09}",
                self.0 / 1_000_000_000,
                self.0 % 1_000_000_000
            )
        }
    }
    S(t_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_suffixes() {
        let name = |robot, index| JointName { robot, index }.to_string();
        assert_eq!([name(true, 0), name(true, 1)], ["lift", "swing"]);
        assert_eq!([name(false, 0), name(false, 1)], ["joint0", "joint1"]);
        assert_eq!(OutputUnit::from_preset("rad"), Some(OutputUnit::Rad));
        assert_eq!(
            OutputUnit::from_preset("1").map(OutputUnit::squared),
            Some("1")
        );
        assert_eq!(OutputUnit::from_preset("V"), None);
        assert_eq!(seconds(2_000_000_001).to_string(), "2.000000001");
        assert_eq!(seconds(5).to_string(), "0.000000005");
    }
}
