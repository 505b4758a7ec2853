//! Disturbances: changes to the robot while it runs (friction, payload, a push, a joint's
//! stiffness or gain, a friction patch appearing on the ground). Scheduled in the scenario at
//! simulation times ([`ScheduledDisturbance`]) or injected while running (`piezogait inject`);
//! each is applied at the first rendezvous at or after its time, logged with that rendezvous
//! time, and enters the trajectory hash — so a run can be replayed from its log bit for bit.
//!
//! - [`kind`]: what describes a kind ([`kind::KindDef`], [`kind::Kind`]) and what it can
//!   change on a body ([`kind::Target`]).
//! - [`kinds`]: the kinds, one module each, and their registry, which makes [`Disturbance`]
//!   (one variant per kind).
//! - this module: the schedule, validation and the words a disturbance adds to the hash.
//! - [`wire`]: the one codec to and from the wire message [`ipc_types::Inject`].
//! - [`csv`]: the one codec to and from a row of `events.csv` (what `replay` replays).
//!
//! Nothing here imports the plant's configuration or its robot: `config` assembles the key
//! tables from [`kinds`], and the robot body implements [`kind::Target`].

pub mod csv;
pub mod kind;
pub mod kinds;
pub mod wire;

use serde::{Deserialize, Serialize};

pub use kinds::Disturbance;

use crate::fields::{FieldError, check_field};

/// `v` against row `key` of `rows` (a kind's, or [`kinds::DISTURBANCE`]), the bound
/// `plant.legs` being `legs`; the error names `field` and the row's range.
fn check(
    rows: &[models::keys::KeyDef],
    key: &str,
    field: &str,
    v: f64,
    legs: usize,
) -> Result<(), FieldError> {
    let at = |k: &str| match k {
        "plant.legs" => legs as f64,
        _ => f64::NAN,
    };
    check_field(field, rows, key, v, &at)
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
        check(
            kinds::DISTURBANCE,
            "t_s",
            &format!("{prefix}t_s"),
            self.t_s,
            legs,
        )?;
        self.what.validate(&prefix, legs)
    }
}

impl Disturbance {
    /// The kinds, as scenarios and `events.csv` spell them.
    pub const KINDS: [&'static str; kinds::REGISTRY.len()] = kinds::KINDS;

    /// The kind, as scenarios and `events.csv` spell it.
    pub fn kind(&self) -> &'static str {
        self.def().name
    }

    /// Checks the values for a run of `legs` legs; errors name `<prefix><field>` (the prefix
    /// is `plant.disturbances[i].` in a scenario, empty for a command line).
    pub fn validate(&self, prefix: &str, legs: usize) -> Result<(), FieldError> {
        let def = self.def();
        for (n, v) in def.numbers.iter().zip(self.numbers()) {
            check(def.rows, n.key, &format!("{prefix}{}", n.field), v, legs)?;
        }
        self.rules(prefix)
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

#[cfg(test)]
mod tests {
    use super::*;
    use kinds::friction::Friction;
    use kinds::joint::Joint;
    use kinds::payload::Payload;
    use kinds::push::Push;
    use kinds::terrain_patch::TerrainPatch;

    fn patch() -> Disturbance {
        Disturbance::TerrainPatch(TerrainPatch {
            value: 0.2,
            rect_m: [-1e-3, -2e-3, 3e-3, 4e-3],
        })
    }

    fn one_of_each() -> [Disturbance; 5] {
        [
            Disturbance::Friction(Friction { value: 0.3 }),
            Disturbance::Payload(Payload { value: 2e-5 }),
            Disturbance::Push(Push {
                impulse_n_s: [1e-7, -2e-7, 3e-7],
            }),
            Disturbance::Joint(Joint {
                leg: 2,
                joint: 1,
                stiffness: 0.9,
                gain: 0.95,
            }),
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
        // The shipped kinds (a test build registers a throw-away one after them).
        let kinds: Vec<&str> = one_of_each().iter().map(Disturbance::kind).collect();
        assert_eq!(kinds, Disturbance::KINDS[..5]);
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
            (2.0, Disturbance::Payload(Payload { value: 20e-6 }))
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
        let e = Disturbance::TerrainPatch(TerrainPatch {
            value: 0.2,
            rect_m: [1e-3, 0.0, 0.0, 1e-3],
        })
        .validate("plant.disturbances[2].", 6)
        .unwrap_err();
        assert_eq!(e.field, "plant.disturbances[2].rect_m[2] (x1)");
        let e = Disturbance::TerrainPatch(TerrainPatch {
            value: f64::NAN,
            rect_m: [0.0; 4],
        })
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
        let leg = Disturbance::Joint(Joint {
            leg: 6,
            joint: 0,
            stiffness: 1.0,
            gain: 1.0,
        });
        assert_eq!(
            leg.validate("", 6).unwrap_err().to_string(),
            "leg: is 6; allowed: integers 0..=5 (plant.legs − 1)"
        );
        let push = Disturbance::Push(Push {
            impulse_n_s: [0.0, 2e-3, 0.0],
        });
        assert_eq!(
            push.validate("", 6).unwrap_err().to_string(),
            "impulse_n_s[1]: is 0.002; allowed: 3 numbers, each in [-0.001, 0.001] N·s"
        );
        for d in one_of_each() {
            d.validate("", 6).unwrap();
        }
    }
}
