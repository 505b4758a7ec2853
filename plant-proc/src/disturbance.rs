//! Disturbances: changes to the robot while it runs (friction, payload, a push, a joint's
//! stiffness or gain, a friction patch appearing on the ground). Scheduled in the scenario at simulation times; each is applied at the
//! first rendezvous at or after its time, logged with that rendezvous time, and enters the
//! trajectory hash — so a run can be replayed from its log bit for bit.

use serde::{Deserialize, Serialize};

use crate::fields::{FieldError, check_range, field_error};

/// `[[plant.disturbances]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Simulation time (s) from which it applies.
    pub t_s: f64,
    /// `"friction"` (value = the effective friction of every ground contact from now on,
    /// patches included), `"payload"` (value = payload, kg), `"push"` (impulse_n_s on the
    /// body), `"joint"` (leg, joint: multiply stiffness a1 and gain b by `stiffness` and
    /// `gain`, e.g. actuator ageing), `"terrain-patch"` (a friction patch `value` appears over
    /// the ground-frame rectangle `rect_m`).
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
    /// `"terrain-patch"`: [x0, z0, x1, z1] (m) in the ground's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rect_m: Option<[f64; 4]>,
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
            rect_m: None,
        }
    }

    /// The disturbance an injected message asks for, effective at `t_s`.
    pub fn from_inject(m: &ipc_types::Inject, t_s: f64) -> Option<Self> {
        let kind = match m.kind {
            1 => "friction",
            2 => "payload",
            3 => "push",
            4 => "joint",
            5 => "terrain-patch",
            _ => return None,
        };
        let mut d = Disturbance::of_kind(kind, t_s);
        match m.kind {
            1 | 2 => d.value = Some(m.value),
            3 => d.impulse_n_s = Some(m.impulse_n_s),
            5 => {
                let [x0, z0, x1] = m.impulse_n_s;
                d.value = Some(m.value);
                d.rect_m = Some([x0, z0, x1, m.stiffness]);
            }
            _ => {
                d.leg = Some(m.leg as usize);
                d.joint = Some(m.joint as usize);
                d.stiffness = Some(m.stiffness);
                d.gain = Some(m.gain);
            }
        }
        Some(d)
    }

    /// The message `piezogait inject` sends for this disturbance. A terrain patch travels in
    /// the fields the other kinds use (see [`ipc_types::Inject`]), so the layout is unchanged.
    pub fn to_inject(&self) -> ipc_types::Inject {
        let kind = match self.kind.as_str() {
            "friction" => 1,
            "payload" => 2,
            "push" => 3,
            "terrain-patch" => 5,
            _ => 4,
        };
        let mut impulse_n_s = self.impulse_n_s.unwrap_or([0.0; 3]);
        let mut stiffness = self.stiffness.unwrap_or(1.0);
        if let Some([x0, z0, x1, z1]) = self.rect_m {
            impulse_n_s = [x0, z0, x1];
            stiffness = z1;
        }
        ipc_types::Inject {
            header: ipc_types::Header::at(0),
            kind,
            leg: self.leg.unwrap_or(0) as u32,
            joint: self.joint.unwrap_or(0) as u32,
            _reserved: 0,
            value: self.value.unwrap_or(0.0),
            impulse_n_s,
            stiffness,
            gain: self.gain.unwrap_or(1.0),
        }
    }

    pub fn validate(&self, i: usize, legs: usize) -> Result<(), FieldError> {
        let f = |k: &str| format!("plant.disturbances[{i}].{k}");
        check_range(&f("t_s"), self.t_s, 0.0, 1e6, "s")?;
        let need = |v: Option<f64>, k: &str| v.ok_or_else(|| field_error(&f(k), "is missing"));
        match self.kind.as_str() {
            "friction" => check_range(&f("value"), need(self.value, "value")?, 0.0, 10.0, ""),
            "terrain-patch" => {
                check_range(&f("value"), need(self.value, "value")?, 0.0, 10.0, "")?;
                let [x0, z0, x1, z1] = self
                    .rect_m
                    .ok_or_else(|| field_error(&f("rect_m"), "is missing ([x0, z0, x1, z1], m)"))?;
                let r = f("rect_m");
                check_range(&format!("{r}[0] (x0)"), x0, -100.0, 100.0, "m")?;
                check_range(&format!("{r}[1] (z0)"), z0, -100.0, 100.0, "m")?;
                check_range(&format!("{r}[2] (x1)"), x1, x0, 100.0, "m")?;
                check_range(&format!("{r}[3] (z1)"), z1, z0, 100.0, "m")
            }
            // The same range as plant.robot.payload_kg: the disturbance replaces it.
            "payload" => check_range(&f("value"), need(self.value, "value")?, 0.0, 1e-4, "kg"),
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
                format!(
                    "is {k:?}; allowed: \"friction\", \"payload\", \"push\", \"joint\", \"terrain-patch\""
                ),
            )),
        }
    }

    /// The numbers that enter the hash, in a fixed order: the injection message's fields
    /// (so a patch's rectangle is in them).
    pub fn hash_words(&self) -> [f64; 8] {
        let m = self.to_inject();
        let p = m.impulse_n_s;
        [
            self.kind.len() as f64 + f64::from(self.kind.as_bytes()[0]),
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

    fn patch() -> Disturbance {
        Disturbance {
            value: Some(0.2),
            rect_m: Some([-1e-3, -2e-3, 3e-3, 4e-3]),
            ..Disturbance::of_kind("terrain-patch", 0.5)
        }
    }

    #[test]
    fn a_patch_survives_the_injection_message() {
        let d = patch();
        d.validate(0, 6).unwrap();
        let back = Disturbance::from_inject(&d.to_inject(), 0.5).unwrap();
        assert_eq!(back, d);
        assert_eq!(back.hash_words(), d.hash_words());
        for k in ["friction", "payload", "push", "joint"] {
            let w = Disturbance::of_kind(k, 0.0).hash_words()[0];
            assert_ne!(w, d.hash_words()[0], "{k}");
        }
    }

    #[test]
    fn patch_errors_name_the_field() {
        let e = Disturbance {
            rect_m: Some([1e-3, 0.0, 0.0, 1e-3]),
            ..patch()
        }
        .validate(2, 6)
        .unwrap_err();
        assert!(
            e.field.contains("plant.disturbances[2].rect_m[2] (x1)"),
            "{e:?}"
        );
        let e = Disturbance {
            value: Some(f64::NAN),
            ..patch()
        }
        .validate(0, 6)
        .unwrap_err();
        assert_eq!(e.field, "plant.disturbances[0].value");
        let e = Disturbance {
            rect_m: None,
            ..patch()
        }
        .validate(0, 6)
        .unwrap_err();
        assert_eq!(e.field, "plant.disturbances[0].rect_m");
    }
}
