//! Disturbances: changes to the robot while it runs (friction, payload, a push, a joint's
//! stiffness or gain, a friction patch appearing on the ground). Scheduled in the scenario at
//! simulation times ([`ScheduledDisturbance`]) or injected while running (`piezogait inject`);
//! each is applied at the first rendezvous at or after its time, logged with that rendezvous
//! time, and enters the trajectory hash — so a run can be replayed from its log bit for bit.
//!
//! - this module: [`Disturbance`] (what changes, one variant per kind), its validation and the
//!   words it adds to the trajectory hash.
//! - [`wire`]: the one codec to and from the wire message [`ipc_types::Inject`].
//! - [`csv`]: the one codec to and from a row of `events.csv` (what `replay` replays).

pub mod csv;
pub mod wire;

use serde::{Deserialize, Serialize};

use models::keys::KeyDef;

use crate::config::keys::{DISTURBANCE, disturbance_kind};
use crate::fields::{FieldError, check_field};

/// `v` against row `key` of `rows` ([`crate::config::keys::DISTURBANCE_KINDS`]), the bound
/// `plant.legs` being `legs`; the error names `field` and the row's range.
fn check(rows: &[KeyDef], key: &str, field: &str, v: f64, legs: usize) -> Result<(), FieldError> {
    let at = |k: &str| match k {
        "plant.legs" => legs as f64,
        _ => f64::NAN,
    };
    check_field(field, rows, key, v, &at)
}

/// What a disturbance changes. In a scenario, `kind` names the variant (`kind = "friction"`)
/// and the variant's fields sit beside it; another kind, a missing field or a field of another
/// kind is refused when the scenario is read.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Disturbance {
    /// `value`: the effective friction of every ground contact from now on, patches included
    /// (which it removes).
    Friction { value: f64 },
    /// `value`: the payload on the body (kg), replacing `plant.robot.payload_kg`.
    Payload { value: f64 },
    /// An impulse on the body (N·s, x y z; y is up).
    Push { impulse_n_s: [f64; 3] },
    /// Multiplies the stiffness a1 and the gain b of joint `joint` (0 lift, 1 swing) of leg
    /// `leg` by `stiffness` and `gain` (e.g. actuator ageing).
    Joint {
        leg: usize,
        joint: usize,
        stiffness: f64,
        gain: f64,
    },
    /// A friction patch `value` appears over the ground-frame rectangle `rect_m` =
    /// [x0, z0, x1, z1] (m).
    TerrainPatch { value: f64, rect_m: [f64; 4] },
}

/// `[[plant.disturbances]]`: a disturbance and the simulation time (s) from which it applies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScheduledDisturbance {
    /// Simulation time (s) from which it applies.
    pub t_s: f64,
    #[serde(flatten)]
    pub what: Disturbance,
}

impl ScheduledDisturbance {
    /// Checks entry `i` of `[[plant.disturbances]]` for a run of `legs` legs; errors name
    /// `plant.disturbances[i].<field>`.
    pub fn validate(&self, i: usize, legs: usize) -> Result<(), FieldError> {
        let prefix = format!("plant.disturbances[{i}].");
        check(DISTURBANCE, "t_s", &format!("{prefix}t_s"), self.t_s, legs)?;
        self.what.validate(&prefix, legs)
    }
}

impl Disturbance {
    /// The kinds, as scenarios and `events.csv` spell them.
    pub const KINDS: [&'static str; 5] = ["friction", "payload", "push", "joint", "terrain-patch"];

    /// The kind, as scenarios and `events.csv` spell it.
    pub fn kind(&self) -> &'static str {
        match self {
            Disturbance::Friction { .. } => "friction",
            Disturbance::Payload { .. } => "payload",
            Disturbance::Push { .. } => "push",
            Disturbance::Joint { .. } => "joint",
            Disturbance::TerrainPatch { .. } => "terrain-patch",
        }
    }

    /// Checks the values for a run of `legs` legs; errors name `<prefix><field>` (the prefix
    /// is `plant.disturbances[i].` in a scenario, empty for a command line).
    pub fn validate(&self, prefix: &str, legs: usize) -> Result<(), FieldError> {
        let f = |k: &str| format!("{prefix}{k}");
        let (rows, _) = disturbance_kind(self.kind()).expect("every kind has its table");
        let check = |key: &str, field: &str, v: f64| check(rows, key, field, v, legs);
        match *self {
            Disturbance::Friction { value } | Disturbance::Payload { value } => {
                check("value", &f("value"), value)
            }
            Disturbance::Push { impulse_n_s } => {
                for (i, v) in impulse_n_s.into_iter().enumerate() {
                    check("impulse_n_s", &format!("{}[{i}]", f("impulse_n_s")), v)?;
                }
                Ok(())
            }
            Disturbance::Joint {
                leg,
                joint,
                stiffness,
                gain,
            } => {
                check("leg", &f("leg"), leg as f64)?;
                check("joint", &f("joint"), joint as f64)?;
                check("stiffness", &f("stiffness"), stiffness)?;
                check("gain", &f("gain"), gain)
            }
            Disturbance::TerrainPatch { value, rect_m } => {
                check("value", &f("value"), value)?;
                let r = f("rect_m");
                let names = ["x0", "z0", "x1", "z1"];
                for (i, (v, name)) in rect_m.into_iter().zip(names).enumerate() {
                    check("rect_m", &format!("{r}[{i}] ({name})"), v)?;
                }
                // The rule the row states in words: a rectangle, not an inverted one.
                for (i, lo) in [(2, 0), (3, 1)] {
                    if rect_m[i] < rect_m[lo] {
                        return Err(crate::fields::field_error(
                            &format!("{r}[{i}] ({})", names[i]),
                            format!(
                                "is {:?}; allowed: at least {} = {:?}",
                                rect_m[i], names[lo], rect_m[lo]
                            ),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Every kind's fields side by side (see [`Flat`]).
    fn flat(&self) -> Flat {
        let mut f = Flat::NEUTRAL;
        match *self {
            Disturbance::Friction { value } | Disturbance::Payload { value } => f.value = value,
            Disturbance::Push { impulse_n_s } => f.impulse_n_s = impulse_n_s,
            Disturbance::Joint {
                leg,
                joint,
                stiffness,
                gain,
            } => (f.leg, f.joint, f.stiffness, f.gain) = (leg, joint, stiffness, gain),
            Disturbance::TerrainPatch { value, rect_m } => (f.value, f.rect_m) = (value, rect_m),
        }
        f
    }

    /// The disturbance of `kind` (one of [`Self::KINDS`]) with its fields taken from `f`.
    fn from_flat(kind: &str, f: &Flat) -> Option<Self> {
        Some(match kind {
            "friction" => Disturbance::Friction { value: f.value },
            "payload" => Disturbance::Payload { value: f.value },
            "push" => Disturbance::Push {
                impulse_n_s: f.impulse_n_s,
            },
            "joint" => Disturbance::Joint {
                leg: f.leg,
                joint: f.joint,
                stiffness: f.stiffness,
                gain: f.gain,
            },
            "terrain-patch" => Disturbance::TerrainPatch {
                value: f.value,
                rect_m: f.rect_m,
            },
            _ => return None,
        })
    }

    /// The numbers that enter the hash, in a fixed order: a word for the kind, then the
    /// injection message's fields (so a patch's rectangle is in them).
    pub fn hash_words(&self) -> [f64; 8] {
        let m = self.to_inject(0);
        let p = m.impulse_n_s;
        let k = self.kind();
        [
            k.len() as f64 + f64::from(k.as_bytes()[0]),
            m.value,
            p[0],
            p[1],
            p[2],
            f64::from(m.leg) * 16.0 + f64::from(m.joint),
            m.stiffness,
            m.gain,
        ]
    }
}

/// Every kind's fields side by side, those a kind does not have at their neutral values:
/// the flat form both codecs carry.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Flat {
    value: f64,
    impulse_n_s: [f64; 3],
    leg: usize,
    joint: usize,
    stiffness: f64,
    gain: f64,
    rect_m: [f64; 4],
}

impl Flat {
    /// Value 0, impulse 0, leg and joint 0, stiffness and gain 1 (unchanged), rectangle 0.
    const NEUTRAL: Flat = Flat {
        value: 0.0,
        impulse_n_s: [0.0; 3],
        leg: 0,
        joint: 0,
        stiffness: 1.0,
        gain: 1.0,
        rect_m: [0.0; 4],
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patch() -> Disturbance {
        Disturbance::TerrainPatch {
            value: 0.2,
            rect_m: [-1e-3, -2e-3, 3e-3, 4e-3],
        }
    }

    fn one_of_each() -> [Disturbance; 5] {
        [
            Disturbance::Friction { value: 0.3 },
            Disturbance::Payload { value: 2e-5 },
            Disturbance::Push {
                impulse_n_s: [1e-7, -2e-7, 3e-7],
            },
            Disturbance::Joint {
                leg: 2,
                joint: 1,
                stiffness: 0.9,
                gain: 0.95,
            },
            patch(),
        ]
    }

    /// The words each kind has always hashed: those the string-kind struct this enum replaced
    /// gave (a fixed word per kind name; fields a kind does not have as value 0, impulse 0,
    /// leg and joint 0, stiffness and gain 1; a patch's z1 in the stiffness word), so the
    /// trajectory hashes of runs with disturbances do not change.
    #[test]
    fn hash_words_are_the_recorded_ones() {
        let words: Vec<[f64; 8]> = one_of_each().iter().map(Disturbance::hash_words).collect();
        assert_eq!(
            words,
            [
                [110.0, 0.3, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0],
                [119.0, 2e-5, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0],
                [116.0, 0.0, 1e-7, -2e-7, 3e-7, 0.0, 1.0, 1.0],
                [111.0, 0.0, 0.0, 0.0, 0.0, 33.0, 0.9, 0.95],
                [129.0, 0.2, -1e-3, -2e-3, 3e-3, 0.0, 4e-3, 1.0],
            ]
        );
        let kinds: Vec<&str> = one_of_each().iter().map(Disturbance::kind).collect();
        assert_eq!(kinds, Disturbance::KINDS);
    }

    /// The same words as bits, computed from the code before issue 23's changes: what every
    /// trajectory hash with a disturbance (`hexapod-disturbances`') is made of, frozen so a
    /// rework of the kinds cannot change them unnoticed.
    #[test]
    fn hash_words_are_these_bits() {
        let bits: Vec<[u64; 8]> = one_of_each()
            .iter()
            .map(|d| d.hash_words().map(f64::to_bits))
            .collect();
        const ONE: u64 = 0x3ff0000000000000;
        #[rustfmt::skip]
        const WANT: [[u64; 8]; 5] = [
            [0x405b800000000000, 0x3fd3333333333333, 0, 0, 0, 0, ONE, ONE],
            [0x405dc00000000000, 0x3ef4f8b588e368f1, 0, 0, 0, 0, ONE, ONE],
            [0x405d000000000000, 0, 0x3e7ad7f29abcaf48, 0xbe8ad7f29abcaf48, 0x3e9421f5f40d8376, 0, ONE, ONE],
            [0x405bc00000000000, 0, 0, 0, 0, 0x4040800000000000, 0x3feccccccccccccd, 0x3fee666666666666],
            [0x4060200000000000, 0x3fc999999999999a, 0xbf50624dd2f1a9fc, 0xbf60624dd2f1a9fc, 0x3f689374bc6a7efa, 0, 0x3f70624dd2f1a9fc, ONE],
        ];
        assert_eq!(bits, WANT);
    }

    #[test]
    fn scenario_tables_parse_as_before_and_other_kinds_are_refused() {
        let d: Vec<ScheduledDisturbance> = serde_json::from_value(serde_json::json!([
            {"t_s": 1.0, "kind": "friction", "value": 0.3},
            {"t_s": 2, "kind": "payload", "value": 20e-6},
            {"t_s": 2.5, "kind": "terrain-patch", "value": 0.2, "rect_m": [-1e-3, -2e-3, 3e-3, 4e-3]},
        ]))
        .unwrap();
        assert_eq!(d[0].what, one_of_each()[0]);
        assert_eq!(
            (d[1].t_s, d[1].what),
            (2.0, Disturbance::Payload { value: 20e-6 })
        );
        assert_eq!(d[2].what, patch());
        let text = serde_json::to_string(&d[0]).unwrap();
        assert_eq!(text, r#"{"t_s":1.0,"kind":"friction","value":0.3}"#);
        let bad = |v: serde_json::Value| {
            serde_json::from_value::<ScheduledDisturbance>(v)
                .unwrap_err()
                .to_string()
        };
        let e = bad(serde_json::json!({"t_s": 1.0, "kind": "gust", "value": 1.0}));
        for k in Disturbance::KINDS {
            assert!(e.contains("gust") && e.contains(&format!("`{k}`")), "{e}");
        }
        let e = bad(serde_json::json!({"t_s": 1.0, "kind": "friction", "value": 0.3, "leg": 1}));
        assert!(e.contains("unknown field `leg`"), "{e}");
        let e = bad(serde_json::json!({"t_s": 1.0, "kind": "terrain-patch", "value": 0.3}));
        assert!(e.contains("missing field `rect_m`"), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        let e = Disturbance::TerrainPatch {
            value: 0.2,
            rect_m: [1e-3, 0.0, 0.0, 1e-3],
        }
        .validate("plant.disturbances[2].", 6)
        .unwrap_err();
        assert_eq!(e.field, "plant.disturbances[2].rect_m[2] (x1)");
        let e = Disturbance::TerrainPatch {
            value: f64::NAN,
            rect_m: [0.0; 4],
        }
        .validate("plant.disturbances[0].", 6)
        .unwrap_err();
        assert_eq!(e.field, "plant.disturbances[0].value");
        let late = ScheduledDisturbance {
            t_s: -1.0,
            what: patch(),
        };
        assert_eq!(
            late.validate(3, 6).unwrap_err().field,
            "plant.disturbances[3].t_s"
        );
        let leg = Disturbance::Joint {
            leg: 6,
            joint: 0,
            stiffness: 1.0,
            gain: 1.0,
        };
        assert_eq!(
            leg.validate("", 6).unwrap_err().to_string(),
            "leg: is 6; allowed: integers 0..=5 (plant.legs − 1)"
        );
        let push = Disturbance::Push {
            impulse_n_s: [0.0, 2e-3, 0.0],
        };
        assert_eq!(
            push.validate("", 6).unwrap_err().to_string(),
            "impulse_n_s[1]: is 0.002; allowed: 3 numbers, each in [-0.001, 0.001] N·s"
        );
        for d in one_of_each() {
            d.validate("", 6).unwrap();
        }
    }
}
