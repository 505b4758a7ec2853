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
//! * Between rendezvous the plant integrates on its own, exactly through every switching
//!   instant (see [`crate::drive`]).
//! * At a rendezvous `t` the plant first integrates every joint up to `t`, then publishes, in
//!   leg order, one [`Observation`] for each leg due at `t`, and **does not advance until every
//!   such leg has answered for exactly that instant**: the [`Command`]'s `t_ns` must equal `t`
//!   and its `answers_seq` the observation's sequence number, or the run fails naming the leg.
//! * Answers are applied in leg order, whatever order they arrived in. Together with seeded
//!   per-leg noise streams this makes every result independent of process scheduling: the
//!   trajectory hash covers every rendezvous, observation and applied command, in order.
//! * Waiting uses the wall clock for liveness only (a peer silent past the timeout is an
//!   error); it never changes what is computed.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use ipc_types::hash::TrajectoryHasher;
use ipc_types::transport::{Bell, Doorbell, InStream, OutStream, TransportError, WaitMode, idle};
use ipc_types::{
    Command, EndOfRun, Header, MAX_JOINTS_PER_LEG, Observation, ObservationKind, PowerBatch,
};

use crate::bank::PlantBody;
use crate::disturbance::Disturbance;
use crate::drive::JointDrive;
use crate::truth::{PowerTruth, Truth};
use models::noise::{NoiseScale, SensorNoise};

/// The plant's ends of every stream.
pub struct PlantPorts {
    /// Per leg.
    pub observations: Vec<OutStream<Observation>>,
    /// Per leg.
    pub commands: Vec<InStream<Command>>,
    /// Per controller process; `leg_host[leg]` indexes it.
    pub controller_bells: Vec<Box<dyn Bell>>,
    pub leg_host: Vec<usize>,
    pub doorbell: Box<dyn Doorbell>,
    pub power: OutStream<PowerBatch>,
    pub end: OutStream<EndOfRun>,
    pub monitor_bell: Box<dyn Bell>,
    /// Runtime injections (`piezogait inject`), multi-process runs only.
    pub inject: Option<Box<dyn ipc_types::transport::RawReceiver<ipc_types::Inject>>>,
    /// Rung after each injection taken.
    pub inject_ack: Option<Box<dyn Bell>>,
    /// Rung for an injection the plant refused.
    pub inject_reject: Option<Box<dyn Bell>>,
}

/// When iterations happen and how long the run lasts.
#[derive(Debug, Clone)]
pub struct Timeline {
    /// Leg step iterations per leg.
    pub iterations: u64,
    /// Iteration period (1 / stepping rate), ns.
    pub period_ns: u64,
    /// Start of leg `i`'s first iteration, ns (gait phase offsets; 0 for single joints).
    pub leg_offset_ns: Vec<u64>,
    /// Reset each joint to rest at each iteration start (3.8).
    pub reset_each_iteration: bool,
    /// Ground-truth probe: record every joint's noise-free output this long after each
    /// iteration start. Not a measurement: no rendezvous, no sensing energy, nothing a
    /// controller sees; it lets reports judge a run whose sensing is off.
    pub truth_probe_ns: Option<u64>,
    /// Disturbances, each applied at the first rendezvous at or after its time.
    pub disturbances: Vec<crate::disturbance::ScheduledDisturbance>,
}

/// What the plant reports at the end.
#[derive(Debug, Clone)]
pub struct PlantReport {
    pub sim_time_ns: u64,
    pub rendezvous: u64,
    pub trajectory_hash: (u64, u64),
    /// Messages sent or received per stream name.
    pub messages: BTreeMap<String, u64>,
    /// Publish-to-answer wall time per rendezvous, ns.
    pub round_trip_ns: Histogram<u64>,
    pub truth: Truth,
    /// Mass the robot moved (kg), for the cost of transport.
    pub mass_kg: Option<f64>,
    /// Iteration period and each leg's first iteration start (ns): iteration k of leg l
    /// starts at `leg_offset_ns[l] + (k − 1)·period_ns`, which places events (disturbances)
    /// in iterations.
    pub period_ns: u64,
    pub leg_offset_ns: Vec<u64>,
    /// Wall time of the rendezvous loop (ns) and the physics steps it took: performance
    /// reporting only, never part of the results.
    pub loop_wall_ns: u64,
    pub physics_steps: Option<u64>,
    /// Paced mode's report (None when not paced).
    pub pacing: Option<crate::pacer::PacingReport>,
}

#[derive(Debug, Clone, Copy)]
struct LegClock {
    iteration: u64,
    iter_start_ns: u64,
    first_ns: u64,
    period_ns: u64,
    count: u32,
    measure: bool,
    next_sample: u32,
    probed: bool,
    done: bool,
}

/// The plant side of the lockstep, generic over the physics.
pub struct Lockstep<B: PlantBody> {
    body: B,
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
    /// Scratch for `advance_to` (nothing allocates per rendezvous).
    horizons: Vec<u64>,
    /// Paced mode: rendezvous held to the wall clock (results unchanged).
    pacer: Option<crate::pacer::Pacer>,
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

impl<B: PlantBody> Lockstep<B> {
    pub fn new(
        body: B,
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
        let clocks = vec![
            LegClock {
                iteration: 0,
                iter_start_ns: 0,
                first_ns: 0,
                period_ns: 0,
                count: 0,
                measure: true,
                next_sample: 0,
                probed: false,
                done: false,
            };
            legs
        ];
        Lockstep {
            truth: PowerTruth::new(),
            body,
            drives,
            noise,
            noise_scale: NoiseScale::Fixed,
            timeline,
            wait,
            timeout,
            clocks,
            hasher: TrajectoryHasher::default(),
            now_ns: 0,
            rendezvous: 0,
            next_disturbance: 0,
            horizons: Vec::with_capacity(legs),
            pacer: None,
        }
    }

    /// Paces rendezvous to the wall clock at `factor` simulated seconds per second.
    pub fn with_pacing(mut self, factor: Option<f64>) -> Self {
        self.pacer = factor.map(crate::pacer::Pacer::new);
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

    fn end_ns(&self, leg: usize) -> u64 {
        self.timeline.leg_offset_ns[leg] + self.timeline.iterations * self.timeline.period_ns
    }

    /// The next rendezvous of `leg` and its kind.
    fn next_of(&self, leg: usize) -> Option<(u64, ObservationKind)> {
        let c = &self.clocks[leg];
        if c.done {
            return None;
        }
        let next_iter = if c.iteration == 0 {
            self.timeline.leg_offset_ns[leg]
        } else {
            c.iter_start_ns + self.timeline.period_ns
        };
        if c.iteration > 0 && c.next_sample < c.count {
            let t = c.iter_start_ns + c.first_ns + u64::from(c.next_sample) * c.period_ns;
            if t < next_iter {
                let kind = if c.measure {
                    ObservationKind::Sample
                } else {
                    ObservationKind::Tick
                };
                return Some((t, kind));
            }
        }
        if next_iter >= self.end_ns(leg) && c.iteration > 0 {
            Some((self.end_ns(leg), ObservationKind::Shutdown))
        } else {
            Some((next_iter, ObservationKind::IterationStart))
        }
    }

    /// The pending ground-truth probe of `leg`, if any.
    fn probe_of(&self, leg: usize) -> Option<u64> {
        let c = &self.clocks[leg];
        let p = self.timeline.truth_probe_ns?;
        (c.iteration > 0 && !c.probed && !c.done && p < self.timeline.period_ns)
            .then_some(c.iter_start_ns + p)
    }

    /// Takes every probe due at or before the next rendezvous `t`.
    fn take_probes(&mut self, t: u64) {
        let legs = self.body.legs();
        while let Some(tp) = (0..legs)
            .filter_map(|l| self.probe_of(l))
            .filter(|&tp| tp <= t)
            .min()
        {
            self.advance_to(tp);
            for leg in 0..legs {
                if self.probe_of(leg) == Some(tp) {
                    let y = (0..self.body.joints_per_leg())
                        .map(|j| self.body.output(leg, j))
                        .collect();
                    self.truth.probe(leg, self.clocks[leg].iteration, tp, y);
                    self.clocks[leg].probed = true;
                }
            }
        }
    }

    /// Applies every scheduled disturbance due by rendezvous `t` (in schedule order), logs it
    /// with `t` and hashes it.
    fn apply_disturbances(&mut self, t: u64) -> Result<(), LockstepError> {
        while let Some(&s) = self.timeline.disturbances.get(self.next_disturbance) {
            if (s.t_s * 1e9).round() as u64 > t {
                break;
            }
            let (index, d) = (self.next_disturbance, s.what);
            self.body
                .disturb(&d)
                .map_err(|detail| LockstepError::Disturbance {
                    index,
                    kind: d.kind(),
                    t_ns: t,
                    detail,
                })?;
            self.hasher.u64(t);
            self.hasher.f64s(&d.hash_words());
            self.truth.disturbance(t, d);
            self.next_disturbance += 1;
        }
        Ok(())
    }

    /// Applies what `piezogait inject` sent since the last rendezvous, at this one, logged
    /// and hashed exactly as a scheduled disturbance (so `replay` reproduces the run). A
    /// malformed injection is reported and ignored: it must not end a run.
    fn apply_injections(&mut self, ports: &mut PlantPorts, t: u64) {
        let Some(rx) = ports.inject.as_mut() else {
            return;
        };
        // Injectors come and go: pick up new ones now and then (their arrival time is not
        // reproducible anyway; the log is what replay uses).
        if self.rendezvous.is_multiple_of(16) {
            let _ = rx.connect();
        }
        while let Ok(Some(m)) = rx.try_recv() {
            let applied = match self.check_injection(&m) {
                Ok(d) => match self.body.disturb(&d) {
                    Ok(()) => {
                        self.hasher.u64(t);
                        self.hasher.f64s(&d.hash_words());
                        self.truth.disturbance(t, d);
                        true
                    }
                    Err(e) => {
                        eprintln!("piezogait-plant: refused an injection: {e}");
                        false
                    }
                },
                Err(e) => {
                    eprintln!("piezogait-plant: refused an injection: {e}");
                    false
                }
            };
            let bell = if applied {
                ports.inject_ack.as_mut()
            } else {
                ports.inject_reject.as_mut()
            };
            if let Some(b) = bell {
                let _ = b.ring();
            }
        }
    }

    /// An injection as a disturbance valid for this run, or why not.
    fn check_injection(&self, m: &ipc_types::Inject) -> Result<Disturbance, String> {
        let d = Disturbance::from_inject(m).map_err(|e| e.to_string())?;
        d.validate("", self.body.legs())
            .map_err(|e| format!("{}: {e}", d.kind()))?;
        Ok(d)
    }

    /// Runs the whole scenario.
    pub fn run(mut self, ports: &mut PlantPorts) -> Result<PlantReport, LockstepError> {
        let legs = self.body.legs();
        let mut rtt = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3)
            .expect("valid histogram bounds");
        let mut due: Vec<(usize, ObservationKind)> = Vec::with_capacity(legs);
        let loop_started = Instant::now();
        while let Some(t) = (0..legs)
            .filter_map(|l| self.next_of(l))
            .map(|(t, _)| t)
            .min()
        {
            self.take_probes(t);
            self.advance_to(t);
            self.apply_disturbances(t)?;
            self.apply_injections(ports, t);
            if let Some(s) = self.body.body_state() {
                // The body's pose enters the hash: rapier must be bit-identical too.
                self.hasher.f64s(&s);
                self.truth.body(t, s);
            }
            due.clear();
            due.extend(
                (0..legs).filter_map(|l| self.next_of(l).filter(|n| n.0 == t).map(|n| (l, n.1))),
            );
            self.advance_to(t);
            if let Some(p) = &mut self.pacer {
                p.pace(t);
            }
            self.rendezvous += 1;
            let mut pending = Vec::with_capacity(due.len());
            for &(leg, kind) in &due {
                let obs = self.observe(leg, kind, t);
                let seq = ports.observations[leg].send(obs)?;
                pending.push((leg, kind, seq, Instant::now()));
            }
            self.flush_power(ports, false)?;
            // Spinning peers poll; only sleepers need a wake-up (a syscall per ring).
            let ring = self.wait == WaitMode::Blocking;
            for &(leg, ..) in pending.iter().filter(|_| ring) {
                ports.controller_bells[ports.leg_host[leg]]
                    .ring()
                    .map_err(|detail| TransportError::Io {
                        stream: format!("controller wake of leg {leg}"),
                        detail,
                    })?;
            }
            let answers = self.collect(ports, &pending, t, &mut rtt)?;
            for (leg, kind, cmd) in answers {
                self.apply(leg, kind, t, &cmd)?;
            }
        }
        self.finish(ports, rtt, loop_started.elapsed())
    }

    /// Until when a leg's state can still be observed in its current iteration: its last
    /// sample and its truth probe. With resets (3.8) nothing after that matters.
    fn horizon(&self, leg: usize) -> u64 {
        if !self.timeline.reset_each_iteration {
            return u64::MAX;
        }
        let c = &self.clocks[leg];
        if c.iteration == 0 {
            return 0;
        }
        let last_sample = (c.count > 0)
            .then(|| c.iter_start_ns + c.first_ns + u64::from(c.count - 1) * c.period_ns);
        let probe = self.timeline.truth_probe_ns.map(|p| c.iter_start_ns + p);
        last_sample.max(probe).unwrap_or(c.iter_start_ns)
    }

    fn advance_to(&mut self, t: u64) {
        let from = self.now_ns;
        if t > from {
            let mut horizons = std::mem::take(&mut self.horizons);
            horizons.clear();
            horizons.extend((0..self.body.legs()).map(|l| self.horizon(l)));
            let (truth, hasher) = (&mut self.truth, &mut self.hasher);
            let jpl = self.body.joints_per_leg();
            self.body
                .advance(from, t, &mut self.drives, &horizons, &mut |i, e| {
                    hash_drive_event(hasher, i, &e);
                    truth.drive(i / jpl, i % jpl, e)
                });
            self.now_ns = t;
            self.horizons = horizons;
        }
    }

    fn observe(&mut self, leg: usize, kind: ObservationKind, t: u64) -> Observation {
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
                // One sample per iteration: the sensing circuit runs over the time up to it.
                let period_ns = if c.count > 1 { c.period_ns } else { c.first_ns };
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
        let h = &mut self.hasher;
        h.u64(t);
        h.u32(leg as u32);
        h.u32(kind as u32);
        h.u64(iteration);
        h.u32(index);
        h.f64s(&y[..jpl]);
        obs
    }

    /// Waits until every pending leg answered for `t`; returns the answers in leg order.
    fn collect(
        &mut self,
        ports: &mut PlantPorts,
        pending: &[(usize, ObservationKind, u64, Instant)],
        t: u64,
        rtt: &mut Histogram<u64>,
    ) -> Result<Vec<(usize, ObservationKind, Command)>, LockstepError> {
        let mut got: Vec<Option<Command>> = vec![None; pending.len()];
        let mut left = pending.len();
        let start = Instant::now();
        while left > 0 {
            for (slot, &(leg, _, seq, sent_at)) in got.iter_mut().zip(pending) {
                if slot.is_some() {
                    continue;
                }
                if let Some(cmd) = ports.commands[leg].try_recv()? {
                    rtt.saturating_record(sent_at.elapsed().as_nanos() as u64);
                    check_answer(leg, t, seq, &cmd)?;
                    *slot = Some(cmd);
                    left -= 1;
                }
            }
            if left == 0 {
                break;
            }
            let waited = start.elapsed();
            if waited > self.timeout {
                let legs = got
                    .iter()
                    .zip(pending)
                    .filter(|(g, _)| g.is_none())
                    .map(|(_, p)| p.0)
                    .collect();
                return Err(LockstepError::NoAnswer {
                    legs,
                    t_ns: t,
                    timeout: self.timeout,
                });
            }
            idle(
                ports.doorbell.as_mut(),
                self.wait,
                self.timeout - waited,
                "plant wake",
            )?;
        }
        Ok(pending
            .iter()
            .zip(got)
            .map(|(p, c)| (p.0, p.1, c.expect("all answered")))
            .collect())
    }

    fn apply(
        &mut self,
        leg: usize,
        kind: ObservationKind,
        t: u64,
        cmd: &Command,
    ) -> Result<(), LockstepError> {
        let jpl = self.body.joints_per_leg();
        let h = &mut self.hasher;
        for (j, p) in cmd.joints.iter().enumerate().take(jpl) {
            h.u32(p.action);
            h.u32(p.initial_on);
            h.f64s(p.toggles());
            h.f64(p.volts);
            let event = self.drives[leg * jpl + j].apply(t, p).map_err(|detail| {
                LockstepError::Protocol {
                    leg,
                    detail: format!("joint {j}: {detail}"),
                }
            })?;
            if let Some(e) = event {
                hash_drive_event(h, leg * jpl + j, &e);
                self.truth.drive(leg, j, e);
            }
        }
        match kind {
            ObservationKind::IterationStart => self.start_iteration(leg, t, cmd),
            ObservationKind::Shutdown => {
                self.clocks[leg].done = true;
                Ok(())
            }
            ObservationKind::Sample | ObservationKind::Tick => Ok(()),
        }
    }

    fn start_iteration(&mut self, leg: usize, t: u64, cmd: &Command) -> Result<(), LockstepError> {
        let (first, period, count) = (cmd.sample_first_ns, cmd.sample_period_ns, cmd.sample_count);
        let h = &mut self.hasher;
        h.u64(first);
        h.u64(period);
        h.u32(count);
        h.u32(cmd.sample_measure);
        if count > 0 {
            let last = first + u64::from(count - 1) * period;
            if (count > 1 && period == 0) || last >= self.timeline.period_ns {
                return Err(LockstepError::Protocol {
                    leg,
                    detail: format!(
                        "sample plan (first {first} ns, period {period} ns, count {count}) must \
                         lie inside the iteration [0, {}) ns with a period > 0",
                        self.timeline.period_ns
                    ),
                });
            }
        }
        let c = &mut self.clocks[leg];
        *c = LegClock {
            iteration: c.iteration + 1,
            iter_start_ns: t,
            first_ns: first,
            period_ns: period,
            count,
            measure: cmd.sample_measure != 0,
            next_sample: 0,
            probed: false,
            done: false,
        };
        Ok(())
    }

    fn flush_power(&mut self, ports: &mut PlantPorts, all: bool) -> Result<(), LockstepError> {
        let mut sent = false;
        while let Some(batch) = self.truth.take_batch(self.now_ns, all) {
            ports.power.send(batch)?;
            sent = true;
        }
        if sent {
            ports
                .monitor_bell
                .ring()
                .map_err(|detail| TransportError::Io {
                    stream: "monitor wake".into(),
                    detail,
                })?;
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
        let end = EndOfRun {
            header: Header::at(self.now_ns),
            power_batches: ports.power.sent(),
            power_events: self.truth.events_sent(),
            rendezvous: self.rendezvous,
            hash_lo: lo,
            hash_hi: hi,
        };
        ports.end.send(end)?;
        ports
            .monitor_bell
            .ring()
            .map_err(|detail| TransportError::Io {
                stream: "monitor wake".into(),
                detail,
            })?;
        let mut messages = BTreeMap::new();
        for s in &ports.observations {
            messages.insert(s.name().to_owned(), s.sent());
        }
        for s in &ports.commands {
            messages.insert(s.name().to_owned(), s.received());
        }
        messages.insert(ports.power.name().to_owned(), ports.power.sent());
        messages.insert(ports.end.name().to_owned(), ports.end.sent());
        Ok(PlantReport {
            sim_time_ns: self.now_ns,
            rendezvous: self.rendezvous,
            trajectory_hash: (lo, hi),
            messages,
            round_trip_ns: rtt,
            mass_kg: self.body.mass_kg(),
            period_ns: self.timeline.period_ns,
            loop_wall_ns: loop_wall.as_nanos() as u64,
            physics_steps: self.body.physics_steps(),
            pacing: self.pacer.as_ref().map(|p| p.report()),
            leg_offset_ns: self.timeline.leg_offset_ns.clone(),
            truth: self.truth.into_truth(),
        })
    }
}

/// Every input edge and analog update the plant applied enters the trajectory hash.
fn hash_drive_event(h: &mut TrajectoryHasher, joint_index: usize, e: &crate::drive::DriveEvent) {
    use crate::drive::DriveEvent;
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

fn check_answer(leg: usize, t: u64, seq: u64, cmd: &Command) -> Result<(), LockstepError> {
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
