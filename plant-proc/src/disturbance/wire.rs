//! The one codec between a [`Disturbance`] and the fixed-size wire message [`Inject`] that
//! `piezogait inject` sends to a running plant: a kind's number and the slot each of its
//! numbers travels in are its [`KindDef`](super::kind::KindDef)'s ([`Slot`]). Slots a kind
//! does not use are sent at their neutral values (value 0, impulse 0, leg and joint 0,
//! stiffness and gain 1) and ignored on receipt.

use ipc_types::{Header, Inject, PROTOCOL_VERSION};

use super::Disturbance;
use super::kind::{MAX_NUMBERS, Slot};
use super::kinds;

/// Why an [`Inject`] message is not a disturbance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("protocol version {theirs} (this plant speaks {PROTOCOL_VERSION})")]
    Protocol { theirs: u32 },
    #[error("unknown injection kind {0}")]
    UnknownKind(u32),
}

/// Slot `s` of `m`, a whole number as its `f64`.
fn get(m: &Inject, s: Slot) -> f64 {
    match s {
        Slot::Value => m.value,
        Slot::Impulse(i) => m.impulse_n_s[i],
        Slot::Leg => f64::from(m.leg),
        Slot::Joint => f64::from(m.joint),
        Slot::Stiffness => m.stiffness,
        Slot::Gain => m.gain,
    }
}

/// Sets slot `s` of `m` to `v` (a whole number for [`Slot::whole`] slots).
fn set(m: &mut Inject, s: Slot, v: f64) {
    match s {
        Slot::Value => m.value = v,
        Slot::Impulse(i) => m.impulse_n_s[i] = v,
        Slot::Leg => m.leg = v as u32,
        Slot::Joint => m.joint = v as u32,
        Slot::Stiffness => m.stiffness = v,
        Slot::Gain => m.gain = v,
    }
}

impl Disturbance {
    /// The message `piezogait inject` sends for this disturbance, as injection `id`.
    pub fn to_inject(&self, id: u64) -> Inject {
        let def = self.def();
        let mut m = Inject {
            header: Header::at(0),
            id,
            kind: def.wire,
            leg: 0,
            joint: 0,
            _reserved: 0,
            value: 0.0,
            impulse_n_s: [0.0; 3],
            stiffness: 0.0,
            gain: 0.0,
        };
        for s in Slot::ALL {
            set(&mut m, s, s.neutral());
        }
        for (n, v) in def.numbers.iter().zip(self.numbers()) {
            set(&mut m, n.slot, v);
        }
        m
    }

    /// The disturbance an injected message asks for (not yet validated for the run).
    pub fn from_inject(m: &Inject) -> Result<Self, WireError> {
        if m.header.protocol != PROTOCOL_VERSION {
            return Err(WireError::Protocol {
                theirs: m.header.protocol,
            });
        }
        let def = kinds::by_wire(m.kind).ok_or(WireError::UnknownKind(m.kind))?;
        let mut v = [0.0; MAX_NUMBERS];
        for (n, x) in def.numbers.iter().zip(&mut v) {
            *x = get(m, n.slot);
        }
        Ok(Disturbance::from_numbers(def, &v).expect("every registered kind has its variant"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::kinds::friction::Friction;
    use crate::disturbance::kinds::joint::Joint;
    use crate::disturbance::kinds::payload::Payload;
    use crate::disturbance::kinds::push::Push;
    use crate::disturbance::kinds::terrain_patch::TerrainPatch;

    /// As the transport stamps it.
    fn sent(d: &Disturbance) -> Inject {
        let mut m = d.to_inject(3);
        m.header.protocol = PROTOCOL_VERSION;
        m
    }

    #[test]
    fn every_kind_survives_the_message() {
        for d in [
            Disturbance::Friction(Friction { value: 0.3 }),
            Disturbance::Payload(Payload { value: 2e-5 }),
            Disturbance::Push(Push {
                impulse_n_s: [0.0, -1e-7, 2e-7],
            }),
            Disturbance::Joint(Joint {
                leg: 5,
                joint: 1,
                stiffness: 0.9,
                gain: 1.1,
            }),
            Disturbance::TerrainPatch(TerrainPatch {
                value: 0.2,
                rect_m: [-1e-3, -2e-3, 3e-3, 4e-3],
            }),
        ] {
            let m = sent(&d);
            let back = Disturbance::from_inject(&m).unwrap();
            assert_eq!(back, d);
            assert_eq!(back.hash_words(), d.hash_words());
        }
        let m = sent(&Disturbance::Friction(Friction { value: 0.3 }));
        assert_eq!((m.kind, m.stiffness, m.gain), (1, 1.0, 1.0));
        let m = sent(&Disturbance::TerrainPatch(TerrainPatch {
            value: 0.2,
            rect_m: [1.0, 2.0, 3.0, 4.0],
        }));
        assert_eq!(
            (m.kind, m.impulse_n_s, m.stiffness),
            (5, [1.0, 2.0, 3.0], 4.0)
        );
    }

    #[test]
    fn foreign_messages_are_refused() {
        let mut m = sent(&Disturbance::Friction(Friction { value: 0.3 }));
        m.kind = 9;
        assert_eq!(Disturbance::from_inject(&m), Err(WireError::UnknownKind(9)));
        m.header.protocol = PROTOCOL_VERSION + 1;
        let e = Disturbance::from_inject(&m).unwrap_err().to_string();
        assert!(
            e.contains(&format!("protocol version {}", PROTOCOL_VERSION + 1)),
            "{e}"
        );
    }
}
