//! [`RobotBody`]: the robot as a rapier world, advanced in lockstep through [`PlantBody`].
//!
//! Each leg is one link with a foot sphere, hung from the body by a universal joint: a rapier
//! generic impulse joint with the translations and the twist locked and two free angular
//! axes at one pivot, lift (the leg's horizontal axis) and swing (the body's vertical). Each
//! axis is a ForceBased motor following the joint model, see [`super::coupling`]; both act
//! directly on the leg link, so each sees the inertia the coupling is scaled to. (A chain
//! body → hip link → leg, one revolute joint each, left the swing motor driving the light hip
//! and the leg only through the lift constraint: 1.6e-3 rad off the joint model instead of
//! 5e-5, at twice the bodies and joints.) Impulse joints: multibody cost grows faster than
//! linearly in legs. Positive lift raises the foot, positive swing moves it forward (+x).
//! The hip block (`hip_size_m`) is rigid with the body, and its mass is carried by it.
//!
//! Stepping: a window [from, to) of W ns is cut into n = ⌈W / dt⌉ steps of equal length (to the
//! ns, the first `W mod n` one ns longer), so the state lands exactly on `to` and no step is
//! shorter than dt/2 (a tiny remainder step would change the contact and motor dynamics). All
//! drives are run over the whole window first: programs change only at rendezvous, so the
//! input over the window is known before it is simulated. The exact coupling re-plans its motor
//! for each new step length (and carries its rate offset across); the averaged one's lagged
//! windows overlap or leave a gap of |h − h′|/2 where the step length changes.
//!
//! Building the world (body, legs, their universal joints and mass properties) is `build.rs`'s;
//! this module steps it and reads it.
//!
//! Joint angles are read as rapier's motors see them: 2·asin of the axis component of the
//! relative rotation of the joint frames (exact for a rotation about one axis; the two axes
//! interact only to second order in the angles).

mod build;
mod probes;
mod record;

pub use probes::Momentum;

use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::*;

use crate::bank::PlantBody;
use crate::disturbance::kind::Target;
use crate::drive::{DriveEvent, JointDrive};

use super::coupling::{CouplingKind, CouplingState, JointCoupling, MotorCommand, SolverPasses};
use super::params::RobotParams;
use super::terrain::{FrictionPatch, Ground};
use super::{JOINTS_PER_LEG, LIFT};

/// Body pose for trajectories.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// Centre of the body box (m).
    pub position: [f64; 3],
    /// Orientation quaternion [x, y, z, w].
    pub quaternion: [f64; 4],
    /// Linear velocity (m/s).
    pub velocity: [f64; 3],
}

struct Leg {
    /// The universal joint carrying both motors.
    joint: ImpulseJointHandle,
    /// Indexed by joint slot ([`LIFT`], [`SWING`]).
    couplings: [JointCoupling; JOINTS_PER_LEG],
    states: [CouplingState; JOINTS_PER_LEG],
    foot: ColliderHandle,
}

/// The robot plant.
pub struct RobotBody {
    params: RobotParams,
    u_max_v: f64,
    world: PhysicsWorld,
    body: RigidBodyHandle,
    ground: Ground,
    legs: Vec<Leg>,
    time_ns: u64,
    steps: u64,
    /// Frames for viewers (`run.frames_hz`), `None` when off: read-only, never hashed.
    frames: Option<super::frames::FrameSampler>,
}

const GROUND: Group = Group::GROUP_1;
const ROBOT: Group = Group::GROUP_2;

fn v3(v: Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl RobotBody {
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Time of the state (ns).
    pub fn time_ns(&self) -> u64 {
        self.time_ns
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// `n` rapier steps of the configured dt, each joint's motor set at the step start from
    /// `input(leg, joint, t_s)` (the input level in [0, 1], held over the step: no input
    /// averaging, no drive, no events): the robot stepped by rapier alone, the baseline of
    /// `piezogait bench robot`. Not part of any co-simulation. With `touch` every joint is
    /// accessed mutably every step, as the exact coupling's changing motor targets do: rapier
    /// then re-assembles its joint solver each step, which held targets spare it.
    pub fn step_bare(
        &mut self,
        n: u64,
        touch: bool,
        input: &mut dyn FnMut(usize, usize, f64) -> f64,
    ) {
        let dt = self.params.dt_ns as f64 * 1e-9;
        let h = world_h(&self.params);
        self.world.integration_parameters.dt = dt;
        for _ in 0..n {
            let t = self.time_ns as f64 * 1e-9;
            for (l, leg) in self.legs.iter().enumerate() {
                for j in 0..JOINTS_PER_LEG {
                    let m = leg.couplings[j].motor(h, input(l, j, t));
                    let now = joint_state(&self.world, leg.joint, j);
                    let near = stop_near(&self.params, now, dt);
                    set_motor(&mut self.world, leg.joint, j, m, near);
                }
                if touch {
                    self.world.impulse_joints.get_mut(leg.joint, false);
                }
            }
            self.world.step();
            self.steps += 1;
            self.time_ns += self.params.dt_ns;
        }
    }

    /// Body pose and velocity now.
    pub fn body_pose(&self) -> BodyPose {
        let rb = &self.world.bodies[self.body];
        let q = *rb.rotation();
        BodyPose {
            position: v3(rb.translation()),
            quaternion: [q.x, q.y, q.z, q.w],
            velocity: v3(rb.linvel()),
        }
    }

    /// The coupling of one joint (its inertia and deviations).
    pub fn coupling(&self, leg: usize, joint: usize) -> &JointCoupling {
        &self.legs[leg].couplings[joint]
    }

    /// Pins the body in place (tests, bench rigs) or frees it again.
    pub fn set_body_fixed(&mut self, fixed: bool) {
        let t = if fixed {
            RigidBodyType::Fixed
        } else {
            RigidBodyType::Dynamic
        };
        self.world.bodies[self.body].set_body_type(t, true);
    }

    /// The effective friction of every contact with the ground becomes `mu`, on patches too
    /// (they are removed).
    pub fn set_friction(&mut self, mu: f64) {
        self.ground.set_friction(&mut self.world.colliders, mu);
    }

    /// Lays a friction patch on the ground (over earlier ones).
    pub fn add_friction_patch(&mut self, patch: FrictionPatch) {
        self.ground.add_patch(&mut self.world.colliders, patch);
    }

    /// The ground (its friction patches).
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// World position of each foot's centre.
    pub fn foot_positions(&self) -> Vec<[f64; 3]> {
        let c = &self.world.colliders;
        self.legs
            .iter()
            .map(|l| v3(c[l.foot].position().translation))
            .collect()
    }

    /// Replaces the payload (kg), a point mass at the body's centre.
    pub fn set_payload_kg(&mut self, payload_kg: f64) {
        let props = build::body_mass(&self.params, payload_kg);
        self.world.bodies[self.body].set_additional_mass_properties(props, true);
    }

    /// Applies a linear impulse (N·s) at the body's centre of mass.
    pub fn apply_push(&mut self, impulse_n_s: [f64; 3]) {
        let [x, y, z] = impulse_n_s;
        self.world.bodies[self.body].apply_impulse(Vector::new(x, y, z), true);
    }

    /// Locks one joint axis of a leg (a test rig holding the other joint while one is
    /// driven alone); there is no unlock.
    pub fn lock_joint(&mut self, leg: usize, joint: usize) {
        let axis = if joint == LIFT {
            JointAxesMask::ANG_X
        } else {
            JointAxesMask::ANG_Y
        };
        if let Some(j) = self
            .world
            .impulse_joints
            .get_mut(self.legs[leg].joint, true)
        {
            let locked = j.data.locked_axes | axis;
            j.data.lock_axes(locked);
        }
    }

    /// Sets a joint's stiffness and gain deviations (multipliers of a1 and b), from the next step.
    pub fn set_joint_scales(&mut self, leg: usize, joint: usize, stiffness: f64, gain: f64) {
        self.legs[leg].couplings[joint].set_scales(stiffness, gain);
    }

    /// One physics step of `dt_ns` starting `t_s` after the window start.
    fn step(&mut self, t_s: f64, dt_ns: u64) {
        let dt = dt_ns as f64 * 1e-9;
        let m = self.params.solver_substeps;
        let h = dt / m as f64;
        let passes = SolverPasses {
            pgs: self.params.pgs_iterations,
            stabilization: self
                .world
                .integration_parameters
                .num_internal_stabilization_iterations,
        };
        for l in 0..self.legs.len() {
            for j in 0..JOINTS_PER_LEG {
                let now = joint_state(&self.world, self.legs[l].joint, j);
                let m = match self.params.coupling {
                    CouplingKind::Averaged => {
                        let (a, b) = (t_s - h / 2.0, t_s + dt - h / 2.0);
                        let leg = &self.legs[l];
                        leg.couplings[j].motor(h, leg.states[j].input.average(a, b))
                    }
                    CouplingKind::Exact => {
                        let leg = &mut self.legs[l];
                        leg.states[j].exact_step(&leg.couplings[j], t_s, dt_ns, m, passes, now)
                    }
                };
                let near = stop_near(&self.params, now, dt);
                set_motor(&mut self.world, self.legs[l].joint, j, m, near);
            }
        }
        self.world.integration_parameters.dt = dt;
        self.world.step_with_events(self.ground.friction_map(), &());
        self.steps += 1;
        // No later input window starts before t + dt − h_max/2 (steps are ≤ dt; the exact
        // coupling's windows start at t + dt).
        let keep_from = t_s + dt - world_h(&self.params) / 2.0;
        for leg in &mut self.legs {
            for state in &mut leg.states {
                state.input.discard_before(keep_from);
            }
        }
    }

    /// As rapier's angular motor measures it: 2·asin of the axis component of the joint
    /// frames' relative rotation, with its sign chosen so that w ≥ 0.
    fn joint_angle(&self, leg: usize, joint: usize) -> f64 {
        joint_state(&self.world, self.legs[leg].joint, joint).0
    }
}

/// A joint slot's (angle, rate) as rapier's motor row sees them: the angle 2·asin of the axis
/// component of the joint frames' relative rotation (sign chosen so that w ≥ 0), the rate the
/// relative angular velocity along the first frame's axis.
fn joint_state(world: &PhysicsWorld, h: ImpulseJointHandle, joint: usize) -> (f64, f64) {
    let j = world
        .impulse_joints
        .get(h)
        .expect("joint handles are never removed");
    let (b1, b2) = (&world.bodies[j.body1()], &world.bodies[j.body2()]);
    let f1 = *b1.rotation() * j.data.local_frame1.rotation;
    let f2 = *b2.rotation() * j.data.local_frame2.rotation;
    let mut q = f1.inverse() * f2;
    if q.w < 0.0 {
        q = -q;
    }
    let a = axis_of(joint);
    let c = [q.x, q.y, q.z][a];
    let mut e = Vector::ZERO;
    e[a] = 1.0;
    let axis = f1 * e;
    let rate = axis.dot(b2.angvel() - b1.angvel());
    (2.0 * c.clamp(-1.0, 1.0).asin(), rate)
}

/// The joint frame axis a joint slot moves about: lift about the frame's x, swing about y.
fn axis_of(joint: usize) -> usize {
    if joint == LIFT { 0 } else { 1 }
}

fn motor_axis(joint: usize) -> JointAxis {
    if joint == LIFT {
        JointAxis::AngX
    } else {
        JointAxis::AngY
    }
}

/// Whether a joint at (θ, ω) could reach its end stop within a step of `dt_s`: only then
/// are the stop's rows in the joint. rapier builds and solves a limit row every substep but
/// bounds its impulse to zero until the angle is past the limit (no speculative margin), so
/// a stop the joint cannot reach this step changes nothing but the cost (2 of a leg
/// joint's 8 rows). The margin covers the step's travel at the current rate twice over
/// plus 0.02 rad of acceleration (a1·θ·dt²/2 ≤ 4e-3 rad at 50 µs). Checked bit for bit:
/// the averaged coupling at 20 µs / 4 substeps gives the same trajectory hash with and
/// without it.
fn stop_near(p: &RobotParams, (theta, omega): (f64, f64), dt_s: f64) -> bool {
    theta.abs() + 2.0 * omega.abs() * dt_s + 0.02 >= p.joint_range_deg.to_radians()
}

/// Sets a joint slot's motor and whether its end stop's rows are in (see
/// [`stop_near`]; the limits' values stay stored in the joint).
fn set_motor(
    world: &mut PhysicsWorld,
    h: ImpulseJointHandle,
    joint: usize,
    m: MotorCommand,
    stop: bool,
) {
    let axis = motor_axis(joint);
    // Any mutable access makes rapier re-assemble its joint solver (colouring, builders) on
    // the next step: only touch the joint when something changed.
    let current = world
        .impulse_joints
        .get(h)
        .expect("joint handles are never removed");
    let motor = &current.data.motors[axis as usize];
    let same = motor.target_pos == m.target_rad
        && motor.stiffness == m.stiffness
        && motor.damping == m.damping
        && current.data.limit_axes.contains(axis.into()) == stop;
    if same {
        return;
    }
    let j = world.impulse_joints.get_mut(h, false);
    let j = j.expect("joint handles are never removed");
    j.data
        .set_motor(axis, m.target_rad, 0.0, m.stiffness, m.damping);
    j.data.limit_axes.set(axis.into(), stop);
}

/// The nominal substep (s).
fn world_h(p: &RobotParams) -> f64 {
    p.dt_ns as f64 * 1e-9 / p.solver_substeps as f64
}

impl PlantBody for RobotBody {
    fn legs(&self) -> usize {
        self.params.legs
    }

    fn joints_per_leg(&self) -> usize {
        JOINTS_PER_LEG
    }

    fn u_max_v(&self, _leg: usize, _joint: usize) -> f64 {
        self.u_max_v
    }

    /// Always simulates the whole window (`horizon_ns` is ignored: the body never pauses).
    fn advance(
        &mut self,
        from_ns: u64,
        to_ns: u64,
        drives: &mut [JointDrive],
        _horizon_ns: &[u64],
        events: &mut dyn FnMut(usize, DriveEvent),
    ) {
        assert_eq!(drives.len(), self.params.legs * JOINTS_PER_LEG);
        debug_assert_eq!(from_ns, self.time_ns, "windows must be consecutive");
        let window_ns = to_ns - from_ns;
        let window_s = window_ns as f64 * 1e-9;
        for (i, drive) in drives.iter_mut().enumerate() {
            let input = &mut self.legs[i / JOINTS_PER_LEG].states[i % JOINTS_PER_LEG].input;
            drive.run(from_ns, to_ns, |u, dt| input.push(u, dt), |e| events(i, e));
            input.close(window_s);
        }
        if window_ns > 0 {
            let n = window_ns.div_ceil(self.params.dt_ns);
            let (base, longer) = (window_ns / n, window_ns % n);
            let mut t_ns = 0;
            for k in 0..n {
                let dt_ns = base + u64::from(k < longer);
                self.step(t_ns as f64 * 1e-9, dt_ns);
                t_ns += dt_ns;
                self.record_frame(from_ns + t_ns, t_ns as f64 * 1e-9, dt_ns);
            }
        }
        for leg in &mut self.legs {
            for state in &mut leg.states {
                state.input.rebase(window_s);
            }
        }
        self.time_ns = to_ns;
    }

    fn output(&self, leg: usize, joint: usize) -> f64 {
        self.joint_angle(leg, joint)
    }

    /// No-op: the robot's legs are never teleported back to rest.
    fn reset_leg(&mut self, _leg: usize) {}

    fn body_state(&self) -> Option<[f64; 10]> {
        let p = self.body_pose();
        let mut s = [0.0; 10];
        s[..3].copy_from_slice(&p.position);
        s[3..7].copy_from_slice(&p.quaternion);
        s[7..].copy_from_slice(&p.velocity);
        Some(s)
    }

    fn disturb(&mut self, d: &crate::disturbance::Disturbance) -> Result<(), String> {
        d.apply(self);
        Ok(())
    }

    fn physics_steps(&self) -> Option<u64> {
        Some(self.steps)
    }

    fn frame_header(&self) -> Option<String> {
        self.frames.as_ref().map(|_| self.frame_layout().header())
    }

    fn drain_frames(&mut self, sink: &mut dyn FnMut(&[f64])) {
        if let Some(f) = &mut self.frames {
            f.drain(sink);
        }
    }

    fn mass_kg(&self) -> Option<f64> {
        Some(
            self.world
                .bodies
                .iter()
                .filter(|(_, b)| b.is_dynamic())
                .map(|(_, b)| b.mass())
                .sum(),
        )
    }
}

/// What a disturbance changes, by its kind's own account ([`crate::disturbance::kinds`]).
impl Target for RobotBody {
    fn set_friction(&mut self, mu: f64) {
        RobotBody::set_friction(self, mu);
    }

    fn add_friction_patch(&mut self, [x0_m, z0_m, x1_m, z1_m]: [f64; 4], mu: f64) {
        let patch = FrictionPatch {
            x0_m,
            z0_m,
            x1_m,
            z1_m,
            friction: mu,
        };
        RobotBody::add_friction_patch(self, patch);
    }

    fn set_payload_kg(&mut self, kg: f64) {
        RobotBody::set_payload_kg(self, kg);
    }

    fn apply_push(&mut self, impulse_n_s: [f64; 3]) {
        RobotBody::apply_push(self, impulse_n_s);
    }

    fn set_joint_scales(&mut self, leg: usize, joint: usize, stiffness: f64, gain: f64) {
        RobotBody::set_joint_scales(self, leg, joint, stiffness, gain);
    }
}

#[cfg(test)]
mod tests;
