//! Building the robot's rapier world at rest: the solver settings, the ground, the body box
//! (with the hips it carries) and each leg link on its universal joint, with the mass
//! properties the couplings are scaled to.

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;

use models::joint::JointPreset;

use super::{GROUND, Leg, ROBOT, RobotBody, motor_axis, world_h};
use crate::robot::coupling::{CouplingState, JointCoupling, LinkInertia};
use crate::robot::error::RobotError;
use crate::robot::params::RobotParams;
use crate::robot::terrain::Ground;
use crate::robot::{JOINTS_PER_LEG, SWING};

impl RobotBody {
    /// Builds the world at rest, the highest foot `spawn_clearance_m` above the ground under
    /// it. `seed` draws rough terrain (flat and sloped ground do not use it).
    pub fn new(params: &RobotParams, preset: &JointPreset, seed: u64) -> Result<Self, RobotError> {
        params.validate()?;
        let p = params.clone();
        let mut world = empty_world(&p);
        // Everything is built in the ground's frame, then tilted with it.
        let tilt = Rotation::from_rotation_z(p.terrain.tilt_rad());
        let place = |x: Vector| Pose::from_parts(tilt * x, tilt);

        let ground_groups = InteractionGroups::new(GROUND, ROBOT, InteractionTestMode::And);
        let ground = Ground::build(
            &mut world.colliders,
            &p.terrain,
            p.friction,
            ground_groups,
            seed,
        );
        let robot_groups = InteractionGroups::new(ROBOT, GROUND, InteractionTestMode::And);

        let alpha = p.leg_down_deg.to_radians();
        let (bl, bw, bh) = (p.body_length_m, p.body_width_m, p.body_height_m);
        let centre_y = p.leg_length_m * alpha.sin()
            + p.foot_radius_m
            + p.spawn_clearance_m
            + spawn_lift(&p, &ground);
        let centre = Vector::new(0.0, centre_y, 0.0);
        let (body, _) = world.insert(
            RigidBodyBuilder::dynamic()
                .pose(place(centre))
                .can_sleep(false)
                .additional_mass_properties(body_mass(&p, p.payload_kg)),
            // Friction 0: the ground's coefficient rules every contact (see `terrain::ground`).
            ColliderBuilder::cuboid(bl / 2.0, bh / 2.0, bw / 2.0)
                .density(0.0)
                .friction(0.0)
                .collision_groups(robot_groups),
        );
        let mut legs = Vec::with_capacity(p.legs);
        for i in 0..p.legs {
            let at = LegSite {
                body,
                centre,
                place: &place,
                groups: robot_groups,
            };
            legs.push(insert_leg(&mut world, &p, preset, i, at)?);
        }
        // rapier computes mass properties at the first step: without this, an impulse at
        // t = 0 (a push disturbance, the law suite's) meets a body of zero inverse mass and
        // is lost, and the mass reads 0.
        let PhysicsWorld {
            bodies, colliders, ..
        } = &mut world;
        for (_, b) in bodies.iter_mut() {
            b.recompute_mass_properties_from_colliders(colliders);
        }
        Ok(RobotBody {
            params: p,
            u_max_v: preset.u_max_v,
            world,
            body,
            ground,
            legs,
            time_ns: 0,
            steps: 0,
            frames: None,
        })
    }
}

/// A world with the solver settings of `p` and nothing in it.
///
/// rapier is tuned for metre-sized bodies; `length_unit = 1e-3` rescales its distance
/// tolerances for millimetres, and with them every `normalized_*` parameter. Each one,
/// audited for a 46 mg robot with 0.1 mm feet stepped at 40 µs (issue 24):
/// * `normalized_max_linear_velocity` (400 → 0.4 m/s): a silent speed cap. It froze a falling
///   robot at 0.4 m/s after 40.8 ms and left a 1 mN·s push at 0.22 m/s instead of 21.6 m/s;
///   leg links of `hexapod-ha` reached it. Disabled (`f64::MAX`): Newton fixes every speed.
///   What a step can resolve is checked instead: a push faster than
///   [`RobotParams::resolvable_speed_m_s`] is refused at validation, and rapier's CCD of fast
///   bodies against the fixed ground (`max_ccd_substeps = 1`, rapier's default, kept on)
///   stops a foot that still moves fast from passing through it (`tests/laws.rs`).
/// * `normalized_allowed_linear_error` (0.005 → 5 µm): the slop CCD keeps as standoff; not a
///   dead zone on penetration (rapier corrects to zero). 5 % of a foot's radius: kept.
/// * `normalized_max_corrective_velocity` (3 → 3 mm/s): how fast penetration is pushed out.
///   A resting foot sinks < 1 µm at the 3 kHz contact (6 kHz static), so recovery never
///   needs more; it only keeps a deep landing from being resolved explosively: kept.
/// * `normalized_prediction_distance` (0.02 → 20 µm): speculative contacts start this far
///   out, and a foot faster than that per step meets no contact until it is inside the
///   ground, where it is pushed out at only the corrective velocity (3 mm/s): a leg
///   springing down at ~0.8 m/s after a 2.5 m/s push sank its foot 0.19 mm, nearly through
///   (`laws::push_into_ground`). Raised to a foot's radius at the default geometry
///   (0.1 → 100 µm): a foot may travel that far per step (the push limit's speed,
///   [`RobotParams::resolvable_speed_m_s`]) and still meet the ground.
/// * `normalized_contact_recycle_distance` (0.05 → 50 µm): a pair moving less keeps its
///   contact points; the solver rebuilds them from body-local anchors each step, and turning
///   recycling off changed rest on a slope by < 2 % (measured): kept.
/// * Sleeping thresholds are scaled too; the body never sleeps (`can_sleep(false)`), so no
///   leg of a robot that stands can fall asleep under it.
fn empty_world(p: &RobotParams) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, -p.gravity_m_s2, 0.0);
    let ip = &mut world.integration_parameters;
    ip.dt = p.dt_ns as f64 * 1e-9;
    ip.length_unit = 1e-3;
    ip.normalized_max_linear_velocity = if p.speed_cap {
        IntegrationParameters::default().normalized_max_linear_velocity
    } else {
        f64::MAX
    };
    if !p.speed_cap {
        ip.normalized_prediction_distance = 0.1;
    }
    ip.num_solver_iterations = p.solver_substeps;
    ip.num_internal_pgs_iterations = p.pgs_iterations;
    ip.contact_softness.natural_frequency = p.contact_frequency_hz;
    ip.static_contact_softness.natural_frequency = 2.0 * p.contact_frequency_hz;
    world
}

/// Where legs attach: the body, its centre at rest (ground frame), the tilt into the world
/// frame, and the robot's collision groups.
struct LegSite<'a> {
    body: RigidBodyHandle,
    centre: Vector,
    place: &'a dyn Fn(Vector) -> Pose,
    groups: InteractionGroups,
}

/// Leg `i`: its link with the foot sphere, hung from the body by its universal joint.
fn insert_leg(
    world: &mut PhysicsWorld,
    p: &RobotParams,
    preset: &JointPreset,
    i: usize,
    at: LegSite,
) -> Result<Leg, RobotError> {
    let alpha = p.leg_down_deg.to_radians();
    let (bl, bw) = (p.body_length_m, p.body_width_m);
    let range = p.joint_range_deg.to_radians();
    let (ml, l, w) = (p.leg_mass_kg(), p.leg_length_m, p.leg_width_m);
    let leg_principal = Vector::new(
        ml * (w * w + l * l) / 12.0,
        ml * (w * w + l * l) / 12.0,
        ml * w * w / 6.0,
    );
    let (k, side) = (i / 2, if i.is_multiple_of(2) { 1.0 } else { -1.0 });
    let x = bl / 2.0 - bl * (k as f64 + 0.5) / p.pairs() as f64;
    let anchor = Vector::new(x, 0.0, side * (bw / 2.0 + p.hip_size_m / 2.0));
    let pivot = at.centre + anchor;
    // Leg direction: outward and down.
    let d = Vector::new(0.0, -alpha.sin(), side * alpha.cos());
    let leg_frame = Rotation::from_rotation_arc(Vector::Z, d);
    let leg_com = d * (l / 2.0);
    let (lift_axis, swing_axis) = (Vector::X * -side, Vector::Y * side);
    // The link's origin is the foot centre, so the foot collider (density 0) sits at the
    // origin and contributes exactly zero mass properties: rapier then keeps ours as given.
    // Adding a zero-mass collider off the origin sends them through an eigen-decomposition
    // that, for this rod (two equal principal moments), put the small moment on the wrong
    // axis (measured: 1.2e-14 instead of 2e-13 kg·m² about the lift axis, a 30 % faster lift).
    let (link, foot) = world.insert(
        RigidBodyBuilder::dynamic()
            .pose((at.place)(pivot + d * l))
            .can_sleep(false)
            .additional_mass_properties(MassProperties::with_principal_inertia_frame(
                leg_com - d * l,
                ml,
                leg_principal,
                leg_frame,
            )),
        ColliderBuilder::ball(p.foot_radius_m)
            .density(0.0)
            .friction(0.0)
            .collision_groups(at.groups),
    );
    // Indexed by joint slot: the axis each slot's motor turns about.
    let mut axes = [lift_axis; JOINTS_PER_LEG];
    axes[SWING] = swing_axis;
    let inertias = |axis| LinkInertia {
        pivot: inertia_about(axis, leg_com, ml, leg_principal, leg_frame),
        row: inertia_com_along(axis, leg_principal, leg_frame),
        own: inertia_about(axis, Vector::ZERO, ml, leg_principal, leg_frame),
    };
    let couplings = [
        JointCoupling::from_preset(preset, inertias(axes[0]))?,
        JointCoupling::from_preset(preset, inertias(axes[1]))?,
    ];
    let joint = universal_joint(
        [anchor, -d * l],
        joint_frame(lift_axis, swing_axis),
        &couplings,
        world_h(p),
        range,
    );
    let joint = world.impulse_joints.insert(at.body, link, joint, true);
    Ok(Leg {
        joint,
        couplings,
        states: [CouplingState::default(), CouplingState::default()],
        foot,
    })
}

/// The body's mass properties with `payload_kg` at its centre: the box and the hips it carries
/// ([`carried_mass_kg`]), the box's inertia computed with their mass.
pub(super) fn body_mass(p: &RobotParams, payload_kg: f64) -> MassProperties {
    let mb = carried_mass_kg(p);
    let (bl, bw, bh) = (p.body_length_m, p.body_width_m, p.body_height_m);
    let inertia = Vector::new(
        mb * (bh * bh + bw * bw) / 12.0,
        mb * (bl * bl + bw * bw) / 12.0,
        mb * (bl * bl + bh * bh) / 12.0,
    );
    MassProperties::new(Vector::ZERO, mb + payload_kg, inertia)
}

/// Inertia about `axis` (unit, world) through `pivot` of a body at `pivot` whose mass
/// properties are `(com offset, mass, principal inertia, principal frame)`.
fn inertia_about(axis: Vector, com: Vector, mass: f64, principal: Vector, frame: Rotation) -> f64 {
    let a = frame.inverse() * axis;
    let own = principal.x * a.x * a.x + principal.y * a.y * a.y + principal.z * a.z * a.z;
    own + mass * (com.length_squared() - com.dot(axis).powi(2))
}

/// 1 / (axisᵀ·I_c⁻¹·axis): the inertia a joint motor row sees, from the link's inverse
/// inertia about its centre of mass (principal moments `principal` in `frame`).
fn inertia_com_along(axis: Vector, principal: Vector, frame: Rotation) -> f64 {
    let a = frame.inverse() * axis;
    1.0 / (a.x * a.x / principal.x + a.y * a.y / principal.y + a.z * a.z / principal.z)
}

/// The joint frame's rotation (in the body's and, at rest, the link's frame): x along the
/// lift axis, y along the swing axis (they are orthogonal).
fn joint_frame(lift_axis: Vector, swing_axis: Vector) -> Rotation {
    let m =
        rapier3d_f64::math::Matrix::from_cols(lift_axis, swing_axis, lift_axis.cross(swing_axis));
    Rotation::from_mat3(&m)
}

/// Translations and the twist locked; lift and swing free, each a ForceBased motor at rest
/// with end stops at ±`range`. `anchors` = [on the body, on the link].
fn universal_joint(
    anchors: [Vector; 2],
    frame: Rotation,
    couplings: &[JointCoupling; JOINTS_PER_LEG],
    h: f64,
    range: f64,
) -> GenericJoint {
    let mut b = GenericJointBuilder::new(JointAxesMask::LIN_AXES | JointAxesMask::ANG_Z)
        .local_frame1(Pose::from_parts(anchors[0], frame))
        .local_frame2(Pose::from_parts(anchors[1], frame))
        .contacts_enabled(false);
    for (j, c) in couplings.iter().enumerate() {
        let m = c.motor(h, 0.0);
        b = b
            .motor_model(motor_axis(j), MotorModel::ForceBased)
            .motor_position(motor_axis(j), m.target_rad, m.stiffness, m.damping)
            .limits(motor_axis(j), [-range, range]);
    }
    b.build()
}

/// The body box and the hip blocks rigid with it (kg); the box's inertia is computed with
/// this mass (the hips sit at its sides, a few % of it).
fn carried_mass_kg(p: &RobotParams) -> f64 {
    p.body_mass_kg() + p.legs as f64 * p.hip_mass_kg()
}

/// How far to raise the spawn pose so no foot starts inside the ground: the highest ground
/// under any foot's rest position (0 on plain ground).
fn spawn_lift(p: &RobotParams, ground: &Ground) -> f64 {
    let alpha = p.leg_down_deg.to_radians();
    let reach = p.body_width_m / 2.0 + p.hip_size_m / 2.0 + p.leg_length_m * alpha.cos();
    let r = p.foot_radius_m;
    let mut lift: f64 = 0.0;
    for k in 0..p.pairs() {
        let x = p.body_length_m / 2.0 - p.body_length_m * (k as f64 + 0.5) / p.pairs() as f64;
        for z in [reach, -reach] {
            for (dx, dz) in [(0.0, 0.0), (r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)] {
                lift = lift.max(ground.height_at(x + dx, z + dz));
            }
        }
    }
    lift
}
