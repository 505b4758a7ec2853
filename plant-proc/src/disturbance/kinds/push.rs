//! `push`: an impulse on the body.

use models::keys::table::{n, row};
use models::keys::{KeyDefault, Range};
use serde::{Deserialize, Serialize};

use crate::disturbance::kind::{
    Cli, Column, Kind, KindDef, Numbers, Slot, Target, arg, number, numbers,
};

/// An impulse on the body (N·s, x y z; y is up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    pub impulse_n_s: [f64; 3],
}

impl Kind for Push {
    #[rustfmt::skip]
    const DEF: KindDef = KindDef {
        name: "push",
        wire: 3,
        about: "an impulse on the body",
        rows: &[
            row("impulse_n_s", "N·s", KeyDefault::Required, Range::Each(3, n(-1e-3), n(1e-3)),
                "impulse on the body, [x, y, z] (y up); its norm at most mass × foot_radius_m / dt (1.16e-4 N·s, 2.5 m/s for the default robot: a step resolves no faster foot)", ""),
        ],
        numbers: &[
            number("impulse_n_s", "impulse_n_s[0]", Slot::Impulse(0), Column::ImpulseX,
                arg("x", "X", "Impulse along x, the walking direction (N·s, in [-1e-3, 1e-3])")),
            number("impulse_n_s", "impulse_n_s[1]", Slot::Impulse(1), Column::ImpulseY,
                arg("y", "Y", "Impulse along y, up (N·s, in [-1e-3, 1e-3])")),
            number("impulse_n_s", "impulse_n_s[2]", Slot::Impulse(2), Column::ImpulseZ,
                arg("z", "Z", "Impulse along z, sideways (N·s, in [-1e-3, 1e-3])")),
        ],
        cli: Cli {
            name: "push",
            about: "An impulse on the body (N·s, x y z; y is up). Negative values need no `--`",
            example: "0 0 1e-7",
            example_note: "sideways, +z",
            order: &[0, 1, 2],
        },
    };

    fn numbers(&self) -> Numbers {
        numbers(self.impulse_n_s)
    }

    fn from_numbers(v: &Numbers) -> Self {
        Push {
            impulse_n_s: [v[0], v[1], v[2]],
        }
    }

    fn apply(&self, body: &mut dyn Target) {
        body.apply_push(self.impulse_n_s);
    }
}
