//! The ground the robot stands on, `[plant.robot.terrain]`: flat, a uniform slope, or a seeded
//! rough heightfield, with optional friction patches and step obstacles on top.
//!
//! - this module: the immutable parameters and their validation;
//! - [`rough`]: the seeded height field (a sum of sinusoids, see there);
//! - [`ground`]: the colliders built from the parameters, and [`ground::FrictionMap`], the
//!   contact hook that gives every contact with the ground the friction of the place it is at.
//!
//! Patches and steps are given in the ground's frame (x forward, z sideways, y up), which on a
//! slope is tilted with the ground.

pub mod ground;
pub mod rough;

use serde::Deserialize;

use super::error::{RobotError, check};
use crate::config::keys::{PATCH, STEP, TERRAIN};

pub use ground::{FrictionMap, Ground};
pub use rough::RoughField;

/// Most patches or steps a scenario may have: each contact scans the patches every step.
pub const MAX_FEATURES: usize = 64;

/// Shape of the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TerrainKind {
    /// Horizontal plane at y = 0.
    #[default]
    Flat,
    /// Plane through the origin tilted about z by `slope_deg` (rising towards +x).
    Slope,
    /// A seeded random height field about y = 0 over the square |x|, |z| ≤
    /// `roughness_half_extent_m`, flat ground beyond it.
    Rough,
}

impl TerrainKind {
    /// The name a scenario spells it with.
    pub fn name(self) -> &'static str {
        match self {
            TerrainKind::Flat => "flat",
            TerrainKind::Slope => "slope",
            TerrainKind::Rough => "rough",
        }
    }
}

/// `[[plant.robot.terrain.patches]]`: a rectangle of the ground with its own friction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPatch {
    pub x0_m: f64,
    pub z0_m: f64,
    pub x1_m: f64,
    pub z1_m: f64,
    /// The effective Coulomb friction of every contact inside the rectangle, in [0, 10].
    pub friction: f64,
}

impl FrictionPatch {
    /// Whether the ground-frame point (x, z) is inside (edges included).
    pub fn contains(&self, x: f64, z: f64) -> bool {
        (self.x0_m..=self.x1_m).contains(&x) && (self.z0_m..=self.z1_m).contains(&z)
    }

    /// Checks the rectangle lies on a ground of half extent `e` and the friction's range;
    /// `name` is the dotted key of this patch, e.g. `terrain.patches[0]`.
    pub fn validate(&self, name: &str, e: f64) -> Result<(), RobotError> {
        check_rect(PATCH, name, [self.x0_m, self.z0_m, self.x1_m, self.z1_m], e)?;
        check(
            PATCH,
            &format!("{name}."),
            "friction",
            self.friction,
            &|_| f64::NAN,
        )
    }
}

/// `[[plant.robot.terrain.steps]]`: a box standing on the ground, `height_m` above y = 0,
/// spanning x0..x1 and, unless narrowed by `z0_m`/`z1_m`, the whole ground's width (a step
/// across the path). Its top and sides have the ground's friction (and the patches').
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepObstacle {
    pub x0_m: f64,
    pub x1_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z0_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z1_m: Option<f64>,
    /// Height of the top above y = 0 (m), in [1 µm, 10 mm].
    pub height_m: f64,
}

impl StepObstacle {
    /// [x0, z0, x1, z1] with the default width filled in for a ground of half extent `e`.
    pub fn rect(&self, e: f64) -> [f64; 4] {
        [
            self.x0_m,
            self.z0_m.unwrap_or(-e),
            self.x1_m,
            self.z1_m.unwrap_or(e),
        ]
    }

    pub fn validate(&self, name: &str, e: f64) -> Result<(), RobotError> {
        check_rect(STEP, name, self.rect(e), e)?;
        check(
            STEP,
            &format!("{name}."),
            "height_m",
            self.height_m,
            &|_| f64::NAN,
        )
    }
}

/// x0 and z0 in [−e, e], x1 and z1 at least [`crate::config::keys::MIN_SIDE_M`] above them
/// and at most e: the rows of `table` ([`PATCH`] or [`STEP`]) with the ground's half extent
/// `e`.
fn check_rect(
    table: &[models::keys::KeyDef],
    name: &str,
    [x0, z0, x1, z1]: [f64; 4],
    e: f64,
) -> Result<(), RobotError> {
    let at = |k: &str| match k {
        "half_extent_m" => e,
        "x0_m" => x0,
        "z0_m" => z0,
        _ => f64::NAN,
    };
    let name = format!("{name}.");
    for (key, v) in [("x0_m", x0), ("z0_m", z0), ("x1_m", x1), ("z1_m", z1)] {
        check(table, &name, key, v, &at)?;
    }
    Ok(())
}

/// `[plant.robot.terrain]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainParams {
    pub kind: TerrainKind,
    /// Slope angle (deg) for `kind = "slope"`, in [−30, 30]. Default 0.
    pub slope_deg: f64,
    /// Half extent of the ground in x and z (m). Default 0.5 m.
    pub half_extent_m: f64,
    /// `kind = "rough"`: RMS height of the field (m), in [0, 1 mm]; peaks reach about 3.5×.
    /// Default 0.05 mm.
    pub roughness_amplitude_m: f64,
    /// `kind = "rough"`: typical wavelength of the field (m), in [4 cells, 0.1 m]; its
    /// components' wavelengths spread over [λ/√2, λ·√2]. Default 3 mm.
    pub roughness_wavelength_m: f64,
    /// `kind = "rough"`: grid spacing of the height field (m). Default 0.2 mm: with the
    /// default wavelength the flat facets deviate from the smooth field by ~2 µm, far below
    /// the 0.1 mm foot radius. At most 2000 cells per side.
    pub roughness_cell_m: f64,
    /// `kind = "rough"`: half side of the rough square around the origin (m), at most
    /// `half_extent_m`. The field fades to y = 0 over its outer wavelength, meeting the flat
    /// ground beyond. Default 0.1 m.
    pub roughness_half_extent_m: f64,
    /// Friction patches; where they overlap the later one wins.
    pub patches: Vec<FrictionPatch>,
    /// Step obstacles.
    pub steps: Vec<StepObstacle>,
}

impl Default for TerrainParams {
    fn default() -> Self {
        TerrainParams {
            kind: TerrainKind::Flat,
            slope_deg: 0.0,
            half_extent_m: 0.5,
            roughness_amplitude_m: 0.05e-3,
            roughness_wavelength_m: 3e-3,
            roughness_cell_m: 0.2e-3,
            roughness_half_extent_m: 0.1,
            patches: Vec::new(),
            steps: Vec::new(),
        }
    }
}

impl TerrainParams {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), RobotError> {
        let e = self.half_extent_m;
        let at = |k: &str| match k {
            "half_extent_m" => e,
            "roughness_cell_m" => self.roughness_cell_m,
            "roughness_half_extent_m" => self.roughness_half_extent_m,
            _ => f64::NAN,
        };
        // In this order so that a bound is checked before what it bounds.
        for (key, v) in [
            ("slope_deg", self.slope_deg),
            ("half_extent_m", e),
            ("roughness_amplitude_m", self.roughness_amplitude_m),
            ("roughness_half_extent_m", self.roughness_half_extent_m),
            ("roughness_cell_m", self.roughness_cell_m),
            ("roughness_wavelength_m", self.roughness_wavelength_m),
        ] {
            check(TERRAIN, "terrain.", key, v, &at)?;
        }
        for (what, n) in [("patches", self.patches.len()), ("steps", self.steps.len())] {
            if n > MAX_FEATURES {
                return Err(RobotError::TooMany {
                    field: format!("terrain.{what}"),
                    count: n,
                    max: MAX_FEATURES,
                });
            }
        }
        for (i, p) in self.patches.iter().enumerate() {
            p.validate(&format!("terrain.patches[{i}]"), e)?;
        }
        for (i, s) in self.steps.iter().enumerate() {
            s.validate(&format!("terrain.steps[{i}]"), e)?;
        }
        self.check_kind_fields()
    }

    /// A field another kind uses, changed from its default, is refused rather than silently
    /// ignored (`slope_deg = 5` on flat ground is a mistake, not a no-op).
    fn check_kind_fields(&self) -> Result<(), RobotError> {
        let d = TerrainParams::default();
        let foreign = |field: &str, value: f64, default: f64, kind: &str| RobotError::OutOfRange {
            field: format!("terrain.{field}"),
            value,
            range: format!(
                "only its default {default} with kind = \"{}\" (it applies to kind = \"{kind}\")",
                self.kind.name()
            ),
        };
        if self.kind != TerrainKind::Slope && self.slope_deg != d.slope_deg {
            return Err(foreign("slope_deg", self.slope_deg, d.slope_deg, "slope"));
        }
        if self.kind != TerrainKind::Rough {
            for (field, value, default) in [
                (
                    "roughness_amplitude_m",
                    self.roughness_amplitude_m,
                    d.roughness_amplitude_m,
                ),
                (
                    "roughness_wavelength_m",
                    self.roughness_wavelength_m,
                    d.roughness_wavelength_m,
                ),
                (
                    "roughness_cell_m",
                    self.roughness_cell_m,
                    d.roughness_cell_m,
                ),
                (
                    "roughness_half_extent_m",
                    self.roughness_half_extent_m,
                    d.roughness_half_extent_m,
                ),
            ] {
                if value != default {
                    return Err(foreign(field, value, default, "rough"));
                }
            }
        }
        Ok(())
    }

    /// Tilt of the ground about +z (rad): 0 unless `kind = "slope"`.
    pub fn tilt_rad(&self) -> f64 {
        match self.kind {
            TerrainKind::Slope => self.slope_deg.to_radians(),
            TerrainKind::Flat | TerrainKind::Rough => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(t: TerrainParams) -> String {
        t.validate().unwrap_err().to_string()
    }

    #[test]
    fn defaults_are_valid() {
        TerrainParams::default().validate().unwrap();
        let rough = TerrainParams {
            kind: TerrainKind::Rough,
            ..TerrainParams::default()
        };
        rough.validate().unwrap();
    }

    #[test]
    fn fields_of_another_kind_are_refused() {
        let e = err(TerrainParams {
            slope_deg: 5.0,
            ..TerrainParams::default()
        });
        assert!(
            e.contains("terrain.slope_deg") && e.contains("kind = \"slope\""),
            "{e}"
        );
        let e = err(TerrainParams {
            kind: TerrainKind::Slope,
            roughness_amplitude_m: 0.1e-3,
            ..TerrainParams::default()
        });
        assert!(
            e.contains("terrain.roughness_amplitude_m") && e.contains("rough"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_field_and_refuse_nan() {
        let e = err(TerrainParams {
            roughness_amplitude_m: f64::NAN,
            ..TerrainParams::default()
        });
        assert!(
            e.contains("plant.robot.terrain.roughness_amplitude_m: is NaN"),
            "{e}"
        );
        let e = err(TerrainParams {
            roughness_wavelength_m: 0.1e-3,
            ..TerrainParams::default()
        });
        assert!(
            e.contains("terrain.roughness_wavelength_m") && e.contains("[0.0008, 0.1] m"),
            "{e}"
        );
        let e = err(TerrainParams {
            roughness_cell_m: 1e-5,
            ..TerrainParams::default()
        });
        assert!(e.contains("terrain.roughness_cell_m"), "{e}");
        let e = err(TerrainParams {
            roughness_half_extent_m: 1.0,
            ..TerrainParams::default()
        });
        assert!(
            e.contains("terrain.roughness_half_extent_m") && e.contains("0.5]"),
            "{e}"
        );
        let patch = FrictionPatch {
            x0_m: 0.0,
            z0_m: -1e-3,
            x1_m: 1e-3,
            z1_m: 1e-3,
            friction: 0.3,
        };
        let bad = |p: FrictionPatch| {
            err(TerrainParams {
                patches: vec![patch, p],
                ..TerrainParams::default()
            })
        };
        let e = bad(FrictionPatch {
            friction: -0.1,
            ..patch
        });
        assert!(e.contains("terrain.patches[1].friction: is -0.1"), "{e}");
        let e = bad(FrictionPatch {
            x1_m: -1.0,
            ..patch
        });
        assert!(e.contains("terrain.patches[1].x1_m"), "{e}");
        let e = bad(FrictionPatch {
            z0_m: f64::NAN,
            ..patch
        });
        assert!(e.contains("terrain.patches[1].z0_m: is NaN"), "{e}");
        let step = StepObstacle {
            x0_m: 0.01,
            x1_m: 0.02,
            z0_m: None,
            z1_m: None,
            height_m: 0.0,
        };
        let e = err(TerrainParams {
            steps: vec![step],
            ..TerrainParams::default()
        });
        assert!(e.contains("terrain.steps[0].height_m: is 0"), "{e}");
        let e = err(TerrainParams {
            steps: vec![step; MAX_FEATURES + 1],
            ..TerrainParams::default()
        });
        assert!(e.contains("terrain.steps") && e.contains("65"), "{e}");
    }

    #[test]
    fn scenario_keys_parse() {
        let t: TerrainParams = toml_like(
            r#"{"kind": "rough", "roughness_amplitude_m": 7e-5,
                "patches": [{"x0_m": 0.0, "z0_m": -0.01, "x1_m": 0.01, "z1_m": 0.01, "friction": 0.2}],
                "steps": [{"x0_m": 0.02, "x1_m": 0.03, "height_m": 2e-4}]}"#,
        );
        assert_eq!(t.kind, TerrainKind::Rough);
        assert_eq!(t.patches[0].friction, 0.2);
        assert_eq!(t.steps[0].rect(0.5), [0.02, -0.5, 0.03, 0.5]);
        t.validate().unwrap();
    }

    fn toml_like(json: &str) -> TerrainParams {
        serde_json::from_str(json).unwrap()
    }
}
