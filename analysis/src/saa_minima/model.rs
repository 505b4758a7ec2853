//! The model the local-minimum analysis runs on: nominal (3.1) plus the bounds (3.3)/(3.4).

use models::joint::{JointPreset, LinearModel, UncertaintyBounds};

use crate::AnalysisError;
use crate::bounds::BoundModel;

/// The nominal model (3.1) with all four bound matrices of (3.3)/(3.4): Appendix C needs the
/// Lipschitz bounds C′ for the sensitivities as well as the magnitude bounds C.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimaModel {
    /// Nominal (A, B, C); B per unit of normalised input.
    pub model: LinearModel,
    /// C_xb, C_u (3.4) and C′_xb, C′_u (3.3), in the model's state units.
    pub bounds: UncertaintyBounds,
}

impl MinimaModel {
    /// Checks that the bounds are M×M, finite and non-negative.
    pub fn new(model: LinearModel, bounds: UncertaintyBounds) -> Result<Self, AnalysisError> {
        BoundModel::new(model.clone(), bounds.c_xb.clone(), bounds.c_u.clone())?;
        BoundModel::new(
            model.clone(),
            bounds.c_xb_prime.clone(),
            bounds.c_u_prime.clone(),
        )
        .map_err(|e| match e {
            AnalysisError::Bounds { reason, what } => AnalysisError::Bounds {
                what: if what == "C_xb" { "C_xb'" } else { "C_u'" },
                reason,
            },
            other => other,
        })?;
        Ok(Self { model, bounds })
    }

    /// The preset's nominal model and bounds (`mems-leg`: (3.58) with Table 3.2).
    pub fn from_preset(preset: &JointPreset) -> Self {
        Self {
            model: preset.model.clone(),
            bounds: preset.bounds.clone(),
        }
    }

    /// The same model with all four bound matrices multiplied by `factor` (≥ 0, finite).
    pub fn scaled(&self, factor: f64) -> Result<Self, AnalysisError> {
        if !(factor >= 0.0 && factor.is_finite()) {
            return Err(AnalysisError::OutOfRange {
                name: "factor",
                value: factor,
                allowed: "finite and >= 0",
            });
        }
        let b = &self.bounds;
        Ok(Self {
            model: self.model.clone(),
            bounds: UncertaintyBounds {
                c_xb: &b.c_xb * factor,
                c_u: &b.c_u * factor,
                c_xb_prime: &b.c_xb_prime * factor,
                c_u_prime: &b.c_u_prime * factor,
            },
        })
    }
}
