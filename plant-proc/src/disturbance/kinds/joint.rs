//! `joint`: one joint's stiffness and gain change (e.g. actuator ageing).

use models::keys::table::{n, row};
use models::keys::{Bound, KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};

/// Multiplies the stiffness a1 and the gain b of joint `joint` (0 lift, 1 swing) of leg
/// `leg` by `stiffness` and `gain`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    pub leg: usize,
    pub joint: usize,
    pub stiffness: f64,
    pub gain: f64,
}

impl Kind for Joint {
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "joint",
        wire: 4,
        about: "a joint's stiffness and gain change",
        rows: &[
            row("leg", "", KeyDefault::Required, Range::Int(n(0.0), Bound::Plus { key: "plant.legs", add: -1.0 }), "the leg", ""),
            row("joint", "", KeyDefault::Required, Range::Int(n(0.0), n(1.0)), "the joint: 0 = lift, 1 = swing", ""),
            row("stiffness", "(factor)", KeyDefault::Required, Range::Closed(n(0.1), n(10.0)), "multiplies the joint's stiffness a1 (e.g. actuator ageing)", "(3.1)"),
            row("gain", "(factor)", KeyDefault::Required, Range::Closed(n(0.1), n(10.0)), "multiplies the joint's gain b", "(3.1)"),
        ],
        numbers: &[
            number("leg", "leg", Slot::Leg, Column::Leg,
                arg("leg", "LEG", "Leg index (0 .. legs − 1; summary.json's `robot.legs`)")),
            number("joint", "joint", Slot::Joint, Column::JointIndex,
                arg("joint", "JOINT", "Joint of the leg: 0 = lift, 1 = swing")),
            number("stiffness", "stiffness", Slot::Stiffness, Column::Stiffness,
                arg("stiffness", "STIFFNESS", "Factor on the joint's stiffness a1 (in [0.1, 10]; 1 = unchanged)")),
            number("gain", "gain", Slot::Gain, Column::Gain,
                arg("gain", "GAIN", "Factor on the joint's input gain b (in [0.1, 10]; 1 = unchanged)")),
        ],
        cli: Cli {
            name: "joint",
            about: "Scale one joint's stiffness a1 and gain b (actuator ageing)",
            example: "2 1 0.9 0.95",
            example_note: "leg 2's swing joint 10 % softer, 5 % weaker",
            order: &[0, 1, 2, 3],
        },
    };

    fn numbers(&self) -> Numbers {
        numbers([
            self.leg as f64,
            self.joint as f64,
            self.stiffness,
            self.gain,
        ])
    }

    fn from_numbers(v: &Numbers) -> Self {
        Joint {
            leg: v[0] as usize,
            joint: v[1] as usize,
            stiffness: v[2],
            gain: v[3],
        }
    }

    fn apply(&self, body: &mut dyn Target) {
        body.set_joint_scales(self.leg, self.joint, self.stiffness, self.gain);
    }
}
