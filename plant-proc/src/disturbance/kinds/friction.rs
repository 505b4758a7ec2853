//! `friction`: the ground's friction changes, everywhere.

use models::keys::table::{n, row};
use models::keys::{KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};

/// Coulomb friction, wherever a scenario sets it (`plant.robot.friction`, a patch, a friction
/// disturbance): 0 (ice-like) up to 10, far above any dry pair (rubber on glass is ~2-3); the
/// contact solver takes any value, so the cap only catches typos.
pub const FRICTION: Range = Range::Closed(n(0.0), n(10.0));

/// `value`: the effective friction of every ground contact from now on, patches included
/// (which it removes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    pub value: f64,
}

impl Kind for Friction {
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "friction",
        wire: 1,
        about: "the ground's friction changes",
        rows: &[
            row("value", "", KeyDefault::Required, FRICTION, "the friction of every ground contact from now on (it removes the patches)", ""),
        ],
        numbers: &[
            number("value", "value", Slot::Value, Column::FrictionMu,
                arg("value", "MU", "Effective contact friction coefficient μ, in [0, 10] (the shipped ground has 0.8)")),
        ],
        cli: Cli {
            name: "friction",
            about: "Friction coefficient of every ground contact from now on (patches included, which it removes)",
            example: "0.3",
            example_note: "",
            order: &[0],
        },
    };

    fn numbers(&self) -> Numbers {
        numbers([self.value])
    }

    fn from_numbers(v: &Numbers) -> Self {
        Friction { value: v[0] }
    }

    fn apply(&self, body: &mut dyn Target) {
        body.set_friction(self.value);
    }
}
