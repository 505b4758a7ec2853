//! Terrain (issue 6 item 4): the effective foot–ground friction (a robot at rest on a slope
//! slides iff tan(angle) > μ), friction patches and the friction disturbance, step obstacles,
//! and rough ground.

use ipc_types::JointProgram;
use models::joint::preset;
use plant_proc::bank::PlantBody;
use plant_proc::disturbance::Disturbance;
use plant_proc::disturbance::kinds::friction::Friction;
use plant_proc::disturbance::kinds::terrain_patch::TerrainPatch;
use plant_proc::drive::JointDrive;
use plant_proc::robot::terrain::{FrictionPatch, Ground, StepObstacle};
use plant_proc::robot::{
    GaitKind, RobotBody, RobotParams, SWING, TerrainKind, TerrainParams, phase_offsets,
};

fn robot(params: &RobotParams, seed: u64) -> RobotBody {
    RobotBody::new(params, &preset("mems-leg").unwrap(), seed).unwrap()
}

fn drives(body: &RobotBody) -> Vec<JointDrive> {
    (0..body.legs() * body.joints_per_leg())
        .map(|i| JointDrive::new(body.u_max_v(i / 2, i % 2)))
        .collect()
}

/// Advances with every joint off to `to_ns`, in 1 ms windows.
fn rest_until(body: &mut RobotBody, d: &mut [JointDrive], to_ns: u64) {
    let horizon = vec![u64::MAX; body.legs()];
    while body.time_ns() < to_ns {
        let from = body.time_ns();
        body.advance(from, from + 1_000_000, d, &horizon, &mut |_, _| {});
    }
}

fn slope(deg: f64, mu: f64) -> RobotParams {
    RobotParams {
        friction: mu,
        terrain: TerrainParams {
            kind: TerrainKind::Slope,
            slope_deg: deg,
            ..TerrainParams::default()
        },
        ..RobotParams::default()
    }
}

/// How far (mm, along the ground's x, downhill negative) the resting robot moves over
/// [0.1, 0.3] s, after landing; `setup` runs at 0.1 s.
fn slide_mm(params: &RobotParams, setup: impl FnOnce(&mut RobotBody)) -> f64 {
    let mut body = robot(params, 1);
    let mut d = drives(&body);
    rest_until(&mut body, &mut d, 100_000_000);
    setup(&mut body);
    let tilt = params.terrain.tilt_rad();
    let along = |b: &RobotBody| {
        let p = b.body_pose().position;
        (p[0] * tilt.cos() + p[1] * tilt.sin()) * 1e3
    };
    let start = along(&body);
    rest_until(&mut body, &mut d, 300_000_000);
    along(&body) - start
}

const SLIDES_MM: f64 = 1.0;
/// Held feet still creep a few µm under the stance load (impulse-joint motors, see the notes).
const HOLDS_MM: f64 = 0.03;

/// The whole robot at rest, μ = 0.3 and 0.5 (tan⁻¹ 16.7° and 26.6°): holds 2° below, slides
/// 2° above. Its threshold is ~0.5–1° below tan⁻¹ μ (measured; a lone block's is sharp, see
/// below): the splayed legs push their feet sideways under the body's weight, which uses up
/// part of each foot's friction cone.
#[test]
fn the_ground_friction_is_the_effective_friction() {
    for (mu, lo, hi) in [(0.3, 14.7, 18.7), (0.5, 24.6, 28.6)] {
        let held = slide_mm(&slope(lo, mu), |_| {});
        let slid = slide_mm(&slope(hi, mu), |_| {});
        println!(
            "μ {mu}: {lo}° (tan {:.3}) moved {held:.4} mm, {hi}° (tan {:.3}) moved {slid:.3} mm in 0.2 s",
            lo.to_radians().tan(),
            hi.to_radians().tan()
        );
        assert!(held.abs() < HOLDS_MM, "μ {mu} at {lo}°: {held} mm");
        assert!(slid < -SLIDES_MM, "μ {mu} at {hi}°: {slid} mm");
    }
}

/// A friction disturbance sets the effective friction: 0.8 holds on 20°, 0.3 then slides.
#[test]
fn a_friction_disturbance_sets_the_effective_friction() {
    let p = slope(20.0, 0.8);
    assert!(slide_mm(&p, |_| {}).abs() < HOLDS_MM);
    let slid = slide_mm(&p, |b| {
        let d = Disturbance::Friction(Friction { value: 0.3 });
        b.disturb(&d).unwrap();
    });
    println!("friction 0.8 → 0.3 on 20°: moved {slid:.3} mm in 0.2 s");
    assert!(slid < -SLIDES_MM, "{slid} mm");
}

/// A patch acts where the feet are: a slippery patch under the robot makes it slide on 20°
/// (0.8 elsewhere); the same patch beside it does nothing; a grippy patch under a robot on
/// slippery ground holds it; a friction disturbance afterwards applies everywhere again.
#[test]
fn patch_friction_applies_where_the_feet_are() {
    let under = |mu| FrictionPatch {
        x0_m: -0.02,
        z0_m: -0.02,
        x1_m: 0.02,
        z1_m: 0.02,
        friction: mu,
    };
    let beside = FrictionPatch {
        z0_m: 0.03,
        z1_m: 0.05,
        ..under(0.1)
    };
    let with = |base, patches: Vec<FrictionPatch>| RobotParams {
        terrain: TerrainParams {
            patches,
            ..slope(20.0, base).terrain
        },
        ..slope(20.0, base)
    };
    let slid = slide_mm(&with(0.8, vec![under(0.2)]), |_| {});
    let aside = slide_mm(&with(0.8, vec![beside]), |_| {});
    let held = slide_mm(&with(0.2, vec![under(0.8)]), |_| {});
    // Appearing mid-run, as the disturbance does.
    let appeared = slide_mm(&with(0.8, vec![]), |b| {
        let d = Disturbance::TerrainPatch(TerrainPatch {
            value: 0.2,
            rect_m: [-0.02, -0.02, 0.02, 0.02],
        });
        b.disturb(&d).unwrap();
    });
    // A friction change overrides patches: 0.8 everywhere again.
    let overridden = slide_mm(&with(0.8, vec![]), |b| {
        b.add_friction_patch(under(0.2));
        b.set_friction(0.8);
    });
    println!(
        "20°, 0.8 with a 0.2 patch under: {slid:.3} mm; beside: {aside:.4} mm; \
         0.2 with a 0.8 patch under: {held:.4} mm; patch appearing: {appeared:.3} mm; \
         then friction 0.8: {overridden:.4} mm"
    );
    assert!(
        slid < -SLIDES_MM && appeared < -SLIDES_MM,
        "{slid} {appeared}"
    );
    for v in [aside, held, overridden] {
        assert!(v.abs() < HOLDS_MM, "{v} mm");
    }
}

/// The open-loop tripod of `hexapod-tripod-flat` (50 steps/s) for `duration_ns`; returns the
/// body's (x, y) in mm every 10 ms.
fn walk(params: &RobotParams, seed: u64, duration_ns: u64) -> Vec<(f64, f64)> {
    const LIFT: [f64; 6] = [0.0, 0.000599, 0.001197, 0.008503, 0.009101, 0.009700];
    const SWING_: [f64; 6] = [0.001497, 0.002096, 0.002695, 0.011497, 0.012096, 0.012695];
    let mut body = robot(params, seed);
    let mut d = drives(&body);
    let offsets = phase_offsets(GaitKind::Tripod, params.legs);
    let horizon = vec![u64::MAX; params.legs];
    let half = 10_000_000;
    let mut out = Vec::new();
    let mut t = 0;
    while t < duration_ns {
        // Each leg's step starts at its phase offset (0 or half a period) in every period.
        let slot = (t / half) % 2;
        for (i, drive) in d.iter_mut().enumerate() {
            if (offsets[i / 2] * 2.0).round() as u64 == slot {
                let toggles = if i % 2 == SWING { SWING_ } else { LIFT };
                let program = JointProgram::on_off(false, &toggles).unwrap();
                drive.apply(t, &program).unwrap();
            }
        }
        body.advance(t, t + half, &mut d, &horizon, &mut |_, _| {});
        let p = body.body_pose().position;
        out.push((p[0] * 1e3, p[1] * 1e3));
        t += half;
    }
    out
}

fn with_steps(steps: Vec<StepObstacle>) -> RobotParams {
    RobotParams {
        terrain: TerrainParams {
            steps,
            ..TerrainParams::default()
        },
        ..RobotParams::default()
    }
}

/// A 0.15 mm step across the path 5 mm ahead lifts the walking body by about its height; a
/// 2 mm wall there (above the body's underside) stops it.
#[test]
fn a_step_raises_the_body_or_blocks_it() {
    let step = |h| StepObstacle {
        x0_m: 5e-3,
        x1_m: 0.1,
        z0_m: None,
        z1_m: None,
        height_m: h,
    };
    let dur = 600_000_000;
    let flat = walk(&RobotParams::default(), 1, dur);
    let low = walk(&with_steps(vec![step(0.15e-3)]), 1, dur);
    let wall = walk(&with_steps(vec![step(2e-3)]), 1, dur);
    let (xf, yf) = *flat.last().unwrap();
    let (xl, yl) = *low.last().unwrap();
    let (xw, _) = *wall.last().unwrap();
    let max_x = wall.iter().fold(f64::MIN, |m, p| m.max(p.0));
    println!(
        "0.6 s tripod: flat x {xf:.2} mm y {yf:.4} mm; 0.15 mm step: x {xl:.2} mm y {yl:.4} mm \
         (+{:.4}); 2 mm wall at 5 mm: x {xw:.2} mm (max {max_x:.2})",
        yl - yf
    );
    assert!(xf > 15.0, "the flat walk moved only {xf} mm");
    assert!(xl > 12.0, "the low step stopped the robot at {xl} mm");
    assert!((yl - yf - 0.15).abs() < 0.05, "raised by {} mm", yl - yf);
    // The body's front (3 mm ahead of its centre) stays short of the wall.
    assert!(
        max_x < 5.0 - 3.0 + 0.05,
        "went through the wall: {max_x} mm"
    );
}

fn rough(amplitude_m: f64) -> RobotParams {
    RobotParams {
        terrain: TerrainParams {
            kind: TerrainKind::Rough,
            roughness_amplitude_m: amplitude_m,
            roughness_half_extent_m: 0.03,
            ..TerrainParams::default()
        },
        ..RobotParams::default()
    }
}

/// The same seed walks the same rough ground bit for bit, another seed other ground; the
/// robot spawns clear of the bumps and still walks.
#[test]
fn rough_ground_is_seeded_and_walkable() {
    let p = rough(0.07e-3);
    let dur = 200_000_000;
    let a = walk(&p, 1, dur);
    let b = walk(&p, 1, dur);
    let c = walk(&p, 2, dur);
    let bits = |v: &[(f64, f64)]| {
        v.iter()
            .map(|(x, y)| (x.to_bits(), y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
    let body = robot(&p, 1);
    let feet = body.foot_positions();
    for f in &feet {
        let ground = body.ground().height_at(f[0], f[2]);
        assert!(f[1] - 1e-4 >= ground - 1e-9, "foot {f:?} below {ground}");
    }
    let (x1, _) = *a.last().unwrap();
    let (x2, _) = *c.last().unwrap();
    println!("0.2 s on 0.07 mm rough ground: x {x1:.2} mm (seed 1), {x2:.2} mm (seed 2)");
    assert!(x1 > 3.0 && x2 > 3.0);
}

/// A 1 mm cube on `Ground` alone (no legs), friction 0 on its side as the robot's colliders:
/// how far it slides (mm) along the slope over 0.2 s after 0.05 s of settling.
fn block_slide_mm(deg: f64, mu: f64) -> f64 {
    use rapier3d_f64::math::{Pose, Rotation, Vector};
    use rapier3d_f64::prelude::*;
    let t = slope(deg, mu).terrain;
    let mut w = PhysicsWorld::new();
    w.integration_parameters.dt = 20e-6;
    w.integration_parameters.length_unit = 1e-3;
    w.integration_parameters.contact_softness.natural_frequency = 3000.0;
    w.integration_parameters
        .static_contact_softness
        .natural_frequency = 6000.0;
    let all = InteractionGroups::all();
    let ground = Ground::build(&mut w.colliders, &t, mu, all, 1);
    let tilt = Rotation::from_rotation_z(t.tilt_rad());
    let (block, _) = w.insert(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(tilt * Vector::new(0.0, 0.5e-3, 0.0), tilt)),
        ColliderBuilder::cuboid(0.5e-3, 0.5e-3, 0.5e-3)
            .density(2330.0)
            .friction(0.0),
    );
    let along = |w: &PhysicsWorld| (tilt.inverse() * w.bodies[block].translation()).x * 1e3;
    let mut start = 0.0;
    for k in 0..12_500 {
        if k == 2_500 {
            start = along(&w);
        }
        w.step_with_events(ground.friction_map(), &());
    }
    along(&w) - start
}

/// The friction rule on its own: a block slides iff tan(angle) > μ, to half a degree, and
/// when it slides it accelerates at g·(sin − μ·cos) (kinetic friction = μ too): from rest at
/// 0, the distance over [0.05, 0.25] s is a·(0.25² − 0.05²)/2.
#[test]
fn a_block_slides_iff_the_slope_exceeds_the_ground_friction() {
    for mu in [0.3, 0.5] {
        let a = f64::atan(mu).to_degrees();
        let held = block_slide_mm(a - 0.5, mu);
        let slid = block_slide_mm(a + 0.5, mu);
        let th = (a + 0.5).to_radians();
        let accel = 9.81 * (th.sin() - mu * th.cos());
        let expect = -accel * (0.25f64.powi(2) - 0.05f64.powi(2)) / 2.0 * 1e3;
        assert!(
            (slid / expect - 1.0).abs() < 0.05,
            "μ {mu}: {slid} mm, expected {expect}"
        );
        println!(
            "block, μ {mu} (tan⁻¹ {a:.2}°): {:.2}° moved {held:.5} mm, {:.2}° moved {slid:.3} mm \
             in 0.2 s (g·(sin − μ·cos) gives {expect:.3})",
            a - 0.5,
            a + 0.5
        );
        assert!(held.abs() < 1e-3, "μ {mu}: {held} mm");
        assert!(slid < -SLIDES_MM, "μ {mu}: {slid} mm");
    }
}
