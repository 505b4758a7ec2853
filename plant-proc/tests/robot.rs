//! The rapier robot body as a lockstep physics backend (issue 6): joint fidelity against the
//! reference joint model, standing still and bitwise determinism (cost per step: `piezogait
//! bench robot`).

use ipc_types::JointProgram;
use models::joint::preset;
use plant_proc::bank::PlantBody;
use plant_proc::drive::{DriveEvent, JointDrive};
use plant_proc::robot::fidelity::{self, FidelityCase};
use plant_proc::robot::{
    BodyPose, CouplingKind, GaitKind, LIFT, RobotBody, RobotParams, SWING, phase_offsets,
};

fn robot(params: &RobotParams) -> RobotBody {
    RobotBody::new(params, &preset("mems-leg").unwrap(), 7).unwrap()
}

fn drives(body: &RobotBody) -> Vec<JointDrive> {
    (0..body.legs() * body.joints_per_leg())
        .map(|i| JointDrive::new(body.u_max_v(i / 2, i % 2)))
        .collect()
}

/// Advances over consecutive windows, calling `sample` at each window's end.
fn run_windows(
    body: &mut RobotBody,
    drives: &mut [JointDrive],
    ends_ns: &[u64],
    mut sample: impl FnMut(&RobotBody),
) -> Vec<(usize, DriveEvent)> {
    let horizon = vec![u64::MAX; body.legs()];
    let mut events = Vec::new();
    for &to in ends_ns {
        let from = body.time_ns();
        body.advance(from, to, drives, &horizon, &mut |i, e| events.push((i, e)));
        sample(body);
    }
    events
}

/// One joint driven alone (body pinned, gravity off: (3.58) has no load) through the 2 ms
/// on-off sequence with instants inside physics steps, sampled at uneven window ends
/// ([`fidelity::measure`]), at the default step, with the exact coupling.
#[test]
fn one_joint_follows_the_joint_model() {
    let params = RobotParams::default();
    // 0.89 ms and 1.27 ms fall mid-step at the default step.
    let dt = params.dt_ns as f64 * 1e-9;
    assert!(
        fidelity::INSTANTS
            .iter()
            .any(|t| (t / dt - (t / dt).round()).abs() > 0.1)
    );
    let p = preset("mems-leg").unwrap();
    for case in [
        FidelityCase::Lift,
        FidelityCase::SwingLiftHeld,
        FidelityCase::SwingLiftFree,
    ] {
        let f = fidelity::measure(&params, &p, case).unwrap();
        println!(
            "{case:?}: max |θ − θ_ref| = {:.3e} rad over {} samples (peak {:.3} rad), \
             undriven joints within {:.3e} rad",
            f.max_error_rad, f.samples, f.peak_rad, f.others_rad
        );
        assert!(f.peak_rad > 0.25 && f.samples > 20);
        // Swinging the 45°-tilted leg about the vertical at ~500 rad/s flings it outward: the
        // free lift joint rises by ~0.01 rad (a real centrifugal effect the one-axis model
        // (3.58) lacks), which changes the swing inertia by ~2 %. With the lift held, the
        // swing joint meets the same bound as the lift.
        let bound = if case == FidelityCase::SwingLiftFree {
            1e-3
        } else {
            1e-5
        };
        assert!(
            f.max_error_rad < bound,
            "{case:?}: max error {:e} rad",
            f.max_error_rad
        );
    }
}

/// The coupling before issue 12 stays selectable, and is what the exact one improves on:
/// at the default step it errs by far more than 1e-5.
#[test]
fn averaged_coupling_is_selectable_and_coarser() {
    let p = preset("mems-leg").unwrap();
    let exact = RobotParams::default();
    let averaged = RobotParams {
        coupling: CouplingKind::Averaged,
        ..RobotParams::default()
    };
    let err = |params: &RobotParams| {
        fidelity::measure(params, &p, FidelityCase::Lift)
            .unwrap()
            .max_error_rad
    };
    let (e, a) = (err(&exact), err(&averaged));
    println!("lift at the default step: exact {e:.2e} rad, averaged {a:.2e} rad");
    assert!(a > 1e-4 && a > 50.0 * e, "exact {e:e}, averaged {a:e}");
}

fn height(b: &RobotBody) -> f64 {
    b.body_pose().position[1]
}

/// The hexapod, all joints off, stands for 1 s. The first 0.2 s (landing from the spawn pose
/// and the leg sag under the body's weight ringing down) are excluded.
#[test]
fn hexapod_stands_still() {
    let mut body = robot(&RobotParams::default());
    let mut d = drives(&body);
    let ends: Vec<u64> = (1..=1000).map(|k| k * 1_000_000).collect();
    let mut h = Vec::new();
    run_windows(&mut body, &mut d, &ends, |b| h.push(height(b)));
    let settled = &h[200..];
    let (lo, hi) = settled
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &y| (lo.min(y), hi.max(y)));
    let pose = body.body_pose();
    println!(
        "stand: spawn height {:.4} mm, final {:.4} mm, drift over [0.2, 1] s {:.3} µm, \
         final |v| {:.2e} m/s, lift sag {:.3e} rad",
        RobotParams::default().leg_length_m * 45f64.to_radians().sin() * 1e3 + 0.1,
        pose.position[1] * 1e3,
        (hi - lo) * 1e6,
        pose.velocity.iter().map(|v| v * v).sum::<f64>().sqrt(),
        body.output(0, LIFT),
    );
    assert!(hi - lo < 2e-6, "height drift {} µm", (hi - lo) * 1e6);
}

/// A short tripod stepping run: on for one-sixth of a 5 ms period, off, on again.
fn tripod_run(legs: usize, duration_ns: u64) -> (Vec<BodyPose>, RobotBody) {
    let params = RobotParams {
        legs,
        ..RobotParams::default()
    };
    let mut body = robot(&params);
    let mut d = drives(&body);
    let offsets = phase_offsets(GaitKind::Tripod, legs);
    let period = 5e-3;
    let mut poses = Vec::new();
    let horizon = vec![u64::MAX; legs];
    let mut t = 0;
    while t < duration_ns {
        let to = t + 5_000_000;
        for (i, drive) in d.iter_mut().enumerate() {
            let phase = offsets[i / 2] * period + if i % 2 == SWING { period / 4.0 } else { 0.0 };
            let s = period / 6.0;
            let program =
                JointProgram::on_off(false, &[phase, phase + s, phase + 2.0 * s, phase + 3.0 * s]);
            drive.apply(t, &program.unwrap()).unwrap();
        }
        body.advance(t, to, &mut d, &horizon, &mut |_, _| {});
        poses.push(body.body_pose());
        t = to;
    }
    (poses, body)
}

#[test]
fn identical_runs_are_bit_identical() {
    let (a, _) = tripod_run(6, 100_000_000);
    let (b, _) = tripod_run(6, 100_000_000);
    let bits = |p: &BodyPose| {
        let mut v: Vec<u64> = p.position.iter().map(|x| x.to_bits()).collect();
        v.extend(p.quaternion.iter().map(|x| x.to_bits()));
        v.extend(p.velocity.iter().map(|x| x.to_bits()));
        v
    };
    assert_eq!(a.len(), b.len());
    for (pa, pb) in a.iter().zip(&b) {
        assert_eq!(bits(pa), bits(pb));
    }
    let last = a.last().unwrap();
    println!(
        "tripod 0.1 s: body at x {:.3} mm, y {:.3} mm, z {:.3} mm",
        last.position[0] * 1e3,
        last.position[1] * 1e3,
        last.position[2] * 1e3
    );
}
