//! The disturbance kinds, one module each, and their registry: the one list of kinds that the
//! scenario tables ([`Disturbance`]), validation, both codecs, the hash words, the scenario
//! reference ([`DISTURBANCE_KINDS`]) and `inject`'s command line read.
//!
//! Adding a kind: its module (a struct with its fields, `#[serde(deny_unknown_fields)]`, and
//! its [`Kind`] with the [`KindDef`]), its line in `registry!` below, and its scenario or test.
//! The README's lists of kinds and the summary schema's are checked against [`REGISTRY`] by
//! tests (`piezogait/src/run/inject.rs`); a kind that needs a change the body cannot make yet
//! adds it to [`super::kind::Target`].

pub mod friction;
pub mod joint;
pub mod payload;
pub mod push;
pub mod terrain_patch;

#[cfg(test)]
pub mod ageing;

use models::keys::table::{n, row};
use models::keys::{KeyDef, KeyDefault, Range};
use serde::{Deserialize, Serialize};

use super::kind::{Kind, KindDef, Numbers, Target};
use crate::fields::FieldError;

/// The enum of the kinds and the registry, from one list of `Variant(Type)`: a variant's
/// name in kebab-case is its kind's name (tested), its type the kind's module's struct.
macro_rules! registry {
    ($($(#[$attr:meta])* $variant:ident($ty:ty),)*) => {
        /// What a disturbance changes, one variant per kind. In a scenario, `kind` names the
        /// variant (`kind = "friction"`) and the kind's fields sit beside it; another kind, a
        /// missing field or a field of another kind is refused when the scenario is read.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind", rename_all = "kebab-case")]
        pub enum Disturbance {
            $($(#[$attr])* $variant($ty),)*
        }

        /// Every kind, once, in the order the reference and `kind`'s range list them.
        pub const REGISTRY: &[&KindDef] = &[$($(#[$attr])* &<$ty as Kind>::DEF,)*];

        $($(#[$attr])*
        impl From<$ty> for Disturbance {
            fn from(k: $ty) -> Self {
                Disturbance::$variant(k)
            }
        })*

        impl Disturbance {
            /// Its kind's description.
            pub fn def(&self) -> &'static KindDef {
                match self {
                    $($(#[$attr])* Disturbance::$variant(_) => const { &<$ty as Kind>::DEF },)*
                }
            }

            /// Its numbers, in the order of its kind's [`KindDef::numbers`].
            pub fn numbers(&self) -> Numbers {
                match self {
                    $($(#[$attr])* Disturbance::$variant(k) => k.numbers(),)*
                }
            }

            /// The disturbance of kind `def` with numbers `v` (whole numbers whole).
            pub fn from_numbers(def: &KindDef, v: &Numbers) -> Option<Self> {
                match def.name {
                    $($(#[$attr])*
                    name if name == <$ty as Kind>::DEF.name => {
                        Some(Disturbance::$variant(<$ty as Kind>::from_numbers(v)))
                    })*
                    _ => None,
                }
            }

            /// Its kind's rules beyond the ranges of its rows.
            pub(super) fn rules(&self, prefix: &str) -> Result<(), FieldError> {
                match self {
                    $($(#[$attr])* Disturbance::$variant(k) => k.rules(prefix),)*
                }
            }

            /// Makes the change on `body`.
            pub fn apply(&self, body: &mut dyn Target) {
                match self {
                    $($(#[$attr])* Disturbance::$variant(k) => k.apply(body),)*
                }
            }
        }
    };
}

registry! {
    Friction(friction::Friction),
    Payload(payload::Payload),
    Push(push::Push),
    Joint(joint::Joint),
    TerrainPatch(terrain_patch::TerrainPatch),
    #[cfg(test)]
    Ageing(ageing::Ageing),
}

/// The registered kinds' names, as scenarios and `events.csv` spell them.
pub const KINDS: [&str; REGISTRY.len()] = {
    let mut k = [""; REGISTRY.len()];
    let mut i = 0;
    while i < k.len() {
        k[i] = REGISTRY[i].name;
        i += 1;
    }
    k
};

/// The kind spelled `name`.
pub fn by_name(name: &str) -> Option<&'static KindDef> {
    REGISTRY.iter().copied().find(|k| k.name == name)
}

/// The kind numbered `wire` on the wire.
pub fn by_wire(wire: u32) -> Option<&'static KindDef> {
    REGISTRY.iter().copied().find(|k| k.wire == wire)
}

/// The rows and description of the kind spelled `kind`.
pub fn disturbance_kind(kind: &str) -> Option<(&'static [KeyDef], &'static str)> {
    by_name(kind).map(|k| (k.rows, k.about))
}

/// `[[plant.disturbances]]`: the keys every kind has.
#[rustfmt::skip]
pub const DISTURBANCE: &[KeyDef] = &[
    row("t_s", "s", KeyDefault::Required, Range::Closed(n(0.0), n(1e6)),
        "simulation time from which it applies (at the first rendezvous at or after it); entries in time order", ""),
    row("kind", "", KeyDefault::Required, Range::Choice(&KINDS),
        "what changes; the kind's own keys sit beside it", ""),
];

/// The keys of each kind, in [`REGISTRY`] order: the kind, its rows, and what it does (the
/// scenario reference's shape).
pub const DISTURBANCE_KINDS: [(&str, &[KeyDef], &str); REGISTRY.len()] = {
    let mut k: [(&str, &[KeyDef], &str); REGISTRY.len()] = [("", &[], ""); REGISTRY.len()];
    let mut i = 0;
    while i < k.len() {
        k[i] = (REGISTRY[i].name, REGISTRY[i].rows, REGISTRY[i].about);
        i += 1;
    }
    k
};

#[cfg(test)]
mod tests;
