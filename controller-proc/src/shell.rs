//! The controller side of the lockstep: answers each observation of the hosted legs with one
//! command for exactly that instant, by calling the legs' [`JointController`]s. Transport
//! agnostic: the same code runs in a controller process (iceoryx2) and in a thread
//! (`--in-process`, crossbeam).

use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use ipc_types::transport::{Bell, Doorbell, InStream, OutStream, TransportError, WaitMode, idle};
use ipc_types::{
    Command, ControllerStatus, Header, JointProgram, MAX_JOINTS_PER_LEG, Observation,
    ObservationKind,
};

use controllers::api::{IterationReport, JointController, Program, SamplePlan};

/// One hosted leg: its joint controllers and its two streams.
pub struct HostedLeg {
    pub leg: usize,
    pub joints: Vec<Box<dyn JointController>>,
    pub observations: InStream<Observation>,
    pub commands: OutStream<Command>,
}

/// The rest of a controller host's ports.
pub struct HostPorts {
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
    pub report: IterationReport,
    pub schedule_s: Vec<f64>,
    pub measurements: Vec<f64>,
}

/// What a host reports at the end, per hosted leg.
pub struct LegOutcome {
    pub leg: usize,
    pub controllers: Vec<&'static str>,
    pub iterations: Vec<IterationRecord>,
    pub compute_ns: Histogram<u64>,
    /// Gains of joint 0's controller, if model-based.
    pub gains: Option<controllers::api::Gains>,
    pub samples_last_iteration: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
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
}

struct LegState {
    measurements: Vec<Vec<f64>>,
    schedules: Vec<Vec<f64>>,
    records: Vec<IterationRecord>,
    compute: Histogram<u64>,
    samples: u32,
    /// Per joint: whether it asked for this iteration's samples (a joint whose sensing is
    /// off shares the leg's rendezvous but is not handed the measurements).
    sampled: Vec<bool>,
    done: bool,
}

/// Serves the hosted legs until the plant shuts every one of them down.
pub fn serve(
    mut legs: Vec<HostedLeg>,
    ports: &mut HostPorts,
    wait: WaitMode,
    timeout: Duration,
    mut jitter: Option<Jitter>,
) -> Result<Vec<LegOutcome>, ServeError> {
    let mut states: Vec<LegState> = legs
        .iter()
        .map(|l| LegState {
            measurements: vec![Vec::new(); l.joints.len()],
            schedules: vec![Vec::new(); l.joints.len()],
            records: Vec::new(),
            compute: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("bounds"),
            samples: 0,
            sampled: vec![false; l.joints.len()],
            done: false,
        })
        .collect();
    let mut last_message = Instant::now();
    while states.iter().any(|s| !s.done) {
        let mut progressed = false;
        for (leg, st) in legs.iter_mut().zip(states.iter_mut()) {
            if st.done {
                continue;
            }
            let Some(obs) = leg.observations.try_recv()? else {
                continue;
            };
            progressed = true;
            let cmd = answer(leg, st, &obs, ports)?;
            if let Some(j) = jitter.as_mut() {
                j.pause();
            }
            leg.commands.send(cmd)?;
            // A spinning plant polls; only a sleeping one needs the syscall of a ring.
            if wait == WaitMode::Blocking {
                ports
                    .plant_bell
                    .ring()
                    .map_err(|detail| TransportError::Io {
                        stream: "plant wake".into(),
                        detail,
                    })?;
            }
        }
        if progressed {
            last_message = Instant::now();
            continue;
        }
        let waited = last_message.elapsed();
        if waited > timeout {
            return Err(TransportError::Timeout {
                what: "the plant's next observation".into(),
                waited,
            }
            .into());
        }
        idle(
            ports.doorbell.as_mut(),
            wait,
            timeout - waited,
            "controller wake",
        )?;
    }
    let sent = ports.status.sent();
    let mut fin = status_msg(0, 0, &IterationReport::default(), 0);
    fin.is_final = 1;
    fin.sent = sent;
    ports.status.send(fin)?;
    let _ = ports.monitor_bell.ring();
    Ok(legs
        .into_iter()
        .zip(states)
        .map(|(l, s)| LegOutcome {
            leg: l.leg,
            controllers: l.joints.iter().map(|c| c.kind()).collect(),
            gains: l.joints.first().and_then(|c| c.gains()),
            samples_last_iteration: s.samples,
            iterations: s.records,
            compute_ns: s.compute,
        })
        .collect())
}

fn answer(
    leg: &mut HostedLeg,
    st: &mut LegState,
    obs: &Observation,
    ports: &mut HostPorts,
) -> Result<Command, ServeError> {
    let t = obs.header.t_ns;
    if obs.leg as usize != leg.leg {
        return Err(ServeError::Protocol {
            leg: leg.leg,
            detail: format!("observation names leg {}", obs.leg),
        });
    }
    let mut cmd = Command::keep(obs.leg, leg.joints.len() as u32, t, obs.header.seq);
    let kind = ObservationKind::from_u32(obs.kind).ok_or_else(|| ServeError::Protocol {
        leg: leg.leg,
        detail: format!("unknown observation kind {}", obs.kind),
    })?;
    let mut started = Instant::now();
    match kind {
        ObservationKind::IterationStart => {
            if obs.iteration > 1 {
                close_iteration(leg, st, ports, t)?;
                // Statuses are transport work, not controller compute.
                started = Instant::now();
            }
            let mut plan: Option<SamplePlan> = None;
            for (j, c) in leg.joints.iter_mut().enumerate() {
                let p = c.begin_iteration(obs.iteration);
                st.schedules[j] = c.schedule_s();
                cmd.joints[j] = to_wire(&p.program).map_err(|detail| ServeError::Controller {
                    leg: leg.leg,
                    joint: j,
                    detail,
                })?;
                st.sampled[j] = p.samples.count > 0;
                let q = plan.unwrap_or(p.samples);
                plan = Some(q.shared_with(p.samples).ok_or_else(|| ServeError::Controller {
                    leg: leg.leg,
                    joint: j,
                    detail: format!(
                        "sample plan {:?} differs from the other joints' {q:?}: the joints of \
                         one leg share one sensing schedule (a joint may ask for none)",
                        p.samples
                    ),
                })?);
            }
            let plan = plan.unwrap_or(SamplePlan::NONE);
            cmd.sample_first_ns = plan.first_ns;
            cmd.sample_period_ns = plan.period_ns;
            cmd.sample_count = plan.count;
            cmd.sample_measure = u32::from(plan.measure);
            st.samples = plan.count;
        }
        ObservationKind::Sample | ObservationKind::Tick => {
            for (j, c) in leg.joints.iter_mut().enumerate() {
                if !st.sampled[j] {
                    continue;
                }
                let y = obs.y[j.min(MAX_JOINTS_PER_LEG - 1)];
                if kind == ObservationKind::Sample {
                    st.measurements[j].push(y);
                }
                let p = c.on_sample(obs.sample_index, obs.offset_ns, y);
                cmd.joints[j] = to_wire(&p).map_err(|detail| ServeError::Controller {
                    leg: leg.leg,
                    joint: j,
                    detail,
                })?;
            }
        }
        ObservationKind::Shutdown => {
            close_iteration(leg, st, ports, t)?;
            st.done = true;
        }
    }
    st.compute
        .saturating_record(started.elapsed().as_nanos().max(1) as u64);
    Ok(cmd)
}

fn close_iteration(
    leg: &mut HostedLeg,
    st: &mut LegState,
    ports: &mut HostPorts,
    t: u64,
) -> Result<(), ServeError> {
    for (j, c) in leg.joints.iter().enumerate() {
        let r = c.report();
        ports.status.send(status_msg(leg.leg, j, &r, t))?;
        st.records.push(IterationRecord {
            leg: leg.leg,
            joint: j,
            controller: c.kind(),
            report: r,
            schedule_s: std::mem::take(&mut st.schedules[j]),
            measurements: std::mem::take(&mut st.measurements[j]),
        });
    }
    let _ = ports.monitor_bell.ring();
    Ok(())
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
