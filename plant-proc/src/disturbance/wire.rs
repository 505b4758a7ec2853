//! The one codec between a [`Disturbance`] and the fixed-size wire message [`Inject`] that
//! `piezogait inject` sends to a running plant. Only this file knows the kind numbers and which
//! wire field carries what.
//!
//! | kind | `kind` | fields used |
//! |---|---|---|
//! | friction | 1 | `value` |
//! | payload | 2 | `value` (kg) |
//! | push | 3 | `impulse_n_s` |
//! | joint | 4 | `leg`, `joint`, `stiffness`, `gain` |
//! | terrain-patch | 5 | `value` (μ); the rectangle: x0, z0, x1 in `impulse_n_s`, z1 in `stiffness` |
//!
//! Fields a kind does not use are sent at their neutral values (value 0, impulse 0, leg and
//! joint 0, stiffness and gain 1) and ignored on receipt.

use ipc_types::{Header, Inject, PROTOCOL_VERSION};

use super::Disturbance;

/// Why an [`Inject`] message is not a disturbance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("protocol version {theirs} (this plant speaks {PROTOCOL_VERSION})")]
    Protocol { theirs: u32 },
    #[error("unknown injection kind {0}")]
    UnknownKind(u32),
}

impl Disturbance {
    /// The message `piezogait inject` sends for this disturbance, as injection `id`.
    pub fn to_inject(&self, id: u64) -> Inject {
        let f = self.flat();
        let (kind, impulse_n_s, stiffness) = match *self {
            Disturbance::Friction { .. } => (1, f.impulse_n_s, f.stiffness),
            Disturbance::Payload { .. } => (2, f.impulse_n_s, f.stiffness),
            Disturbance::Push { .. } => (3, f.impulse_n_s, f.stiffness),
            Disturbance::Joint { .. } => (4, f.impulse_n_s, f.stiffness),
            Disturbance::TerrainPatch {
                rect_m: [x0, z0, x1, z1],
                ..
            } => (5, [x0, z0, x1], z1),
        };
        Inject {
            header: Header::at(0),
            id,
            kind,
            leg: f.leg as u32,
            joint: f.joint as u32,
            _reserved: 0,
            value: f.value,
            impulse_n_s,
            stiffness,
            gain: f.gain,
        }
    }

    /// The disturbance an injected message asks for (not yet validated for the run).
    pub fn from_inject(m: &Inject) -> Result<Self, WireError> {
        if m.header.protocol != PROTOCOL_VERSION {
            return Err(WireError::Protocol {
                theirs: m.header.protocol,
            });
        }
        Ok(match m.kind {
            1 => Disturbance::Friction { value: m.value },
            2 => Disturbance::Payload { value: m.value },
            3 => Disturbance::Push {
                impulse_n_s: m.impulse_n_s,
            },
            4 => Disturbance::Joint {
                leg: m.leg as usize,
                joint: m.joint as usize,
                stiffness: m.stiffness,
                gain: m.gain,
            },
            5 => {
                let [x0, z0, x1] = m.impulse_n_s;
                Disturbance::TerrainPatch {
                    value: m.value,
                    rect_m: [x0, z0, x1, m.stiffness],
                }
            }
            k => return Err(WireError::UnknownKind(k)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// As the transport stamps it.
    fn sent(d: &Disturbance) -> Inject {
        let mut m = d.to_inject(3);
        m.header.protocol = PROTOCOL_VERSION;
        m
    }

    #[test]
    fn every_kind_survives_the_message() {
        for d in [
            Disturbance::Friction { value: 0.3 },
            Disturbance::Payload { value: 2e-5 },
            Disturbance::Push {
                impulse_n_s: [0.0, -1e-7, 2e-7],
            },
            Disturbance::Joint {
                leg: 5,
                joint: 1,
                stiffness: 0.9,
                gain: 1.1,
            },
            Disturbance::TerrainPatch {
                value: 0.2,
                rect_m: [-1e-3, -2e-3, 3e-3, 4e-3],
            },
        ] {
            let m = sent(&d);
            let back = Disturbance::from_inject(&m).unwrap();
            assert_eq!(back, d);
            assert_eq!(back.hash_words(), d.hash_words());
        }
        let m = sent(&Disturbance::Friction { value: 0.3 });
        assert_eq!((m.kind, m.stiffness, m.gain), (1, 1.0, 1.0));
        let m = sent(&Disturbance::TerrainPatch {
            value: 0.2,
            rect_m: [1.0, 2.0, 3.0, 4.0],
        });
        assert_eq!(
            (m.kind, m.impulse_n_s, m.stiffness),
            (5, [1.0, 2.0, 3.0], 4.0)
        );
    }

    #[test]
    fn foreign_messages_are_refused() {
        let mut m = sent(&Disturbance::Friction { value: 0.3 });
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
