//! Truth for the monitor: every input edge, analog update and sample the plant actually
//! applied or took, batched for the power stream and handed, as it happens, to the run's
//! records (the CSVs: [`crate::output`]), of which only running aggregates stay in memory
//! ([`TruthTally`]). Power accounting uses these, never the controllers' intentions.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use ipc_types::record::WriteError;
use ipc_types::{
    Header, MAX_JOINTS_PER_LEG, POWER_EVENTS_PER_MSG, PowerBatch, PowerEvent, PowerEventKind,
};

use crate::disturbance::Disturbance;
use crate::drive::DriveEvent;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeRecord {
    pub time_s: f64,
    pub leg: u32,
    pub joint: u32,
    pub on: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalogRecord {
    pub time_s: f64,
    pub leg: u32,
    pub joint: u32,
    pub volts: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRecord {
    pub t_ns: u64,
    pub leg: u32,
    pub joint: u32,
    /// The sample period the sensing circuit ran at for this sample (s).
    pub period_s: f64,
    /// Noise-free output C·x.
    pub truth: f64,
    /// What the controller received.
    pub measured: f64,
}

/// A ground-truth probe: every joint's noise-free output at `t_ns` of `iteration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeRecord {
    pub leg: u32,
    pub iteration: u64,
    pub t_ns: u64,
    joints: u32,
    y: [f64; MAX_JOINTS_PER_LEG],
}

impl ProbeRecord {
    /// The output of each joint of the leg.
    pub fn outputs(&self) -> &[f64] {
        &self.y[..self.joints as usize]
    }
}

/// Everything applied or sampled, in simulation-time order per leg, kept whole: what
/// [`Kept`] collects (tests and tools; a run streams its records to disk instead).
#[derive(Debug, Clone, Default)]
pub struct Truth {
    pub edges: Vec<EdgeRecord>,
    pub analog: Vec<AnalogRecord>,
    pub samples: Vec<SampleRecord>,
    /// Ground-truth probes.
    pub probes: Vec<ProbeRecord>,
    /// Robot body pose at each rendezvous: (time ns, position m, quaternion, velocity m/s).
    pub body: Vec<(u64, [f64; 10])>,
    /// Disturbances as applied: (rendezvous time ns, what).
    pub disturbances: Vec<(u64, Disturbance)>,
}

/// Where the plant's records go as they happen (issue 16, defect 6: nothing grows with the
/// run's length). A failed write is kept ([`TruthRecords::failed`]) and ends the run at the
/// next rendezvous; writing must not allocate per record.
pub trait TruthRecords: Send {
    fn edge(&mut self, r: &EdgeRecord);
    fn analog(&mut self, r: &AnalogRecord);
    fn sample(&mut self, r: &SampleRecord);
    fn probe(&mut self, r: &ProbeRecord);
    fn body(&mut self, t_ns: u64, state: &[f64; 10]);
    fn disturbance(&mut self, t_ns: u64, d: &Disturbance);
    /// A frame for viewers ([`crate::robot::frames`]); kept nowhere by default.
    fn frame(&mut self, _row: &[f64]) {}
    /// Whether a write failed (the error comes from [`TruthRecords::finish`]).
    fn failed(&self) -> bool;
    /// Flushes everything; the first failure, naming its file.
    fn finish(&mut self) -> Result<(), WriteError>;
}

/// Records nobody keeps.
pub struct Discard;

impl TruthRecords for Discard {
    fn edge(&mut self, _: &EdgeRecord) {}
    fn analog(&mut self, _: &AnalogRecord) {}
    fn sample(&mut self, _: &SampleRecord) {}
    fn probe(&mut self, _: &ProbeRecord) {}
    fn body(&mut self, _: u64, _: &[f64; 10]) {}
    fn disturbance(&mut self, _: u64, _: &Disturbance) {}
    fn failed(&self) -> bool {
        false
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

/// Records kept whole in memory, readable through the shared [`Truth`] after the run.
#[derive(Clone, Default)]
pub struct Kept(pub Arc<Mutex<Truth>>);

impl Kept {
    /// What was kept so far.
    pub fn truth(&self) -> Truth {
        self.0.lock().map(|t| t.clone()).unwrap_or_default()
    }

    fn with(&mut self, f: impl FnOnce(&mut Truth)) {
        if let Ok(mut t) = self.0.lock() {
            f(&mut t);
        }
    }
}

impl TruthRecords for Kept {
    fn edge(&mut self, r: &EdgeRecord) {
        self.with(|t| t.edges.push(*r));
    }
    fn analog(&mut self, r: &AnalogRecord) {
        self.with(|t| t.analog.push(*r));
    }
    fn sample(&mut self, r: &SampleRecord) {
        self.with(|t| t.samples.push(*r));
    }
    fn probe(&mut self, r: &ProbeRecord) {
        self.with(|t| t.probes.push(*r));
    }
    fn body(&mut self, t_ns: u64, state: &[f64; 10]) {
        self.with(|t| t.body.push((t_ns, *state)));
    }
    fn disturbance(&mut self, t_ns: u64, d: &Disturbance) {
        self.with(|t| t.disturbances.push((t_ns, *d)));
    }
    fn failed(&self) -> bool {
        false
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

/// Per leg, what the summary needs of the records: counts and the last probe.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegTally {
    pub edges: u64,
    pub samples: u64,
    pub iterations: u64,
    pub last_probe: Option<ProbeRecord>,
}

/// The running aggregates of the records (constant size per leg): all `plant.json` needs.
#[derive(Debug, Clone, Default)]
pub struct TruthTally {
    pub legs: Vec<LegTally>,
    pub edges: u64,
    pub samples: u64,
    /// Robot body pose at the first and the last rendezvous.
    pub body_first: Option<[f64; 10]>,
    pub body_last: Option<[f64; 10]>,
    /// ∫ m·|v_h| dt over the body records (the cost of transport's denominator).
    pub mass_path: crate::summary::MassPath,
    /// Disturbances as applied: (rendezvous time ns, kind). One per disturbance, not per
    /// iteration.
    pub disturbances: Vec<(u64, &'static str)>,
}

impl TruthTally {
    fn leg(&mut self, leg: usize) -> &mut LegTally {
        if self.legs.len() <= leg {
            self.legs.resize(leg + 1, LegTally::default());
        }
        &mut self.legs[leg]
    }
}

/// Collects truth: cuts it into [`PowerBatch`]es for the monitor, hands every record to its
/// [`TruthRecords`] and keeps the [`TruthTally`].
pub struct PowerTruth {
    queue: VecDeque<PowerEvent>,
    flush_due: bool,
    sent: u64,
    tally: TruthTally,
    records: Box<dyn TruthRecords>,
}

impl PowerTruth {
    /// For `legs` legs, records going to `records`.
    pub fn new(legs: usize, records: Box<dyn TruthRecords>) -> Self {
        PowerTruth {
            queue: VecDeque::with_capacity(4 * POWER_EVENTS_PER_MSG),
            flush_due: false,
            sent: 0,
            tally: TruthTally {
                legs: vec![LegTally::default(); legs],
                ..TruthTally::default()
            },
            records,
        }
    }

    fn push(&mut self, kind: PowerEventKind, leg: usize, joint: usize, time_s: f64, value: f64) {
        self.queue.push_back(PowerEvent {
            kind: kind as u32,
            leg: leg as u32,
            joint: joint as u32,
            _reserved: 0,
            time_s,
            value,
        });
    }

    /// Records an edge or analog update the drive of (`leg`, `joint`) made, and queues it for
    /// the monitor.
    pub fn drive(&mut self, leg: usize, joint: usize, e: DriveEvent) {
        let (l, j) = (leg as u32, joint as u32);
        let (kind, time_s, value) = match e {
            DriveEvent::Edge { time_s, on } => {
                let r = EdgeRecord {
                    time_s,
                    leg: l,
                    joint: j,
                    on,
                };
                self.records.edge(&r);
                self.tally.edges += 1;
                self.tally.leg(leg).edges += 1;
                (PowerEventKind::Edge, time_s, f64::from(u8::from(on)))
            }
            DriveEvent::Analog { time_s, volts } => {
                let r = AnalogRecord {
                    time_s,
                    leg: l,
                    joint: j,
                    volts,
                };
                self.records.analog(&r);
                (PowerEventKind::Analog, time_s, volts)
            }
        };
        self.push(kind, leg, joint, time_s, value);
    }

    pub fn sample(
        &mut self,
        leg: usize,
        joint: usize,
        t_ns: u64,
        period_ns: u64,
        truth: f64,
        measured: f64,
    ) {
        let period_s = period_ns as f64 * 1e-9;
        self.records.sample(&SampleRecord {
            t_ns,
            leg: leg as u32,
            joint: joint as u32,
            period_s,
            truth,
            measured,
        });
        self.tally.samples += 1;
        self.tally.leg(leg).samples += 1;
        self.push(
            PowerEventKind::Sample,
            leg,
            joint,
            t_ns as f64 * 1e-9,
            period_s,
        );
    }

    pub fn disturbance(&mut self, t_ns: u64, d: Disturbance) {
        self.records.disturbance(t_ns, &d);
        self.tally.disturbances.push((t_ns, d.kind()));
    }

    pub fn frame(&mut self, row: &[f64]) {
        self.records.frame(row);
    }

    /// The body's `state` (position, quaternion, velocity) at rendezvous `t_ns`, its whole
    /// mass then `mass_kg`.
    pub fn body(&mut self, t_ns: u64, state: [f64; 10], mass_kg: f64) {
        self.records.body(t_ns, &state);
        self.tally.body_first.get_or_insert(state);
        self.tally.body_last = Some(state);
        let speed = state[7].hypot(state[9]);
        self.tally.mass_path.record(t_ns, mass_kg, speed);
    }

    /// Records the outputs `y` (one per joint, at most [`MAX_JOINTS_PER_LEG`]) of a probe.
    pub fn probe(&mut self, leg: usize, iteration: u64, t_ns: u64, y: &[f64]) {
        let mut r = ProbeRecord {
            leg: leg as u32,
            iteration,
            t_ns,
            joints: y.len() as u32,
            y: [f64::NAN; MAX_JOINTS_PER_LEG],
        };
        r.y[..y.len()].copy_from_slice(y);
        self.records.probe(&r);
        self.tally.leg(leg).last_probe = Some(r);
    }

    pub fn iteration_end(&mut self, leg: usize, iteration: u64, t_ns: u64) {
        self.tally.leg(leg).iterations += 1;
        self.push(
            PowerEventKind::IterationEnd,
            leg,
            0,
            t_ns as f64 * 1e-9,
            iteration as f64,
        );
        self.flush_due = true;
    }

    /// The next batch to publish: full batches always; a partial one at iteration ends (so the
    /// monitor's live view keeps up) or when `all`.
    pub fn take_batch(&mut self, now_ns: u64, all: bool) -> Option<PowerBatch> {
        if self.queue.is_empty() {
            self.flush_due = false;
            return None;
        }
        let full = self.queue.len() >= POWER_EVENTS_PER_MSG;
        if !(full || all || self.flush_due) {
            return None;
        }
        let mut b = PowerBatch::empty();
        b.header = Header::at(now_ns);
        let n = self.queue.len().min(POWER_EVENTS_PER_MSG);
        for (slot, e) in b.events.iter_mut().zip(self.queue.drain(..n)) {
            *slot = e;
        }
        b.n = n as u32;
        self.sent += n as u64;
        Some(b)
    }

    /// Events published so far.
    pub fn events_sent(&self) -> u64 {
        self.sent
    }

    /// Whether writing a record failed (see [`TruthRecords::failed`]).
    pub fn failed(&self) -> bool {
        self.records.failed()
    }

    /// Flushes the records; the aggregates (taken: a second call has none), or the first
    /// failed write.
    pub fn finish(&mut self) -> Result<TruthTally, WriteError> {
        self.records.finish()?;
        Ok(std::mem::take(&mut self.tally))
    }
}
