//! Disturbances: changes to the robot while it runs (friction, payload, a push, a joint's
//! stiffness or gain). Scheduled in the scenario at simulation times; each is applied at the
//! first rendezvous at or after its time, logged with that rendezvous time, and enters the
//! trajectory hash — so a run can be replayed from its log bit for bit.

use serde::{Deserialize, Serialize};

use crate::config::{FieldError, check_range, field_error};

/// `[[plant.disturbances]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Simulation time (s) from which it applies.
    pub t_s: f64,
    /// `"friction"` (value = new friction coefficient), `"payload"` (value = payload, kg),
    /// `"push"` (impulse_n_s on the body), `"joint"` (leg, joint: multiply stiffness a1 and
    /// gain b by `stiffness` and `gain`, e.g. actuator ageing).
    pub kind: String,
    #[serde(default)]
    pub value: Option<f64>,
    #[serde(default)]
    pub impulse_n_s: Option<[f64; 3]>,
    #[serde(default)]
    pub leg: Option<usize>,
    #[serde(default)]
    pub joint: Option<usize>,
    #[serde(default)]
    pub stiffness: Option<f64>,
    #[serde(default)]
    pub gain: Option<f64>,
}

impl Disturbance {
    /// A disturbance of `kind` at `t_s` with no parameters set yet.
    pub fn of_kind(kind: &str, t_s: f64) -> Self {
        Disturbance {
            t_s,
            kind: kind.to_owned(),
            value: None,
            impulse_n_s: None,
            leg: None,
            joint: None,
            stiffness: None,
            gain: None,
        }
    }

    /// The disturbance an injected message asks for, effective at `t_s`.
    pub fn from_inject(m: &ipc_types::Inject, t_s: f64) -> Option<Self> {
        let kind = match m.kind {
            1 => "friction",
            2 => "payload",
            3 => "push",
            4 => "joint",
            _ => return None,
        };
        let mut d = Disturbance::of_kind(kind, t_s);
        match m.kind {
            1 | 2 => d.value = Some(m.value),
            3 => d.impulse_n_s = Some(m.impulse_n_s),
            _ => {
                d.leg = Some(m.leg as usize);
                d.joint = Some(m.joint as usize);
                d.stiffness = Some(m.stiffness);
                d.gain = Some(m.gain);
            }
        }
        Some(d)
    }

    /// The message `piezogait inject` sends for this disturbance.
    pub fn to_inject(&self) -> ipc_types::Inject {
        let kind = match self.kind.as_str() {
            "friction" => 1,
            "payload" => 2,
            "push" => 3,
            _ => 4,
        };
        ipc_types::Inject {
            header: ipc_types::Header::at(0),
            kind,
            leg: self.leg.unwrap_or(0) as u32,
            joint: self.joint.unwrap_or(0) as u32,
            _reserved: 0,
            value: self.value.unwrap_or(0.0),
            impulse_n_s: self.impulse_n_s.unwrap_or([0.0; 3]),
            stiffness: self.stiffness.unwrap_or(1.0),
            gain: self.gain.unwrap_or(1.0),
        }
    }

    pub fn validate(&self, i: usize, legs: usize) -> Result<(), FieldError> {
        let f = |k: &str| format!("plant.disturbances[{i}].{k}");
        check_range(&f("t_s"), self.t_s, 0.0, 1e6, "s")?;
        let need = |v: Option<f64>, k: &str| v.ok_or_else(|| field_error(&f(k), "is missing"));
        match self.kind.as_str() {
            "friction" => check_range(&f("value"), need(self.value, "value")?, 0.0, 10.0, ""),
            "payload" => check_range(&f("value"), need(self.value, "value")?, 0.0, 1e-3, "kg"),
            "push" => {
                let p = self
                    .impulse_n_s
                    .ok_or_else(|| field_error(&f("impulse_n_s"), "is missing"))?;
                for v in p {
                    check_range(&f("impulse_n_s"), v, -1e-3, 1e-3, "N·s")?;
                }
                Ok(())
            }
            "joint" => {
                let leg = self
                    .leg
                    .ok_or_else(|| field_error(&f("leg"), "is missing"))?;
                if leg >= legs {
                    return Err(field_error(
                        &f("leg"),
                        format!("is {leg}; allowed: 0..{legs}"),
                    ));
                }
                let joint = self
                    .joint
                    .ok_or_else(|| field_error(&f("joint"), "is missing"))?;
                if joint >= 2 {
                    return Err(field_error(
                        &f("joint"),
                        format!("is {joint}; allowed: 0 (lift) or 1 (swing)"),
                    ));
                }
                check_range(
                    &f("stiffness"),
                    need(self.stiffness, "stiffness")?,
                    0.1,
                    10.0,
                    "(factor)",
                )?;
                check_range(&f("gain"), need(self.gain, "gain")?, 0.1, 10.0, "(factor)")
            }
            k => Err(field_error(
                &f("kind"),
                format!("is {k:?}; allowed: \"friction\", \"payload\", \"push\", \"joint\""),
            )),
        }
    }

    /// The numbers that enter the hash, in a fixed order.
    pub fn hash_words(&self) -> [f64; 8] {
        let p = self.impulse_n_s.unwrap_or([0.0; 3]);
        [
            self.kind.len() as f64 + f64::from(self.kind.as_bytes()[0]),
            self.value.unwrap_or(0.0),
            p[0],
            p[1],
            p[2],
            self.leg.unwrap_or(0) as f64 * 16.0 + self.joint.unwrap_or(0) as f64,
            self.stiffness.unwrap_or(1.0),
            self.gain.unwrap_or(1.0),
        ]
    }
}
