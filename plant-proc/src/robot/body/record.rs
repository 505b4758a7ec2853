//! Filling a frame for viewers ([`crate::robot::frames`]) from the world: reads only, so the
//! trajectory is the same with frames on or off.

use rapier3d_f64::math::Vector;

use super::{RobotBody, joint_state, v3, world_h};
use crate::robot::JOINTS_PER_LEG;
use crate::robot::frames::{FrameLayout, FrameSampler, leg};

impl RobotBody {
    /// Records a frame every 1/`hz` s of simulation time from now on (0: none).
    pub fn enable_frames(&mut self, hz: f64) {
        self.frames =
            FrameSampler::period_of(hz).map(|p| FrameSampler::new(p, self.frame_layout()));
    }

    pub(super) fn frame_layout(&self) -> FrameLayout {
        FrameLayout {
            legs: self.legs.len(),
        }
    }

    /// After a step ending at `t_ns` (`t_rel_s` into the window, the step `dt_ns` long):
    /// captures a frame if one is due.
    pub(super) fn record_frame(&mut self, t_ns: u64, t_rel_s: f64, dt_ns: u64) {
        let Some(mut frames) = self.frames.take() else {
            return;
        };
        if frames.due(t_ns) {
            let layout = self.frame_layout();
            frames.capture(t_ns, |row| self.fill_frame(layout, row, t_rel_s, dt_ns));
        }
        self.frames = Some(frames);
    }

    fn fill_frame(&self, layout: FrameLayout, row: &mut [f64], t_rel_s: f64, dt_ns: u64) {
        let put = |row: &mut [f64], at: usize, v: &[f64]| row[at..at + v.len()].copy_from_slice(v);
        let rb = &self.world.bodies[self.body];
        let q = *rb.rotation();
        put(row, 1, &v3(rb.translation()));
        put(row, 4, &[q.x, q.y, q.z, q.w]);
        // The input over the last half substep: what step() kept of the drive's pieces.
        let half_h = world_h(&self.params) / 2.0;
        let dt_s = dt_ns as f64 * 1e-9;
        for (l, lg) in self.legs.iter().enumerate() {
            let at = |o| layout.leg(l, o);
            let j = self
                .world
                .impulse_joints
                .get(lg.joint)
                .expect("joint handles are never removed");
            let link = &self.world.bodies[j.body2()];
            let q = *link.rotation();
            put(row, at(leg::FOOT), &v3(link.translation()));
            put(row, at(leg::QUAT), &[q.x, q.y, q.z, q.w]);
            let hip = self.world.bodies[j.body1()]
                .position()
                .transform_point(j.data.local_frame1.translation);
            put(row, at(leg::HIP), &v3(hip));
            for s in 0..JOINTS_PER_LEG {
                row[at(leg::ANGLES + s)] = joint_state(&self.world, lg.joint, s).0;
                let u = lg.states[s].input.average(t_rel_s - half_h, t_rel_s);
                row[at(leg::INPUTS + s)] = u;
            }
            // Force on the foot: rapier's manifold normal points from collider1 to collider2.
            let mut force = Vector::ZERO;
            let mut touching = false;
            for pair in self.world.narrow_phase.contact_pairs_with(lg.foot) {
                if pair.has_any_active_contact() {
                    touching = true;
                    let sign = if pair.collider1 == lg.foot { -1.0 } else { 1.0 };
                    force += pair.total_impulse() * (sign / dt_s);
                }
            }
            let n = force.length();
            let foot = link.translation();
            let point = if n > 0.0 {
                foot - force * (self.params.foot_radius_m / n)
            } else {
                foot - Vector::Y * self.params.foot_radius_m
            };
            row[at(leg::CONTACT)] = f64::from(u8::from(touching));
            put(row, at(leg::CONTACT_POINT), &v3(point));
            row[at(leg::NORMAL_FORCE)] = n;
        }
    }
}
