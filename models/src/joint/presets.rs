//! The dissertation's two joints as named presets.

use nalgebra::{DMatrix, DVector, RowDVector};

use super::{LinearModel, UncertaintyBounds};

/// A named joint: nominal model (3.1), uncertainty bounds (3.3)/(3.4), the 'on' voltage and the
/// unit of the output z = C x.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPreset {
    /// Preset name, one of [`PRESET_NAMES`] for the built-in ones.
    pub name: &'static str,
    /// Nominal model; B is per unit of normalised input u = V/u_max.
    pub model: LinearModel,
    /// Bounds C_xb, C_u (3.4) and C′_xb, C′_u (3.3), in the state units of `model` and per unit
    /// of normalised input for the C_u pair.
    pub bounds: UncertaintyBounds,
    /// The 'on' voltage u_max in volts (u = 1 applies this voltage).
    pub u_max_v: f64,
    /// Unit of the output z = C x ("1" for a normalised output, "rad" for an angle).
    pub output_unit: &'static str,
}

/// Names accepted by [`preset`].
pub const PRESET_NAMES: &[&str] = &["macro-testbed", "mems-leg"];

/// Looks up a built-in preset by name; `None` for an unknown name.
pub fn preset(name: &str) -> Option<JointPreset> {
    match name {
        "macro-testbed" => Some(macro_testbed()),
        "mems-leg" => Some(mems_leg()),
        _ => None,
    }
}

/// Companion-form second-order model `ẍ1 = −a1 x1 − a2 x2 + b u`, output x1.
fn second_order(a1: f64, a2: f64, b: f64) -> LinearModel {
    LinearModel::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -a1, -a2]),
        DVector::from_column_slice(&[0.0, b]),
        RowDVector::from_row_slice(&[1.0, 0.0]),
    )
    .expect("built-in preset is a valid stable model")
}

/// Bounds with the structure of (3.33)/(3.56): only the second row is uncertain, f_xb depends
/// on x1 (δ1) and x2 (δ2), f_u on x1 (δu).
fn row2_bounds(d1: f64, d2: f64, du: f64, d1p: f64, d2p: f64, dup: f64) -> UncertaintyBounds {
    let m = |x: f64, y: f64| DMatrix::from_row_slice(2, 2, &[0.0, 0.0, x, y]);
    UncertaintyBounds {
        c_xb: m(d1, d2),
        c_u: m(du, 0.0),
        c_xb_prime: m(d1p, d2p),
        c_u_prime: m(dup, 0.0),
    }
}

/// `macro-testbed`: the macro-scale experimental actuator, nominal model (3.31)
/// (a1 = 38590 s⁻², a2 = 12.1 s⁻¹, b = 32300 s⁻² per unit input) with bounds (3.33),
/// u_max = 15 V, output x1 in normalised units ("1"). Modes: fn ≈ 31.3 Hz, ζ ≈ 0.031,
/// static gain ≈ 0.837.
///
/// (3.32) writes the gain nonlinearity as f_u(2)(x_b(2)), but the bound C_u of (3.33) has its
/// entry in column 1; we follow the bound matrices, so f_u depends on x1 (as in (3.55)).
fn macro_testbed() -> JointPreset {
    JointPreset {
        name: "macro-testbed",
        model: second_order(38590.0, 12.1, 32300.0),
        bounds: row2_bounds(1839.0, 2.4, 223.0, 7718.0, 9.6, 446.0),
        u_max_v: 15.0,
        output_unit: "1",
    }
}

/// `mems-leg`: the MEMS multi-actuator leg joint, nominal model (3.58)
/// (a1 = 3.06e6 s⁻², a2 = 51 s⁻¹, b = 6.9e5 s⁻² per unit input) with the bounds of Table 3.2,
/// u_max = 20 V, output x1 in rad. Modes: fn ≈ 278 Hz, ζ ≈ 0.0146, static gain ≈ 0.2255 rad.
///
/// Units of the input. (3.58) is written for u ∈ {0, 1} with u_max folded into B, so
/// B = 6.9e5 s⁻² per unit input. Table 3.2 lists b = 6.9e6 s⁻²/V, which agrees with neither
/// reading (per volt it would be 6.9e5/20 = 3.45e4 s⁻²/V); we use (3.58). Table 3.2 gives the
/// f_u bounds per volt, δu = 1.4e3 and δ′u = 5.5e3 s⁻²/V/rad. Since f_u multiplies u like B
/// does, the bound per unit input is the per-volt bound times u_max = 20 V:
/// C_u(2,1) = 2.8e4 and C′_u(2,1) = 1.1e5 s⁻²/rad per unit input. The f_xb bounds are used as
/// given: δ1 = 6.1e4 s⁻²/rad, δ′1 = 2.5e5, δ2 = 10 s⁻¹, δ′2 = 40.
fn mems_leg() -> JointPreset {
    const U_MAX_V: f64 = 20.0;
    JointPreset {
        name: "mems-leg",
        model: second_order(3.06e6, 51.0, 6.9e5),
        bounds: row2_bounds(6.1e4, 10.0, 1.4e3 * U_MAX_V, 2.5e5, 40.0, 5.5e3 * U_MAX_V),
        u_max_v: U_MAX_V,
        output_unit: "rad",
    }
}
