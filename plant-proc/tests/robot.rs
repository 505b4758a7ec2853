//! The rapier robot body as a lockstep physics backend (issue 6): joint fidelity against the
//! reference joint model, standing still and bitwise determinism (cost per step: `piezogait
//! bench robot`).

use ipc_types::JointProgram;
use models::joint::{TruePlant, preset, simulate_on_off};
use plant_proc::bank::PlantBody;
use plant_proc::drive::{DriveEvent, JointDrive};
use plant_proc::robot::{BodyPose, GaitKind, LIFT, RobotBody, RobotParams, SWING, phase_offsets};

const INSTANTS: [f64; 3] = [0.5e-3, 0.89e-3, 1.27e-3];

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

/// Uneven window ends up to `end_ns`, cycling through sizes that are not multiples of dt.
fn uneven_ends(end_ns: u64) -> Vec<u64> {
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

/// Gravity is off here: the reference model (3.58) has no load, and with gravity the leg sags
/// by a real ~4.7e-3 rad. The body is pinned with the feet 1 mm above the ground.
#[test]
fn one_joint_follows_the_joint_model() {
    // 0.89 ms and 1.27 ms fall mid-step at dt 20 µs.
    for t in INSTANTS {
        let steps = t / 20e-6;
        assert!(t == 0.5e-3 || (steps - steps.round()).abs() > 0.1);
    }
    let params = RobotParams {
        gravity_m_s2: 0.0,
        spawn_clearance_m: 1e-3,
        ..RobotParams::default()
    };
    let p = preset("mems-leg").unwrap();
    for (joint, hold_other) in [(LIFT, false), (SWING, false), (SWING, true)] {
        let mut body = robot(&params);
        body.set_body_fixed(true);
        if hold_other {
            body.lock_joint(2, 1 - joint);
        }
        let mut d = drives(&body);
        let driven = 2 * 2 + joint; // leg 2
        let program = JointProgram::on_off(false, &INSTANTS).unwrap();
        assert_eq!(d[driven].apply(0, &program).unwrap(), None);
        let ends = uneven_ends(2_000_000);
        let mut got = Vec::new();
        let mut others = 0.0_f64;
        let events = run_windows(&mut body, &mut d, &ends, |b| {
            got.push(b.output(2, joint));
            for i in (0..b.legs() * 2).filter(|&i| i != driven) {
                others = others.max(b.output(i / 2, i % 2).abs());
            }
        });
        assert_eq!(events.len(), 3);
        assert!(events.iter().all(|(i, _)| *i == driven));
        let times: Vec<f64> = ends.iter().map(|&t| t as f64 * 1e-9).collect();
        let want = simulate_on_off(&TruePlant::nominal(&p), false, &INSTANTS, &times);
        let err = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (g - w).abs())
            .fold(0.0, f64::max);
        let peak = want.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
        println!(
            "joint {joint} (other joint {}): max |θ − θ_ref| = {err:.3e} rad over {} samples \
             (peak {peak:.3} rad), undriven joints within {others:.3e} rad",
            if hold_other { "held" } else { "free" },
            got.len()
        );
        // Swinging the 45°-tilted leg about the vertical at ~500 rad/s flings it outward:
        // the free lift joint rises by ~0.01 rad (a real centrifugal effect the one-axis
        // model (3.58) lacks), which changes the swing inertia by ~2 %. With the lift held,
        // the swing joint meets the same bound as the lift.
        let bound = if joint == SWING && !hold_other {
            1e-3
        } else {
            1e-4
        };
        assert!(err < bound, "joint {joint}: max error {err:e} rad");
    }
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
