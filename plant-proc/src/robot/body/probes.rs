//! What the physics law suite ([`crate::robot::laws`]) reads off the world: the whole robot's
//! momentum and centre of mass, the ground's normal force on it and each foot's contact
//! point. Reads only; nothing here changes a trajectory.

use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::*;

use super::{RobotBody, v3};

/// Linear and angular momentum of the whole robot (body and legs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Momentum {
    /// Σ mᵢ·vᵢ (N·s).
    pub linear_n_s: [f64; 3],
    /// Σ (rᵢ − c) × mᵢ·vᵢ + Iᵢ·ωᵢ about the robot's centre of mass c (N·m·s).
    pub angular_n_m_s: [f64; 3],
}

impl RobotBody {
    fn dynamic_bodies(&self) -> impl Iterator<Item = &RigidBody> {
        self.world
            .bodies
            .iter()
            .map(|(_, b)| b)
            .filter(|b| b.is_dynamic())
    }

    /// The whole robot's centre of mass (m).
    pub fn centre_of_mass(&self) -> [f64; 3] {
        let (mut m, mut c) = (0.0, Vector::ZERO);
        for b in self.dynamic_bodies() {
            m += b.mass();
            c += b.center_of_mass() * b.mass();
        }
        v3(c / m)
    }

    /// The whole robot's momentum now.
    pub fn momentum(&self) -> Momentum {
        let c = Vector::from(self.centre_of_mass());
        let (mut p, mut l) = (Vector::ZERO, Vector::ZERO);
        for b in self.dynamic_bodies() {
            let mv = b.linvel() * b.mass();
            p += mv;
            l += (b.center_of_mass() - c).cross(mv)
                + b.mass_properties().effective_angular_inertia() * b.angvel();
        }
        Momentum {
            linear_n_s: v3(p),
            angular_n_m_s: v3(l),
        }
    }

    /// Applies an impulse (N·s) at a world point (m) of the body box: a push off its centre
    /// of mass also spins it.
    pub fn apply_push_at(&mut self, impulse_n_s: [f64; 3], point_m: [f64; 3]) {
        let [x, y, z] = impulse_n_s;
        let [px, py, pz] = point_m;
        self.world.bodies[self.body].apply_impulse_at_point(
            Vector::new(x, y, z),
            Vector::new(px, py, pz),
            true,
        );
    }

    /// The ground's normal force on the robot over the last step (N, world frame): the
    /// normal contact impulses of every robot–ground pair divided by the step. (rapier's
    /// manifold normal points from collider 1 to collider 2; the ground's colliders are the
    /// only ones without a rigid body.)
    pub fn ground_normal_force_n(&self) -> [f64; 3] {
        let dt = self.world.integration_parameters.dt;
        let mut f = Vector::ZERO;
        for pair in self.world.narrow_phase.contact_pairs() {
            let ground = |h: ColliderHandle| self.world.colliders[h].parent().is_none();
            let sign = match (ground(pair.collider1), ground(pair.collider2)) {
                (true, false) => 1.0,
                (false, true) => -1.0,
                _ => continue,
            };
            if pair.has_any_active_contact() {
                f += pair.total_impulse() * (sign / dt);
            }
        }
        v3(f)
    }

    /// Each foot's centre (m, world frame) and whether it touches the ground.
    pub fn feet(&self) -> Vec<([f64; 3], bool)> {
        let c = &self.world.colliders;
        self.legs
            .iter()
            .map(|l| {
                let touching = self
                    .world
                    .narrow_phase
                    .contact_pairs_with(l.foot)
                    .any(|p| p.has_any_active_contact());
                (v3(c[l.foot].position().translation), touching)
            })
            .collect()
    }
}
