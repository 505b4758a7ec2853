//! `payload`: the payload on the body changes.

use models::keys::table::{n, row};
use models::keys::{KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};

/// Payload (kg), in `plant.robot.payload_kg` and a payload disturbance (which replaces it):
/// up to 100 mg, about twice the default robot's 45 mg.
pub const PAYLOAD: Range = Range::Closed(n(0.0), n(1e-4));

/// `value`: the payload on the body (kg), replacing `plant.robot.payload_kg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    pub value: f64,
}

impl Kind for Payload {
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "payload",
        wire: 2,
        about: "the payload changes",
        rows: &[
            row("value", "kg", KeyDefault::Required, PAYLOAD, "the payload on the body from now on, replacing plant.robot.payload_kg", ""),
        ],
        numbers: &[
            number("value", "value", Slot::Value, Column::PayloadKg,
                arg("kg", "KG", "Payload mass (kg, in [0, 1e-4]; 20 mg = 2e-5)")),
        ],
        cli: Cli {
            name: "payload",
            about: "The payload the body carries from now on (kg), replacing `plant.robot.payload_kg`",
            example: "2e-5",
            example_note: "20 mg",
            order: &[0],
        },
    };

    fn numbers(&self) -> Numbers {
        numbers([self.value])
    }

    fn from_numbers(v: &Numbers) -> Self {
        Payload { value: v[0] }
    }

    fn apply(&self, body: &mut dyn Target) {
        body.set_payload_kg(self.value);
    }
}
