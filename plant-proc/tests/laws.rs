//! The physics law suite (issue 24) at the default robot settings: Newton, Coulomb, rest and
//! the joint model, each against an absolute tolerance written here (not derived from the
//! step, so a later change of step cannot loosen a test by itself). `piezogait bench laws`
//! prints the same checks with their errors.

use models::joint::preset;
use plant_proc::robot::RobotParams;
use plant_proc::robot::laws::{self, LawCheck};

fn mems() -> models::joint::JointPreset {
    preset("mems-leg").unwrap()
}

fn assert_within(c: &LawCheck, tolerance: f64) {
    println!(
        "{}: {:.3e} {} (tolerance {tolerance:.1e})",
        c.law, c.error, c.unit
    );
    assert!(
        c.error <= tolerance,
        "{}: {:e} {} exceeds {tolerance:e}",
        c.law,
        c.error,
        c.unit
    );
}

/// Free fall from 20 mm for 60 ms: v = g·t to 1e-9 relative; the drop within g·t·h/2 + 1e-9 m
/// of ½·g·t² (semi-implicit Euler's bias; h = 20 µs at the default 40 µs / 2 substeps:
/// 9.81 · 0.06 · 2e-5 / 2 = 5.886e-6 m). Before issue 24 the body reached rapier's silent
/// 0.4 m/s cap at 40.8 ms and fell at constant speed.
#[test]
fn free_fall_follows_newton() {
    let [v, x] = laws::free_fall(&RobotParams::default(), &mems()).unwrap();
    assert_within(&v, 1e-9);
    assert_within(&x, 5.886e-6 + 1e-9);
}

/// Pushes in free space of 1e-7 … 1e-3 N·s, at and off the centre of mass: the linear
/// momentum equals the impulse to 1e-6 relative (a 1e-3 N·s push moved the 46 mg robot at
/// 0.22 m/s instead of 21.6 m/s under the old cap); the angular momentum about the centre of
/// mass equals the impulse's moment to 1e-6 relative up to 1e-6 N·s. Above that rapier's
/// soft joints, hit by the body's sudden speed, pass impulses at anchors that have parted and
/// lose angular momentum (4e-6 relative at 1e-5 N·s off-centre, 1.6e-2 at 1e-3: the robot
/// then spins at ~1000 rad/s): `piezogait bench laws` prints them.
#[test]
fn pushes_in_free_space_conserve_momentum() {
    for j in [1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
        for off in [false, true] {
            let [p, l] =
                laws::push_in_free_space(&RobotParams::default(), &mems(), j, off).unwrap();
            assert_within(&p, 1e-6);
            if j <= 1e-6 {
                assert_within(&l, 1e-6);
            }
        }
    }
}

/// A push down into the ground at the largest speed a scenario may ask for (2.5 m/s for the
/// default robot) and at ten times it: no foot passes through the ground (penetration below
/// the 0.1 mm radius; with rapier's 20 µm prediction distance at mm scale a foot sank
/// 0.19 mm).
#[test]
fn a_push_into_the_ground_does_not_tunnel() {
    for times in [1.0, 10.0] {
        let c = laws::push_into_ground(&RobotParams::default(), &mems(), times).unwrap();
        assert_within(&c, 1e-4);
    }
}

/// Sliding down slopes steeper than tan⁻¹ μ: the centre of mass accelerates at
/// g·(sin θ − μ·cos θ) within 0.5 % (measured 8.9e-4 at 20°, μ 0.3; at 30°, μ 0.5, where
/// the acceleration is only 0.66 m/s², 6.7e-3: the splayed legs' friction is not all along
/// the slope, see `bench laws`).
#[test]
fn sliding_follows_coulomb() {
    let c = laws::coulomb_slide(&RobotParams::default(), &mems(), 20.0, 0.3).unwrap();
    assert_within(&c, 5e-3);
}

/// At rest on flat ground: after 50 ms of settling no 0.1 s window's mean body speed
/// reaches 1e-4 m/s (Drake's default stiction tolerance) and the normal forces sum to the
/// weight within 1e-3. (Foot slip and creep are ~1 µm per second here, at the acceptance's
/// limit, and far above it on slopes: issue 24's item 2 is open; `bench laws` prints them.)
#[test]
fn a_robot_at_rest_on_flat_ground_stays_at_rest() {
    let [_, window, _, normal] =
        laws::rest_checks(&RobotParams::default(), &mems(), 0.0, 0.8).unwrap();
    assert_within(&window, 1e-4);
    assert_within(&normal, 1e-3);
}

/// A leg's free oscillation after a 0.2 ms pulse follows (3.58) within 1e-5 rad.
#[test]
fn a_free_leg_oscillates_as_its_joint_model() {
    let c = laws::free_oscillation(&RobotParams::default(), &mems()).unwrap();
    assert_within(&c, 1e-5);
}

/// The settings before issue 24 (rapier's speed cap, 0.4 m/s at mm scale, and its 20 µm
/// prediction distance) break the laws above: what these tests guard against. (Under the
/// cap a push cannot reach the speed that sank a foot; that took the cap off with the old
/// prediction distance.)
#[test]
fn the_old_speed_cap_breaks_free_fall_and_pushes() {
    let old = RobotParams {
        speed_cap: true,
        ..RobotParams::default()
    };
    let [v, _] = laws::free_fall(&old, &mems()).unwrap();
    assert!(v.error > 0.3, "{}: {}", v.law, v.error);
    let [p, _] = laws::push_in_free_space(&old, &mems(), 1e-3, false).unwrap();
    assert!(p.error > 0.9, "{}: {}", p.law, p.error);
}
