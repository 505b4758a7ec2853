//! Joint fidelity: how closely one robot joint, driven alone with the body pinned, follows the
//! joint model (3.58) over the 2 ms on-off sequence [0.5, 0.89, 1.27] ms (instants inside
//! physics steps), sampled at the ends of uneven rendezvous windows. The acceptance test
//! (`plant-proc/tests/robot.rs`) and `piezogait bench robot` both measure it here.

use ipc_types::JointProgram;
use models::joint::{JointPreset, TruePlant, simulate_on_off};

use crate::bank::PlantBody;
use crate::drive::JointDrive;

use super::{LIFT, RobotBody, RobotError, RobotParams, SWING};

/// The on-off instants (s) of the sequence, starting off.
pub const INSTANTS: [f64; 3] = [0.5e-3, 0.89e-3, 1.27e-3];
/// Its length (ns).
pub const DURATION_NS: u64 = 2_000_000;
/// The leg driven (a middle leg).
const LEG: usize = 2;

/// Which joint is driven and whether the leg's other joint is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FidelityCase {
    /// The lift joint, the swing free (under its motor at rest).
    Lift,
    /// The swing joint with the lift held: the one-axis motion (3.58) describes.
    SwingLiftHeld,
    /// The swing joint with the lift free: swinging the tilted leg flings it outward, a real
    /// coupling (3.58) lacks.
    SwingLiftFree,
}

/// What one fidelity run measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fidelity {
    /// max |θ − θ_model| over the window ends (rad).
    pub max_error_rad: f64,
    /// Largest |θ_model| (rad).
    pub peak_rad: f64,
    /// Largest |θ| of every joint not driven (rad).
    pub others_rad: f64,
    /// Window ends sampled.
    pub samples: usize,
}

/// Uneven window ends up to `end_ns`, cycling through sizes that are not multiples of any
/// usual step, so steps of many lengths occur.
pub fn uneven_ends(end_ns: u64) -> Vec<u64> {
    let sizes = [37_013, 81_500, 123_457, 59_999, 7_001];
    let mut ends = Vec::new();
    let mut t = 0;
    for k in 0.. {
        t += sizes[k % sizes.len()];
        if t >= end_ns {
            ends.push(end_ns);
            break;
        }
        ends.push(t);
    }
    ends
}

/// Drives one joint of `params`' robot (gravity off: (3.58) has no load; body pinned with the
/// feet 1 mm above the ground) through the sequence and compares it with the model.
pub fn measure(
    params: &RobotParams,
    preset: &JointPreset,
    case: FidelityCase,
) -> Result<Fidelity, RobotError> {
    let params = RobotParams {
        gravity_m_s2: 0.0,
        spawn_clearance_m: 1e-3,
        ..params.clone()
    };
    let mut body = RobotBody::new(&params, preset, 7)?;
    body.set_body_fixed(true);
    let joint = if case == FidelityCase::Lift {
        LIFT
    } else {
        SWING
    };
    if case == FidelityCase::SwingLiftHeld {
        body.lock_joint(LEG, LIFT);
    }
    let joints = body.legs() * body.joints_per_leg();
    let mut drives: Vec<JointDrive> = (0..joints)
        .map(|i| JointDrive::new(body.u_max_v(i / 2, i % 2)))
        .collect();
    let driven = LEG * 2 + joint;
    let program = JointProgram::on_off(false, &INSTANTS).expect("a valid schedule");
    drives[driven]
        .apply(0, &program)
        .expect("a program at t = 0 applies");
    let ends = uneven_ends(DURATION_NS);
    let horizon = vec![u64::MAX; body.legs()];
    let (mut got, mut others) = (Vec::with_capacity(ends.len()), 0.0_f64);
    for &to in &ends {
        let from = body.time_ns();
        body.advance(from, to, &mut drives, &horizon, &mut |_, _| {});
        got.push(body.output(LEG, joint));
        for i in (0..joints).filter(|&i| i != driven) {
            others = others.max(body.output(i / 2, i % 2).abs());
        }
    }
    let times: Vec<f64> = ends.iter().map(|&t| t as f64 * 1e-9).collect();
    let want = simulate_on_off(&TruePlant::nominal(preset), false, &INSTANTS, &times);
    let max_error_rad = got
        .iter()
        .zip(&want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max);
    Ok(Fidelity {
        max_error_rad,
        peak_rad: want.iter().fold(0.0_f64, |m, w| m.max(w.abs())),
        others_rad: others,
        samples: got.len(),
    })
}
