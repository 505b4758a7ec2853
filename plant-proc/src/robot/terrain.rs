//! The ground the robot stands on. Only flat ground and a uniform slope so far; heightfield
//! roughness, friction patches and step obstacles are not implemented yet.

use serde::Deserialize;

use super::params::{RobotError, check};

/// Shape of the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TerrainKind {
    /// Horizontal plane at y = 0.
    #[default]
    Flat,
    /// Plane through the origin tilted about z by `slope_deg` (rising towards +x).
    Slope,
}

/// `[plant.robot.terrain]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainParams {
    pub kind: TerrainKind,
    /// Slope angle (deg) for `kind = "slope"`, in [−30, 30]. Default 0.
    pub slope_deg: f64,
    /// Half extent of the ground box in x and z (m). Default 0.5 m.
    pub half_extent_m: f64,
}

impl Default for TerrainParams {
    fn default() -> Self {
        TerrainParams {
            kind: TerrainKind::Flat,
            slope_deg: 0.0,
            half_extent_m: 0.5,
        }
    }
}

impl TerrainParams {
    pub fn validate(&self) -> Result<(), RobotError> {
        check("terrain.slope_deg", self.slope_deg, -30.0, 30.0)?;
        check("terrain.half_extent_m", self.half_extent_m, 0.01, 100.0)
    }

    /// Tilt of the ground about +z (rad): 0 for flat ground.
    pub fn tilt_rad(&self) -> f64 {
        match self.kind {
            TerrainKind::Flat => 0.0,
            TerrainKind::Slope => self.slope_deg.to_radians(),
        }
    }
}
