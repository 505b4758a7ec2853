//! The lockstep barrier: the one place where simulation time advances.
//!
//! # Contract
//!
//! * **The plant owns simulation time**, in integer nanoseconds since the run started.
//!   Controllers never read a clock.
//! * A **rendezvous** is a simulation instant at which some leg's controller must see a
//!   measurement or must supply its next command: the start of a leg step iteration
//!   ([`ObservationKind::IterationStart`]), a sample instant the controller asked for
//!   ([`ObservationKind::Sample`]), or the end of the run ([`ObservationKind::Shutdown`]).
//!   When each leg's next one falls is the [`Timeline`]'s business.
//! * Between rendezvous the plant integrates on its own, exactly through every switching
//!   instant (see [`crate::drive`]).
//! * At a rendezvous `t` the plant first integrates every joint up to `t` (taking any truth
//!   probe on the way), applies the disturbances due (scheduled, then injected:
//!   [`crate::inject`]), then publishes, in leg order, one
//!   [`Observation`](ipc_types::Observation) for each leg due at `t`, and **does not advance
//!   until every such leg has answered for exactly that instant**:
//!   the [`Command`]'s `t_ns` must equal `t` and its `answers_seq` the observation's sequence
//!   number, or the run fails naming the leg.
//! * Answers are applied in leg order, whatever order they arrived in. Together with seeded
//!   per-leg noise streams this makes every result independent of process scheduling: the
//!   trajectory hash covers every rendezvous, observation and applied command, in order.
//! * Waiting uses the wall clock for liveness only (a peer silent past the timeout is an
//!   error); it never changes what is computed.
//!
//! * A program takes effect at the rendezvous that delivered it unless the controller has a
//!   latency (`controller.latency_s`): then it may take effect later, its whole schedule
//!   shifted, the previous program applying until then. The rule is in `latency.rs`
//!   ([`latency::LatencyRule`]); without a latency it changes nothing.
//!
//! The loop is here; what a rendezvous does to one leg (its observation, the application of
//! its answer, the hashing of both) is in `leg.rs`.
//!
//! # Allocation
//!
//! The rendezvous loop allocates nothing itself: the legs due, the pending answers and the
//! answers received live in scratch buffers the [`Lockstep`] owns, sized at construction
//! (`tests/allocations.rs` counts). The truth records ([`crate::truth`]: every edge, sample,
//! probe and body pose) go to their CSV files as they happen, through buffered writers, and
//! only running aggregates stay ([`crate::truth::TruthTally`]), so memory does not grow with
//! the run's length either. What does allocate, outside this claim: a disturbance's entry in
//! the tally; the injection service connecting a new injector; rapier 0.36's own step, which
//! takes and rebuilds a few small buffers every step (its joint island events — the exact
//! coupling touches every moving joint's motor each step —, the joint set's candidates, the
//! staged solver's cursors: measured with a counting allocator on idle 2-, 6- and 12-leg
//! robots, 3.0, 4.0 and 1.1 allocations per physics step, none in piezogait's code). The
//! [`JointBank`](crate::bank::JointBank) allocates nothing per rendezvous or iteration (its
//! states are reset in place), which the allocation test counts too, beside a physics-free
//! body.

pub mod latency;
mod leg;

use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use ipc_types::hash::TrajectoryHasher;
use ipc_types::transport::{Patience, TransportError, WaitMode, monitor_ring_due, ring};
use ipc_types::{Command, EndOfRun, Header, MAX_JOINTS_PER_LEG, ObservationKind};

use crate::bank::PlantBody;
use crate::disturbance::Disturbance;
use crate::drive::JointDrive;
use crate::ports::PlantPorts;
use crate::report::PlantReport;
use crate::timeline::{LegClock, Timeline};
use crate::truth::{PowerTruth, TruthRecords};
use models::noise::{NoiseScale, SensorNoise};

/// An observation published at the current rendezvous and not yet answered.
#[derive(Debug, Clone, Copy)]
struct Pending {
    leg: usize,
    kind: ObservationKind,
    seq: u64,
    sent_at: Instant,
}

/// The plant side of the lockstep, over any physics (`B` may be `dyn PlantBody + Send`).
pub struct Lockstep<B: PlantBody + ?Sized> {
    body: Box<B>,
    drives: Vec<JointDrive>,
    noise: Vec<SensorNoise>,
    noise_scale: NoiseScale,
    timeline: Timeline,
    wait: WaitMode,
    timeout: Duration,
    clocks: Vec<LegClock>,
    hasher: TrajectoryHasher,
    truth: PowerTruth,
    now_ns: u64,
    rendezvous: u64,
    next_disturbance: usize,
    /// Paced mode: rendezvous held to the wall clock (results unchanged).
    pacer: Option<crate::pacer::Pacer>,
    /// When received programs take effect (`latency.rs`).
    latency: latency::LatencyRule,
    /// Scratch, one slot per leg, reused at every rendezvous (see the module doc).
    horizons: Vec<u64>,
    pending: Vec<Pending>,
    /// `answers[i]` answers `pending[i]` once `answered[i]`; only the parts a command uses are
    /// copied in (`leg::copy_answer`).
    answers: Vec<Command>,
    answered: Vec<bool>,
    /// The monitor is due a ring for the power batches sent at this rendezvous: it gets it
    /// once every answer is in (its wake-up is a syscall, and on 2 cores the monitor then
    /// runs in a spinning peer's place: off the round trip, not inside it).
    monitor_unrung: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("leg {leg}: {detail}")]
    Protocol { leg: usize, detail: String },
    #[error("disturbance {index} ({kind}) at t = {t_ns} ns: {detail}")]
    Disturbance {
        index: usize,
        kind: &'static str,
        t_ns: u64,
        detail: String,
    },
    #[error(transparent)]
    Record(#[from] ipc_types::record::WriteError),
    #[error(
        "no answer from legs {legs:?} to the rendezvous at t = {t_ns} ns within {timeout:?} \
         (their controller process hung or died)"
    )]
    NoAnswer {
        legs: Vec<usize>,
        t_ns: u64,
        timeout: Duration,
    },
}

impl<B: PlantBody + ?Sized> Lockstep<B> {
    pub fn new(
        body: Box<B>,
        noise: Vec<SensorNoise>,
        timeline: Timeline,
        wait: WaitMode,
        timeout: Duration,
    ) -> Self {
        let (legs, jpl) = (body.legs(), body.joints_per_leg());
        assert_eq!(noise.len(), legs * jpl);
        assert_eq!(timeline.leg_offset_ns.len(), legs);
        let drives = (0..legs * jpl)
            .map(|i| JointDrive::new(body.u_max_v(i / jpl, i % jpl)))
            .collect();
        Lockstep {
            truth: PowerTruth::new(legs, Box::new(crate::truth::Discard)),
            body,
            drives,
            noise,
            noise_scale: NoiseScale::Fixed,
            timeline,
            wait,
            timeout,
            clocks: vec![LegClock::START; legs],
            hasher: TrajectoryHasher::default(),
            now_ns: 0,
            rendezvous: 0,
            next_disturbance: 0,
            pacer: None,
            latency: latency::LatencyRule::new(0, legs, jpl, &[]),
            horizons: vec![0; legs],
            pending: Vec::with_capacity(legs),
            answers: vec![Command::keep(0, 0, 0, 0); legs],
            answered: vec![false; legs],
            monitor_unrung: false,
        }
    }

    /// Paces rendezvous to the wall clock at `factor` simulated seconds per second.
    pub fn with_pacing(mut self, factor: Option<f64>) -> Self {
        self.pacer = factor.map(crate::pacer::Pacer::new);
        self
    }

    /// Where the records go as they happen (default: nowhere); e.g. the run's CSV files
    /// ([`crate::output::CsvRecords`]).
    pub fn with_records(mut self, records: Box<dyn TruthRecords>) -> Self {
        self.truth = PowerTruth::new(self.clocks.len(), records);
        self
    }

    /// The body's `frames.csv` header if it records frames for viewers.
    pub fn frame_header(&self) -> Option<String> {
        self.body.frame_header()
    }

    /// Controller latency per joint slot (`per_joint[j]` for joint j of every leg), jitter
    /// drawn from run seed `seed` (see `latency.rs`).
    pub fn with_latency(mut self, seed: u64, per_joint: &[latency::LatencySpec]) -> Self {
        let (legs, jpl) = (self.body.legs(), self.body.joints_per_leg());
        self.latency = latency::LatencyRule::new(seed, legs, jpl, per_joint);
        self
    }

    /// Measurement noise from the sensing circuit model instead of a fixed σ.
    pub fn with_noise_scale(mut self, scale: NoiseScale) -> Self {
        self.noise_scale = scale;
        self
    }

    pub fn body(&self) -> &B {
        &self.body
    }

    /// The next rendezvous of `leg` and its kind.
    fn next_of(&self, leg: usize) -> Option<(u64, ObservationKind)> {
        self.timeline.next_rendezvous(leg, &self.clocks[leg])
    }

    /// The earliest pending truth probe of any leg, if it falls at or before `t`.
    fn next_probe(&self, t: u64) -> Option<u64> {
        self.clocks
            .iter()
            .filter_map(|c| self.timeline.probe_due(c))
            .filter(|&tp| tp <= t)
            .min()
    }

    /// Takes every probe due at or before the next rendezvous `t`.
    fn take_probes(&mut self, t: u64) {
        while let Some(tp) = self.next_probe(t) {
            self.advance_to(tp);
            for leg in 0..self.clocks.len() {
                if self.timeline.probe_due(&self.clocks[leg]) == Some(tp) {
                    let mut y = [f64::NAN; MAX_JOINTS_PER_LEG];
                    let n = self.body.joints_per_leg();
                    for (j, yj) in y.iter_mut().enumerate().take(n) {
                        *yj = self.body.output(leg, j);
                    }
                    self.truth
                        .probe(leg, self.clocks[leg].iteration, tp, &y[..n]);
                    self.clocks[leg].probed = true;
                }
            }
        }
    }

    /// Applies `d` at rendezvous `t`: to the body, into the hash and the log. Scheduled and
    /// injected disturbances alike.
    fn disturb(&mut self, t: u64, d: Disturbance) -> Result<(), String> {
        self.body.disturb(&d)?;
        self.hasher.u64(t);
        self.hasher.f64s(&d.hash_words());
        self.truth.disturbance(t, d);
        Ok(())
    }

    /// Applies every scheduled disturbance due by rendezvous `t`, in schedule order.
    fn apply_disturbances(&mut self, t: u64) -> Result<(), LockstepError> {
        while let Some(&s) = self.timeline.disturbances.get(self.next_disturbance) {
            if (s.t_s * 1e9).round() as u64 > t {
                break;
            }
            let index = self.next_disturbance;
            self.disturb(t, s.what)
                .map_err(|detail| LockstepError::Disturbance {
                    index,
                    kind: s.what.kind(),
                    t_ns: t,
                    detail,
                })?;
            self.next_disturbance += 1;
        }
        Ok(())
    }

    /// Applies what `piezogait inject` sent since the last rendezvous, at this one.
    fn apply_injections(&mut self, ports: &mut PlantPorts, t: u64) {
        if let Some(inject) = ports.inject.as_mut() {
            let (legs, rendezvous) = (self.body.legs(), self.rendezvous);
            inject.take(legs, (t, rendezvous), |d| self.disturb(t, d));
        }
    }

    /// Runs the whole scenario.
    pub fn run(mut self, ports: &mut PlantPorts) -> Result<PlantReport, LockstepError> {
        let legs = self.clocks.len();
        let mut rtt = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3)
            .expect("valid histogram bounds");
        let loop_started = Instant::now();
        while let Some(t) = (0..legs).filter_map(|l| self.next_of(l)).map(|n| n.0).min() {
            self.apply_delayed(t)?;
            self.take_probes(t);
            self.advance_to(t);
            self.apply_disturbances(t)?;
            self.apply_injections(ports, t);
            if let Some(s) = self.body.body_state() {
                // The body's pose enters the hash: rapier must be bit-identical too.
                self.hasher.f64s(&s);
                // The mass now (a payload lands at a rendezvous): the cost of transport's.
                let mass = self.body.mass_kg().unwrap_or(f64::NAN);
                self.truth.body(t, s, mass);
            }
            if let Some(p) = &mut self.pacer {
                p.pace(t);
            }
            self.rendezvous += 1;
            self.publish(ports, t)?;
            self.flush_power(ports, false)?;
            // Spinning peers poll; only sleepers need a wake-up (a syscall per ring).
            if self.wait == WaitMode::Blocking {
                for p in &self.pending {
                    let bell = ports.controller_bells[ports.leg_host[p.leg]].as_mut();
                    ring(bell, "controller wake")?;
                }
            }
            self.collect(ports, t, &mut rtt)?;
            if std::mem::take(&mut self.monitor_unrung) {
                ring(ports.monitor_bell.as_mut(), "monitor wake")?;
            }
            // Taken out (a move, no allocation) so `apply` can borrow `self`.
            let answers = std::mem::take(&mut self.answers);
            for (i, cmd) in answers.iter().enumerate().take(self.pending.len()) {
                let p = self.pending[i];
                self.apply(p.leg, p.kind, t, cmd)?;
            }
            self.answers = answers;
            if self.truth.failed() {
                // A record could not be written (a full disk): stop, naming the file.
                self.truth.finish()?;
            }
        }
        self.finish(ports, rtt, loop_started.elapsed())
    }

    /// Publishes, in leg order, the observation of every leg due at `t`.
    fn publish(&mut self, ports: &mut PlantPorts, t: u64) -> Result<(), LockstepError> {
        self.pending.clear();
        for leg in 0..self.clocks.len() {
            let Some((_, kind)) = self.next_of(leg).filter(|n| n.0 == t) else {
                continue;
            };
            let obs = self.observe(leg, kind, t);
            let seq = ports.observations[leg].send(obs)?;
            self.pending.push(Pending {
                leg,
                kind,
                seq,
                sent_at: Instant::now(),
            });
        }
        Ok(())
    }

    fn advance_to(&mut self, t: u64) {
        let from = self.now_ns;
        if t > from {
            for (h, c) in self.horizons.iter_mut().zip(&self.clocks) {
                *h = self.timeline.horizon(c);
            }
            let (truth, hasher) = (&mut self.truth, &mut self.hasher);
            let jpl = self.body.joints_per_leg();
            self.body
                .advance(from, t, &mut self.drives, &self.horizons, &mut |i, e| {
                    leg::hash_drive_event(hasher, i, &e);
                    truth.drive(i / jpl, i % jpl, e)
                });
            // Frames for viewers: written, never hashed.
            self.body.drain_frames(&mut |row| truth.frame(row));
            self.now_ns = t;
        }
    }

    /// Waits until every pending leg answered for `t`; the answers land in `self.answers`, in
    /// the order of `self.pending` (leg order).
    fn collect(
        &mut self,
        ports: &mut PlantPorts,
        t: u64,
        rtt: &mut Histogram<u64>,
    ) -> Result<(), LockstepError> {
        let n = self.pending.len();
        let jpl = self.body.joints_per_leg();
        self.answered[..n].fill(false);
        let mut left = n;
        let mut patience = Patience::new(self.wait, self.timeout);
        while left > 0 {
            let slots = self.answers.iter_mut().zip(&mut self.answered);
            for ((slot, answered), p) in slots.zip(&self.pending) {
                if *answered {
                    continue;
                }
                // Read where it lies: an empty poll copies nothing, an answer only its used
                // parts (a few of its 3.2 KB).
                let got = ports.commands[p.leg].try_recv_with(|cmd| {
                    leg::check_answer(p.leg, t, p.seq, cmd)?;
                    leg::copy_answer(slot, cmd, jpl);
                    Ok::<_, LockstepError>(())
                })?;
                if let Some(checked) = got {
                    checked?;
                    // The answer is in the plant's hands: the round trip ends here.
                    rtt.saturating_record(p.sent_at.elapsed().as_nanos() as u64);
                    *answered = true;
                    left -= 1;
                }
            }
            if left == 0 {
                break;
            }
            if patience
                .idle_or_expired(ports.doorbell.as_mut(), "plant wake")?
                .is_some()
            {
                let silent = self.answered.iter().zip(&self.pending);
                return Err(LockstepError::NoAnswer {
                    legs: silent.filter(|(a, _)| !**a).map(|(_, p)| p.leg).collect(),
                    t_ns: t,
                    timeout: self.timeout,
                });
            }
        }
        Ok(())
    }

    fn flush_power(&mut self, ports: &mut PlantPorts, all: bool) -> Result<(), LockstepError> {
        let before = ports.power.sent();
        while let Some(batch) = self.truth.take_batch(self.now_ns, all) {
            ports.power.send(batch)?;
        }
        // Rung every few batches (`MONITOR_RING_EVERY`): at a rendezvous once the answers are
        // in, at the end at once.
        self.monitor_unrung |= monitor_ring_due(before, ports.power.sent());
        if all {
            ring(ports.monitor_bell.as_mut(), "monitor wake")?;
            self.monitor_unrung = false;
        }
        Ok(())
    }

    fn finish(
        mut self,
        ports: &mut PlantPorts,
        rtt: Histogram<u64>,
        loop_wall: Duration,
    ) -> Result<PlantReport, LockstepError> {
        self.flush_power(ports, true)?;
        let (lo, hi) = self.hasher.digest();
        ports.end.send(EndOfRun {
            header: Header::at(self.now_ns),
            power_batches: ports.power.sent(),
            power_events: self.truth.events_sent(),
            rendezvous: self.rendezvous,
            hash_lo: lo,
            hash_hi: hi,
        })?;
        ring(ports.monitor_bell.as_mut(), "monitor wake")?;
        Ok(PlantReport {
            sim_time_ns: self.now_ns,
            rendezvous: self.rendezvous,
            trajectory_hash: (lo, hi),
            messages: ports.message_counts(),
            round_trip_ns: rtt,
            mass_kg: self.body.mass_kg(),
            period_ns: self.timeline.period_ns,
            loop_wall_ns: loop_wall.as_nanos() as u64,
            physics_steps: self.body.physics_steps(),
            pacing: self.pacer.as_ref().map(|p| p.report()),
            leg_offset_ns: self.timeline.leg_offset_ns.clone(),
            tally: self.truth.finish()?,
        })
    }
}
