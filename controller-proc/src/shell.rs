//! The controller side of the lockstep: answers each observation of the hosted legs with one
//! command for exactly that instant, by calling the legs' [`JointController`]s ([`run`]).
//! Transport agnostic: the same code runs in a controller process (iceoryx2) and in a thread
//! (`--in-process`, crossbeam).

use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use ipc_types::transport::{
    Bell, Doorbell, InStream, OutStream, Patience, TransportError, WaitMode, monitor_ring_due, ring,
};
use ipc_types::{
    Command, ControllerStatus, Header, JointProgram, MAX_JOINTS_PER_LEG, Observation,
    ObservationKind,
};

use controllers::api::{IterationReport, JointController, Program, SamplePlan};
use ipc_types::record::WriteError;

/// The two streams of one hosted leg.
pub struct LegPorts {
    pub leg: usize,
    pub observations: InStream<Observation>,
    pub commands: OutStream<Command>,
}

/// A controller host's ends of every stream.
pub struct HostPorts {
    /// The hosted legs, in leg order.
    pub legs: Vec<LegPorts>,
    pub doorbell: Box<dyn Doorbell>,
    pub plant_bell: Box<dyn Bell>,
    pub status: OutStream<ControllerStatus>,
    pub monitor_bell: Box<dyn Bell>,
}

/// Debug option: sleep a pseudo-random 0..=max before each answer, to prove the results do
/// not depend on timing. Seeded from the OS on purpose: it must not be reproducible.
#[derive(Debug, Clone, Copy)]
pub struct Jitter {
    pub max: Duration,
    state: u64,
}

impl Jitter {
    pub fn new(max: Duration) -> Self {
        use std::hash::{BuildHasher, Hasher};
        // RandomState is seeded by the OS per instance: different in every thread and run.
        let seed = std::collections::hash_map::RandomState::new()
            .build_hasher()
            .finish();
        Jitter {
            max,
            state: seed | 1,
        }
    }

    fn pause(&mut self) {
        // xorshift64: timing noise only, never part of a result.
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        let ns = self.state % (self.max.as_nanos() as u64 + 1);
        let until = Instant::now() + Duration::from_nanos(ns);
        while Instant::now() < until {
            std::hint::spin_loop();
        }
    }
}

/// One row of `iterations.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    pub leg: usize,
    pub joint: usize,
    pub controller: &'static str,
    /// What `report.cost` measures (its unit).
    pub cost_measure: controllers::api::CostMeasure,
    pub report: IterationReport,
    pub schedule_s: Vec<f64>,
    pub measurements: Vec<f64>,
    /// The estimate's schedule at the iteration's start ([`JointController::estimate_s`]).
    pub estimate_s: Vec<f64>,
}

/// Running aggregates of a leg's iteration records (joint 0, measurements of every joint):
/// what `controller-<p>.json` needs, of constant size (the records go to `iterations.csv` as
/// they happen: issue 16, defect 6).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LegTally {
    /// Iterations joint 0 reported.
    pub iterations: u64,
    /// Joint 0's error of the last iteration that measured.
    pub final_error: Option<f64>,
    /// The first iteration joint 0 reported converged.
    pub iterations_to_converge: Option<u64>,
    /// Switching instants of joint 0's last iteration.
    pub switches_last_iteration: usize,
    /// Measurements of every joint.
    pub measurements: u64,
}

impl LegTally {
    fn add(&mut self, r: &IterationRecord) {
        self.measurements += u64::from(r.report.measurements);
        if r.joint != 0 {
            return;
        }
        self.iterations += 1;
        if r.report.error.is_finite() {
            self.final_error = Some(r.report.error);
        }
        if r.report.converged && self.iterations_to_converge.is_none() {
            self.iterations_to_converge = Some(r.report.iteration);
        }
        self.switches_last_iteration = r.schedule_s.len();
    }
}

/// Where each iteration record goes as the iteration closes (e.g. `iterations-<p>.csv`).
pub type IterationSink<'a> = &'a mut dyn FnMut(&IterationRecord) -> Result<(), WriteError>;

/// What a host reports at the end, per hosted leg.
pub struct LegOutcome {
    pub leg: usize,
    pub controllers: Vec<&'static str>,
    pub tally: LegTally,
    pub compute_ns: Histogram<u64>,
    /// Gains of joint 0's controller, if model-based.
    pub gains: Option<controllers::api::Gains>,
    pub samples_last_iteration: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("leg {leg} joint {joint}: {detail}")]
    Controller {
        leg: usize,
        joint: usize,
        detail: String,
    },
    #[error("leg {leg}: {detail}")]
    Protocol { leg: usize, detail: String },
    #[error(transparent)]
    Record(#[from] WriteError),
}

/// A hosted leg's controllers and what the shell keeps of its run.
struct LegState {
    leg: usize,
    joints: Vec<Box<dyn JointController>>,
    measurements: Vec<Vec<f64>>,
    schedules: Vec<Vec<f64>>,
    estimates: Vec<Vec<f64>>,
    tally: LegTally,
    compute: Histogram<u64>,
    samples: u32,
    /// Per joint: whether it asked for this iteration's samples (a joint whose sensing is
    /// off shares the leg's rendezvous but is not handed the measurements).
    sampled: Vec<bool>,
    done: bool,
    /// Every answer starts as this one (`Command::keep` of the leg, time and sequence set
    /// when answering), copied straight into the loaned message.
    base: Command,
    /// The records of the iteration the last answer closed, reported once that answer is
    /// sent ([`LegState::report_closed`]): statuses, CSV rows and the monitor's wake-up are
    /// not on the plant's round trip.
    closed: Vec<IterationRecord>,
    /// When the iteration in `closed` closed (the statuses' time).
    closed_at_ns: u64,
}

/// Where a leg's iteration reports go: the monitor's status stream and its bell, and the
/// records' sink.
struct Reports<'a, 'b> {
    status: &'a mut OutStream<ControllerStatus>,
    monitor_bell: &'a mut Box<dyn Bell>,
    rows: IterationSink<'b>,
}

/// Answers the plant for the hosted legs (`joints[i]` are the controllers of `ports.legs[i]`)
/// until it shuts every one of them down, handing every iteration record to `rows`.
pub fn run(
    joints: Vec<Vec<Box<dyn JointController>>>,
    ports: &mut HostPorts,
    wait: WaitMode,
    timeout: Duration,
    mut jitter: Option<Jitter>,
    rows: IterationSink,
) -> Result<Vec<LegOutcome>, ShellError> {
    assert_eq!(
        joints.len(),
        ports.legs.len(),
        "one controller set per hosted leg"
    );
    let mut states: Vec<LegState> = ports
        .legs
        .iter()
        .zip(joints)
        .map(|(l, joints)| LegState::new(l.leg, joints))
        .collect();
    let HostPorts {
        legs,
        doorbell,
        plant_bell,
        status,
        monitor_bell,
    } = ports;
    let mut reports = Reports {
        status,
        monitor_bell,
        rows,
    };
    let mut patience = Patience::new(wait, timeout);
    while states.iter().any(|s| !s.done) {
        let mut progressed = false;
        for (lp, st) in legs.iter_mut().zip(states.iter_mut()) {
            if st.done {
                continue;
            }
            let Some(obs) = lp.observations.try_recv()? else {
                continue;
            };
            progressed = true;
            let base = st.base;
            // Answered in place, in the message that goes out (an iceoryx2 loan).
            lp.commands.send_with(&base, |cmd| {
                st.answer(&obs, cmd)?;
                if let Some(j) = jitter.as_mut() {
                    j.pause();
                }
                Ok::<_, ShellError>(())
            })?;
            // A spinning plant polls; only a sleeping one needs the syscall of a ring.
            if wait == WaitMode::Blocking {
                ring(plant_bell.as_mut(), "plant wake")?;
            }
            st.report_closed(&mut reports)?;
        }
        let what = "the plant's next observation";
        patience.after_pass(progressed, doorbell.as_mut(), what, "controller wake")?;
    }
    let mut fin = status_msg(0, 0, &IterationReport::default(), 0);
    fin.is_final = 1;
    fin.sent = reports.status.sent();
    reports.status.send(fin)?;
    let _ = reports.monitor_bell.ring();
    Ok(states.into_iter().map(LegState::outcome).collect())
}

impl LegState {
    fn new(leg: usize, joints: Vec<Box<dyn JointController>>) -> Self {
        let n = joints.len();
        LegState {
            leg,
            joints,
            measurements: vec![Vec::new(); n],
            schedules: vec![Vec::new(); n],
            estimates: vec![Vec::new(); n],
            tally: LegTally::default(),
            compute: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("bounds"),
            samples: 0,
            sampled: vec![false; n],
            done: false,
            base: Command::keep(leg as u32, n as u32, 0, 0),
            closed: Vec::with_capacity(n),
            closed_at_ns: 0,
        }
    }

    fn outcome(self) -> LegOutcome {
        LegOutcome {
            leg: self.leg,
            controllers: self.joints.iter().map(|c| c.kind()).collect(),
            gains: self.joints.first().and_then(|c| c.gains()),
            samples_last_iteration: self.samples,
            tally: self.tally,
            compute_ns: self.compute,
        }
    }

    fn controller_error(&self, joint: usize, detail: String) -> ShellError {
        ShellError::Controller {
            leg: self.leg,
            joint,
            detail,
        }
    }

    /// Writes the command answering `obs` into `cmd`, which holds [`LegState::base`].
    fn answer(&mut self, obs: &Observation, cmd: &mut Command) -> Result<(), ShellError> {
        let t = obs.header.t_ns;
        if obs.leg as usize != self.leg {
            return Err(ShellError::Protocol {
                leg: self.leg,
                detail: format!("observation names leg {}", obs.leg),
            });
        }
        // `base` with these two is `Command::keep(leg, joints, t, seq)`.
        cmd.header.t_ns = t;
        cmd.answers_seq = obs.header.seq;
        let kind = ObservationKind::from_u32(obs.kind).ok_or_else(|| ShellError::Protocol {
            leg: self.leg,
            detail: format!("unknown observation kind {}", obs.kind),
        })?;
        let mut started = Instant::now();
        match kind {
            ObservationKind::IterationStart => {
                if obs.iteration > 1 {
                    self.close_iteration(t);
                    // Reports are transport work, not controller compute.
                    started = Instant::now();
                }
                self.begin_iteration(obs.iteration, cmd)?;
            }
            ObservationKind::Sample | ObservationKind::Tick => {
                for (j, c) in self.joints.iter_mut().enumerate() {
                    if !self.sampled[j] {
                        continue;
                    }
                    let y = obs.y[j.min(MAX_JOINTS_PER_LEG - 1)];
                    if kind == ObservationKind::Sample {
                        self.measurements[j].push(y);
                    }
                    let p = c.on_sample(obs.sample_index, obs.offset_ns, y);
                    cmd.joints[j] = to_wire(&p).map_err(|detail| ShellError::Controller {
                        leg: self.leg,
                        joint: j,
                        detail,
                    })?;
                }
            }
            ObservationKind::Shutdown => {
                self.close_iteration(t);
                self.done = true;
            }
        }
        self.compute
            .saturating_record(started.elapsed().as_nanos().max(1) as u64);
        Ok(())
    }

    /// Every joint's program for iteration `iteration`, and the leg's shared sample plan.
    fn begin_iteration(&mut self, iteration: u64, cmd: &mut Command) -> Result<(), ShellError> {
        let mut plan: Option<SamplePlan> = None;
        for j in 0..self.joints.len() {
            let p = self.joints[j].begin_iteration(iteration);
            self.schedules[j] = self.joints[j].schedule_s();
            self.estimates[j] = self.joints[j].estimate_s();
            cmd.joints[j] = to_wire(&p.program).map_err(|d| self.controller_error(j, d))?;
            self.sampled[j] = p.samples.count > 0;
            let q = plan.unwrap_or(p.samples);
            plan = Some(q.shared_with(p.samples).ok_or_else(|| {
                self.controller_error(
                    j,
                    format!(
                        "sample plan {:?} differs from the other joints' {q:?}: the joints of \
                         one leg share one sensing schedule (a joint may ask for none)",
                        p.samples
                    ),
                )
            })?);
        }
        let plan = plan.unwrap_or(SamplePlan::NONE);
        cmd.sample_first_ns = plan.first_ns;
        cmd.sample_period_ns = plan.period_ns;
        cmd.sample_count = plan.count;
        cmd.sample_measure = u32::from(plan.measure);
        self.samples = plan.count;
        Ok(())
    }

    /// Closes the iteration at `t`: every joint's report, kept with its schedule and
    /// measurements until [`LegState::report_closed`] (within capacity: no allocation).
    fn close_iteration(&mut self, t: u64) {
        self.closed_at_ns = t;
        for (j, c) in self.joints.iter().enumerate() {
            self.closed.push(IterationRecord {
                leg: self.leg,
                joint: j,
                controller: c.kind(),
                cost_measure: c.cost_measure(),
                report: c.report(),
                schedule_s: std::mem::take(&mut self.schedules[j]),
                measurements: std::mem::take(&mut self.measurements[j]),
                estimate_s: std::mem::take(&mut self.estimates[j]),
            });
        }
    }

    /// Reports the iteration the last answer closed, if it closed one: a status per joint to
    /// the monitor (then its wake-up) and a record to `reports.rows`, in joint order. Each
    /// measurement buffer goes back to its joint, emptied, so its capacity is reused.
    fn report_closed(&mut self, reports: &mut Reports) -> Result<(), ShellError> {
        if self.closed.is_empty() {
            return Ok(());
        }
        let before = reports.status.sent();
        let mut closed = std::mem::take(&mut self.closed);
        for mut record in closed.drain(..) {
            let status = status_msg(self.leg, record.joint, &record.report, self.closed_at_ns);
            reports.status.send(status)?;
            self.tally.add(&record);
            (reports.rows)(&record)?;
            let j = record.joint;
            if self.measurements[j].is_empty() {
                record.measurements.clear();
                self.measurements[j] = std::mem::take(&mut record.measurements);
            }
        }
        self.closed = closed;
        if monitor_ring_due(before, reports.status.sent()) {
            let _ = reports.monitor_bell.ring();
        }
        Ok(())
    }
}

fn status_msg(leg: usize, joint: usize, r: &IterationReport, t: u64) -> ControllerStatus {
    ControllerStatus {
        header: Header::at(t),
        leg: leg as u32,
        joint: joint as u32,
        iteration: r.iteration,
        cost: r.cost,
        error: r.error,
        sensing_on: u32::from(r.sensing_on),
        converged: u32::from(r.converged),
        measurements: r.measurements,
        is_final: 0,
        sent: 0,
    }
}

fn to_wire(p: &Program) -> Result<JointProgram, String> {
    match p {
        Program::Keep => Ok(JointProgram::KEEP),
        Program::OnOff {
            initial_on,
            toggles_s,
        } => JointProgram::on_off(*initial_on, toggles_s).map_err(|e| e.to_string()),
        Program::Analog { volts } => Ok(JointProgram::analog(*volts)),
    }
}
