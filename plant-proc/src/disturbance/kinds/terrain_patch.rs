//! `terrain-patch`: a friction patch appears on the ground.

use models::keys::table::{n, row};
use models::keys::{KeyDefault, Range};
use serde::{Deserialize, Serialize};

use super::friction::FRICTION;
use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};
use crate::fields::{FieldError, field_error};

/// A friction patch `value` appears over the ground-frame rectangle `rect_m` =
/// [x0, z0, x1, z1] (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainPatch {
    pub value: f64,
    pub rect_m: [f64; 4],
}

impl Kind for TerrainPatch {
    // The rectangle rides in wire slots the kind has no other use for (it was added without
    // changing the message's layout).
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "terrain-patch",
        wire: 5,
        about: "a friction patch appears",
        rows: &[
            row("value", "", KeyDefault::Required, FRICTION, "the patch's friction", ""),
            row("rect_m", "m", KeyDefault::Required, Range::Each(4, n(-100.0), n(100.0)),
                "the ground-frame rectangle [x0, z0, x1, z1], x1 ≥ x0 and z1 ≥ z0", ""),
        ],
        numbers: &[
            number("value", "value", Slot::Value, Column::FrictionMu,
                arg("mu", "MU", "Friction coefficient μ on the patch, in [0, 10]")),
            number("rect_m", "rect_m[0] (x0)", Slot::Impulse(0), Column::X0,
                arg("x0", "X0", "Rectangle's smaller x corner (m, ground frame; x is the walking direction)")),
            number("rect_m", "rect_m[1] (z0)", Slot::Impulse(1), Column::Z0,
                arg("z0", "Z0", "Rectangle's smaller z corner (m, ground frame; z is sideways)")),
            number("rect_m", "rect_m[2] (x1)", Slot::Impulse(2), Column::X1,
                arg("x1", "X1", "Rectangle's larger x corner (m)")),
            number("rect_m", "rect_m[3] (z1)", Slot::Stiffness, Column::Z1,
                arg("z1", "Z1", "Rectangle's larger z corner (m)")),
        ],
        cli: Cli {
            name: "patch",
            about: "A friction patch MU appearing over the ground-frame rectangle [X0, X1] × [Z0, Z1] (m)",
            example: "0.01 -0.005 0.02 0.005 0.2",
            example_note: "a slippery strip 1-2 cm ahead",
            order: &[1, 2, 3, 4, 0],
        },
    };

    fn numbers(&self) -> Numbers {
        let [x0, z0, x1, z1] = self.rect_m;
        numbers([self.value, x0, z0, x1, z1])
    }

    fn from_numbers(v: &Numbers) -> Self {
        TerrainPatch {
            value: v[0],
            rect_m: [v[1], v[2], v[3], v[4]],
        }
    }

    /// The rule the row states in words: a rectangle, not an inverted one.
    fn rules(&self, prefix: &str) -> Result<(), FieldError> {
        let names = ["x0", "z0", "x1", "z1"];
        for (i, lo) in [(2, 0), (3, 1)] {
            if self.rect_m[i] < self.rect_m[lo] {
                return Err(field_error(
                    &format!("{prefix}rect_m[{i}] ({})", names[i]),
                    format!(
                        "is {:?}; allowed: at least {} = {:?}",
                        self.rect_m[i], names[lo], self.rect_m[lo]
                    ),
                ));
            }
        }
        Ok(())
    }

    fn apply(&self, body: &mut dyn Target) {
        body.add_friction_patch(self.rect_m, self.value);
    }
}
