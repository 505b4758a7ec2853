//! Which joint model each leg of a run runs against: the preset or a custom nominal model,
//! and the member of the plant family (3.2)–(3.4) (none, drawn, a corner, explicit
//! deviations, or a parametric corner outside the family).

use serde::{Deserialize, Serialize};

use super::PlantConfig;
use crate::fields::{FieldError, check_def, field_error};
use models::joint::{self, Deviations, JointPreset, LinearModel, UncertaintySpec};

/// Which plant family member each joint runs against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum UncertaintyKind {
    /// The nominal model (3.1).
    #[default]
    None,
    /// A seeded draw from the bounded family (3.2)–(3.4), independent per joint.
    Draw,
    /// Corner `(corner + leg) mod 8` of ±stiffness × ±gain × ±damping.
    Corners,
    /// The deviations in `[plant.deviations]`.
    Explicit,
    /// Corner `(corner + leg) mod 8` of ±`parametric.stiffness` × ±`parametric.gain` ×
    /// ±`parametric.damping` applied to the nominal (linear) model's a1, b and a2 — defaults
    /// ±5 %, ±5 %, ±20 %, the robustness corners of §3.3.4. A constant gain change is outside
    /// the bounded family (3.4) (it needs f_u(0) ≠ 0), so these are stress cases, not members.
    ParametricCorners,
}

/// `[plant.parametric]`: relative sizes of the parametric corners.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Parametric {
    pub stiffness: f64,
    pub gain: f64,
    pub damping: f64,
}

impl Default for Parametric {
    fn default() -> Self {
        Parametric {
            stiffness: 0.05,
            gain: 0.05,
            damping: 0.2,
        }
    }
}

/// A custom nominal model, instead of a preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomModel {
    /// State matrix A, row by row (s⁻¹ units of the states).
    pub a: Vec<Vec<f64>>,
    /// Input matrix B per unit of normalised input.
    pub b: Vec<f64>,
    /// Output row C.
    pub c: Vec<f64>,
    /// The 'on' voltage (V).
    pub u_max_v: f64,
}

/// `[plant.deviations]` for `uncertainty = "explicit"` (see [`Deviations`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExplicitDeviations {
    pub stiffness: f64,
    pub damping: f64,
    pub gain: f64,
    pub hardening: f64,
    pub hysteresis: f64,
}

impl PlantConfig {
    /// The joint preset (or the custom model wrapped as one, without bounds).
    pub fn preset(&self) -> Result<JointPreset, FieldError> {
        if self.preset == "custom" {
            let c = self.custom.as_ref().ok_or_else(|| {
                field_error(
                    "plant.custom",
                    "is missing; preset = \"custom\" needs [plant.custom]",
                )
            })?;
            return custom_preset(c);
        }
        joint::preset(&self.preset).ok_or_else(|| {
            field_error(
                "plant.preset",
                format!(
                    "is {:?}; allowed: {} or \"custom\"",
                    self.preset,
                    joint::PRESET_NAMES
                        .iter()
                        .map(|n| format!("{n:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
    }

    /// The plant-family member of `leg`.
    pub fn spec_for(&self, leg: usize) -> UncertaintySpec {
        match self.uncertainty {
            UncertaintyKind::None => UncertaintySpec::None,
            UncertaintyKind::Draw => UncertaintySpec::Draw,
            UncertaintyKind::Corners => {
                UncertaintySpec::Corner((self.corner + leg) % joint::CORNER_COUNT)
            }
            UncertaintyKind::Explicit => {
                UncertaintySpec::Explicit(to_deviations(&self.deviations.unwrap_or_default()))
            }
            // Built separately (see `parametric_corner`); the spec is unused.
            UncertaintyKind::ParametricCorners => UncertaintySpec::None,
        }
    }

    /// The nominal model of `leg` scaled to its parametric corner: a1·(1 ± stiffness),
    /// b·(1 ± gain), a2·(1 ± damping); corner bits 0, 1, 2 choose the signs (set: +).
    pub fn parametric_corner(&self, leg: usize) -> Result<LinearModel, FieldError> {
        let p = self.preset()?;
        let m = &p.model;
        if m.order() != 2 || m.a[(0, 0)] != 0.0 || m.a[(0, 1)] != 1.0 {
            return Err(field_error(
                "plant.uncertainty",
                "parametric-corners needs a second-order companion-form model",
            ));
        }
        let i = (self.corner + leg) % joint::CORNER_COUNT;
        let sign = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
        let q = &self.parametric;
        let mut a = m.a.clone();
        a[(1, 0)] *= 1.0 + sign(0) * q.stiffness;
        a[(1, 1)] *= 1.0 + sign(2) * q.damping;
        let b = &m.b * (1.0 + sign(1) * q.gain);
        LinearModel::new(a, b, m.c.clone())
            .map_err(|e| field_error("plant.parametric", e.to_string()))
    }
}

pub(super) fn to_deviations(d: &ExplicitDeviations) -> Deviations {
    Deviations {
        stiffness: d.stiffness,
        damping: d.damping,
        gain: d.gain,
        hardening: d.hardening,
        hysteresis: d.hysteresis,
    }
}

fn custom_preset(c: &CustomModel) -> Result<JointPreset, FieldError> {
    use nalgebra::{DMatrix, DVector, RowDVector};
    let m = c.b.len();
    if m == 0 || c.a.len() != m || c.a.iter().any(|r| r.len() != m) || c.c.len() != m {
        return Err(field_error(
            "plant.custom",
            format!("needs a square a (M×M), b of length M and c of length M; got b of length {m}"),
        ));
    }
    check_def(
        "plant.custom",
        super::keys::CUSTOM,
        "u_max_v",
        c.u_max_v,
        &|_| f64::NAN,
    )?;
    let a = DMatrix::from_row_iterator(m, m, c.a.iter().flatten().copied());
    let model = LinearModel::new(
        a,
        DVector::from_vec(c.b.clone()),
        RowDVector::from_vec(c.c.clone()),
    )
    .map_err(|e| field_error("plant.custom", e.to_string()))?;
    Ok(JointPreset {
        name: "custom",
        bounds: joint::UncertaintyBounds::zero(m),
        model,
        u_max_v: c.u_max_v,
        output_unit: "1",
    })
}
