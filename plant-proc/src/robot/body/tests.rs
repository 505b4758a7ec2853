//! The derived motor substep map (`coupling::exact::motor_substep`) against rapier itself.

use models::joint::preset;

use super::*;
use crate::robot::coupling::exact::{SolverPasses, motor_substep};

/// A pinned robot without gravity.
fn rig(dt_ns: u64, substeps: usize) -> RobotBody {
    let params = RobotParams {
        gravity_m_s2: 0.0,
        spawn_clearance_m: 1e-3,
        dt_ns,
        solver_substeps: substeps,
        ..RobotParams::default()
    };
    let mut body = RobotBody::new(&params, &preset("mems-leg").unwrap(), 7).unwrap();
    body.set_body_fixed(true);
    body
}

/// Leg 2's lift under a fixed motor (negative damping, as the exact coupling sets it) follows
/// the derived map step after step. Small angles: the map is linear, rapier's kinematics are
/// not (see `CouplingState::exact_step`). Leaving out the stabilization pass in the map errs
/// 1.5e-3 relative here, taking the inertia about the pivot for the row's 3e-3.
#[test]
fn substep_map_matches_rapier() {
    for (dt_ns, m) in [(20_000, 1), (100_000, 2), (20_000, 4)] {
        let mut body = rig(dt_ns, m);
        let c = body.legs[2].couplings[LIFT].clone();
        let (kappa, delta, target) = (3.0e6, -10.0, 1.5e-3);
        let cmd = MotorCommand {
            target_rad: target,
            stiffness: kappa * c.inertia(),
            damping: delta * c.inertia(),
        };
        let h = dt_ns as f64 * 1e-9 / m as f64;
        let passes = SolverPasses {
            pgs: body.params.pgs_iterations,
            stabilization: body
                .world
                .integration_parameters
                .num_internal_stabilization_iterations,
        };
        let sub = motor_substep(h, kappa, delta, c.r_j_for_tests(), passes);
        let q = h * kappa * target / sub.d;
        let mut z = [0.0, 0.0];
        let mut worst: f64 = 0.0;
        for _ in 0..60 {
            set_motor(&mut body.world, body.legs[2].joint, LIFT, cmd, false);
            body.world.integration_parameters.dt = dt_ns as f64 * 1e-9;
            body.world.step();
            for _ in 0..m {
                z = [
                    sub.m[0][0] * z[0] + sub.m[0][1] * z[1] + sub.g[0] * q,
                    sub.m[1][0] * z[0] + sub.m[1][1] * z[1] + sub.g[1] * q,
                ];
            }
            let got = joint_state(&body.world, body.legs[2].joint, LIFT);
            worst = worst.max((got.0 / z[0] - 1.0).abs());
        }
        println!("dt {dt_ns} ns, {m} substeps: max relative θ difference {worst:.2e}");
        assert!(worst < 5e-4, "dt {dt_ns} m {m}: {worst:e}");
    }
}
