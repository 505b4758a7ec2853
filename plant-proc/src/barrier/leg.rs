//! What a rendezvous does to one leg: its observation (the samples it measures and their
//! noise) and the application of its answer (the joints' programs, the next iteration's
//! clock), each entering the trajectory hash in a fixed order.

use ipc_types::hash::TrajectoryHasher;
use ipc_types::{Command, Header, JointProgram, MAX_JOINTS_PER_LEG, Observation, ObservationKind};

use super::latency::Effect;
use super::{Lockstep, LockstepError};
use crate::bank::PlantBody;
use crate::drive::DriveEvent;

impl<B: PlantBody + ?Sized> Lockstep<B> {
    /// The observation of `leg` at `t`, of `kind`: closes its iteration (iteration start,
    /// shutdown) or measures it (sample).
    pub(super) fn observe(&mut self, leg: usize, kind: ObservationKind, t: u64) -> Observation {
        let jpl = self.body.joints_per_leg();
        let c = self.clocks[leg];
        let mut y = [f64::NAN; MAX_JOINTS_PER_LEG];
        let (mut iteration, mut offset, mut index) = (c.iteration, t - c.iter_start_ns, 0);
        match kind {
            ObservationKind::IterationStart | ObservationKind::Shutdown => {
                if c.iteration > 0 {
                    self.truth.iteration_end(leg, c.iteration, t);
                }
                if kind == ObservationKind::IterationStart {
                    iteration += 1;
                    offset = 0;
                    if self.timeline.reset_each_iteration {
                        self.body.reset_leg(leg);
                    }
                }
            }
            ObservationKind::Tick => {
                index = c.next_sample;
                self.clocks[leg].next_sample += 1;
            }
            ObservationKind::Sample => {
                index = c.next_sample;
                let period_ns = c.sample_period_ns();
                let scale = self.noise_scale.factor(period_ns as f64 * 1e-9);
                for (j, yj) in y.iter_mut().enumerate().take(jpl) {
                    let truth = self.body.output(leg, j);
                    let measured = truth + scale * self.noise[leg * jpl + j].sample();
                    *yj = measured;
                    self.truth.sample(leg, j, t, period_ns, truth, measured);
                }
                self.clocks[leg].next_sample += 1;
            }
        }
        let obs = Observation {
            header: Header::at(t),
            leg: leg as u32,
            kind: kind as u32,
            iteration,
            offset_ns: offset,
            sample_index: index,
            n_joints: jpl as u32,
            y,
        };
        self.latency.observed(leg, kind, t);
        let h = &mut self.hasher;
        h.u64(t);
        h.u32(leg as u32);
        h.u32(kind as u32);
        h.u64(iteration);
        h.u32(index);
        h.f64s(&y[..jpl]);
        obs
    }

    /// Applies `leg`'s answer `cmd` to the rendezvous `t` of `kind`.
    pub(super) fn apply(
        &mut self,
        leg: usize,
        kind: ObservationKind,
        t: u64,
        cmd: &Command,
    ) -> Result<(), LockstepError> {
        let jpl = self.body.joints_per_leg();
        for (j, p) in cmd.joints.iter().enumerate().take(jpl) {
            let h = &mut self.hasher;
            h.u32(p.action);
            h.u32(p.initial_on);
            h.f64s(p.toggles());
            h.f64(p.volts);
            match self.latency.receive(leg, j, t, p) {
                Effect::Now => self.take_effect(leg, j, t, p)?,
                // Only a delayed program adds to the hash: no latency, today's hashes.
                Effect::At(at) => self.hasher.u64(at),
            }
        }
        match kind {
            ObservationKind::IterationStart => {
                let h = &mut self.hasher;
                h.u64(cmd.sample_first_ns);
                h.u64(cmd.sample_period_ns);
                h.u32(cmd.sample_count);
                h.u32(cmd.sample_measure);
                self.clocks[leg] = self.clocks[leg]
                    .started(t, cmd, self.timeline.period_ns)
                    .map_err(|detail| LockstepError::Protocol { leg, detail })?;
            }
            ObservationKind::Shutdown => self.clocks[leg].done = true,
            ObservationKind::Sample | ObservationKind::Tick => {}
        }
        Ok(())
    }
}

impl<B: PlantBody + ?Sized> Lockstep<B> {
    /// Program `p` replaces joint `j` of `leg`'s program at `t` (its schedule counts from `t`).
    fn take_effect(
        &mut self,
        leg: usize,
        j: usize,
        t: u64,
        p: &JointProgram,
    ) -> Result<(), LockstepError> {
        let i = leg * self.body.joints_per_leg() + j;
        let event = self.drives[i]
            .apply(t, p)
            .map_err(|detail| LockstepError::Protocol {
                leg,
                detail: format!("joint {j}: {detail}"),
            })?;
        if let Some(e) = event {
            hash_drive_event(&mut self.hasher, i, &e);
            self.truth.drive(leg, j, e);
        }
        Ok(())
    }

    /// Integrates up to each delayed program due by the rendezvous `t` and applies it there,
    /// in time order (joint order at one instant), probes taken on the way.
    pub(super) fn apply_delayed(&mut self, t: u64) -> Result<(), LockstepError> {
        if !self.latency.is_active() {
            return Ok(());
        }
        while let Some(at) = self.latency.next_due().filter(|&at| at <= t) {
            self.take_probes(at);
            self.advance_to(at);
            let jpl = self.body.joints_per_leg();
            for i in 0..self.latency.joints() {
                while let Some((_, p)) = self.latency.take_due(i, at) {
                    self.take_effect(i / jpl, i % jpl, at, &p)?;
                }
            }
        }
        Ok(())
    }
}

/// Every input edge and analog update the plant applied enters the trajectory hash.
pub(super) fn hash_drive_event(h: &mut TrajectoryHasher, joint_index: usize, e: &DriveEvent) {
    h.u32(joint_index as u32);
    match *e {
        DriveEvent::Edge { time_s, on } => {
            h.u32(1);
            h.f64(time_s);
            h.u32(u32::from(on));
        }
        DriveEvent::Analog { time_s, volts } => {
            h.u32(2);
            h.f64(time_s);
            h.f64(volts);
        }
    }
}

/// Copies what the plant uses of the answer `src` into `dst`: every scalar field and, for each
/// of the `jpl` joints, its program's scalars and its `n_toggles` used instants. The rest of
/// `dst` keeps older values that nothing reads (`apply` takes `jpl` joints and
/// [`JointProgram::toggles`]); a whole copy would pull all 3.2 KB of the command across
/// cores at every rendezvous.
pub(super) fn copy_answer(dst: &mut Command, src: &Command, jpl: usize) {
    dst.header = src.header;
    dst.leg = src.leg;
    dst.n_joints = src.n_joints;
    dst.answers_seq = src.answers_seq;
    dst.sample_first_ns = src.sample_first_ns;
    dst.sample_period_ns = src.sample_period_ns;
    dst.sample_count = src.sample_count;
    dst.sample_measure = src.sample_measure;
    for (d, s) in dst.joints.iter_mut().zip(&src.joints).take(jpl) {
        d.action = s.action;
        d.initial_on = s.initial_on;
        d.n_toggles = s.n_toggles;
        d._reserved = s._reserved;
        d.volts = s.volts;
        let used = s.toggles();
        d.toggles_s[..used.len()].copy_from_slice(used);
    }
}

pub(super) fn check_answer(
    leg: usize,
    t: u64,
    seq: u64,
    cmd: &Command,
) -> Result<(), LockstepError> {
    let bad = |detail: String| Err(LockstepError::Protocol { leg, detail });
    if cmd.leg as usize != leg {
        return bad(format!(
            "answer names leg {} on leg {leg}'s stream",
            cmd.leg
        ));
    }
    if cmd.header.t_ns != t {
        return bad(format!(
            "answer is for t = {} ns but the rendezvous is at t = {t} ns",
            cmd.header.t_ns
        ));
    }
    if cmd.answers_seq != seq {
        return bad(format!(
            "answer is for observation {} but observation {seq} is pending",
            cmd.answers_seq
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `apply` and the hash read of a copied answer equals the answer's own, whatever
    /// older answer the slot held (a longer program, other joints, other sample plan).
    #[test]
    fn a_copied_answer_reads_as_the_answer() {
        let mut older = Command::keep(1, 3, 5, 9);
        older.sample_count = 7;
        older.sample_measure = 0;
        for j in 0..MAX_JOINTS_PER_LEG {
            older.joints[j] = JointProgram::on_off(true, &[0.25; 40]).unwrap();
        }
        let mut src = Command::keep(0, 2, 1_000, 3);
        src.sample_first_ns = 2_000_000;
        src.sample_period_ns = 10;
        src.sample_count = 1;
        src.joints[0] = JointProgram::on_off(false, &[1e-3, 2e-3, 3e-3]).unwrap();
        src.joints[1] = JointProgram::analog(4.5);
        let mut dst = older;
        copy_answer(&mut dst, &src, 2);
        let scalars = |c: &Command| {
            (
                c.header,
                c.leg,
                c.n_joints,
                c.answers_seq,
                (c.sample_first_ns, c.sample_period_ns),
                (c.sample_count, c.sample_measure),
            )
        };
        assert_eq!(scalars(&dst), scalars(&src));
        for j in 0..2 {
            let (d, s) = (&dst.joints[j], &src.joints[j]);
            assert_eq!(
                (d.action, d.initial_on, d.n_toggles),
                (s.action, s.initial_on, s.n_toggles)
            );
            assert_eq!(d.volts.to_bits(), s.volts.to_bits());
            assert_eq!(d.toggles(), s.toggles(), "joint {j}");
        }
        // Beyond the used parts the slot keeps what it had: nothing reads it.
        assert_eq!(dst.joints[2], older.joints[2]);
        assert_eq!(dst.joints[0].toggles_s[3], 0.25);
    }
}
