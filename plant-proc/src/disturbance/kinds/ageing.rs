//! A throw-away kind, registered in test builds only: what adding a kind takes (this module,
//! its two lines in the registry, its tests in `tests.rs`). `ageing`: both joints of leg
//! `leg` lose stiffness and gain by the factor `factor`, through the body's joint scales;
//! on the wire its factor rides in `value`, in `events.csv` in `stiffness`.

use models::keys::table::{n, row};
use models::keys::{Bound, KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ageing {
    pub leg: usize,
    pub factor: f64,
}

impl Kind for Ageing {
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "ageing",
        wire: 99,
        about: "a leg's actuators age",
        rows: &[
            row("leg", "", KeyDefault::Required, Range::Int(n(0.0), Bound::Plus { key: "plant.legs", add: -1.0 }), "the leg", ""),
            row("factor", "(factor)", KeyDefault::Required, Range::Closed(n(0.1), n(1.0)), "multiplies both joints' stiffness and gain", ""),
        ],
        numbers: &[
            number("leg", "leg", Slot::Leg, Column::Leg, arg("leg", "LEG", "Leg index")),
            number("factor", "factor", Slot::Value, Column::Stiffness, arg("factor", "FACTOR", "Factor, in [0.1, 1]")),
        ],
        cli: Cli {
            name: "ageing",
            about: "Both joints of a leg age",
            example: "2 0.9",
            example_note: "",
            order: &[0, 1],
        },
    };

    fn numbers(&self) -> Numbers {
        numbers([self.leg as f64, self.factor])
    }

    fn from_numbers(v: &Numbers) -> Self {
        Ageing {
            leg: v[0] as usize,
            factor: v[1],
        }
    }

    fn apply(&self, body: &mut dyn Target) {
        for joint in 0..2 {
            body.set_joint_scales(self.leg, joint, self.factor, self.factor);
        }
    }
}
