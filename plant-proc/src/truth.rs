//! Truth for the monitor: every input edge, analog update and sample the plant actually
//! applied or took, batched for the power stream and kept whole for the run's CSVs. Power
//! accounting uses these, never the controllers' intentions.

use std::collections::VecDeque;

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

/// Everything applied or sampled, in simulation-time order per leg.
#[derive(Debug, Clone, Default)]
pub struct Truth {
    pub edges: Vec<EdgeRecord>,
    pub analog: Vec<AnalogRecord>,
    pub samples: Vec<SampleRecord>,
    /// (leg, iteration, end time ns).
    pub iteration_ends: Vec<(u32, u64, u64)>,
    /// Ground-truth probes.
    pub probes: Vec<ProbeRecord>,
    /// Robot body pose at each rendezvous: (time ns, position m, quaternion, velocity m/s).
    pub body: Vec<(u64, [f64; 10])>,
    /// Disturbances as applied: (rendezvous time ns, what).
    pub disturbances: Vec<(u64, Disturbance)>,
}

/// Collects truth and cuts it into [`PowerBatch`]es.
pub struct PowerTruth {
    queue: VecDeque<PowerEvent>,
    flush_due: bool,
    sent: u64,
    truth: Truth,
}

impl Default for PowerTruth {
    fn default() -> Self {
        Self::new()
    }
}

impl PowerTruth {
    pub fn new() -> Self {
        PowerTruth {
            queue: VecDeque::with_capacity(4 * POWER_EVENTS_PER_MSG),
            flush_due: false,
            sent: 0,
            truth: Truth::default(),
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
                self.truth.edges.push(r);
                (PowerEventKind::Edge, time_s, f64::from(u8::from(on)))
            }
            DriveEvent::Analog { time_s, volts } => {
                let r = AnalogRecord {
                    time_s,
                    leg: l,
                    joint: j,
                    volts,
                };
                self.truth.analog.push(r);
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
        self.truth.samples.push(SampleRecord {
            t_ns,
            leg: leg as u32,
            joint: joint as u32,
            period_s,
            truth,
            measured,
        });
        self.push(
            PowerEventKind::Sample,
            leg,
            joint,
            t_ns as f64 * 1e-9,
            period_s,
        );
    }

    pub fn disturbance(&mut self, t_ns: u64, d: Disturbance) {
        self.truth.disturbances.push((t_ns, d));
    }

    pub fn body(&mut self, t_ns: u64, state: [f64; 10]) {
        self.truth.body.push((t_ns, state));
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
        self.truth.probes.push(r);
    }

    pub fn iteration_end(&mut self, leg: usize, iteration: u64, t_ns: u64) {
        self.truth
            .iteration_ends
            .push((leg as u32, iteration, t_ns));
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

    pub fn into_truth(self) -> Truth {
        self.truth
    }
}
