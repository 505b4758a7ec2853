//! Controller latency in simulation time (`controller.latency_s`, `controller.latency_jitter_s`;
//! issue 15): the time a controller's hardware needs between a measurement and the command that
//! depends on it.
//!
//! # The rule
//!
//! A joint program a controller returns at the rendezvous `t` takes effect at
//!
//! ```text
//! t_eff = max(t, m + L + J, t_prev)
//! ```
//!
//! where `m` is the instant of the latest measurement ([`ObservationKind::Sample`]) the leg's
//! controller has seen (none yet: the rule does not delay), `L` the joint's latency, `J` a
//! jitter drawn uniformly from `[0, latency_jitter_s]` (integer ns) from the joint's own stream
//! [`models::seed::LATENCY_STREAM`] (one draw per program received, so the draws depend only
//! on the sequence of programs), and `t_prev` the instant the joint's previous delayed program
//! takes effect (programs never overtake one another: a controller's commands leave it in
//! order).
//!
//! Until `t_eff` the plant keeps applying the previous program; at `t_eff` the new program
//! replaces it with its **whole schedule shifted**: its switching instants count from `t_eff`
//! instead of `t` (a late program starts late). `Keep` answers change nothing and are never
//! delayed. The sampling schedule is the plant's and does not move.
//!
//! So an iterative on-off controller (HA, SAA), whose next iteration's program is returned at
//! the iteration start, long after its last sample, is untouched while `L` is shorter than the
//! rest between its last sample and the next iteration, while a per-sample feedback (LQG, PWM)
//! feels every nanosecond.
//!
//! # Determinism
//!
//! `t_eff` depends only on simulation instants and seeded draws. When `t_eff = t` the program
//! is applied exactly as without this rule, adding nothing to the trajectory hash, so
//! `latency_s = 0` gives the hashes of a plant without it; a delayed program adds `t_eff` to
//! the hash when it is received, and its edges enter as they are crossed.
//!
//! # Allocation
//!
//! Each joint's queue of delayed programs is sized at construction for the programs a
//! rendezvous every sample period can leave in flight; a deeper queue (a latency of many
//! sample periods) grows once.

use std::collections::VecDeque;

use ipc_types::{JointProgram, ObservationKind, ProgramAction};
use models::seed::{LATENCY_STREAM, stream_rng};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The latency of one joint's controller, integer ns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatencySpec {
    /// Constant part L.
    pub latency_ns: u64,
    /// Width of the uniform jitter J ∈ [0, jitter_ns].
    pub jitter_ns: u64,
}

impl LatencySpec {
    /// From seconds, rounded to the ns.
    pub fn from_s(latency_s: f64, jitter_s: f64) -> Self {
        LatencySpec {
            latency_ns: (latency_s * 1e9).round() as u64,
            jitter_ns: (jitter_s * 1e9).round() as u64,
        }
    }

    pub fn is_zero(&self) -> bool {
        self.latency_ns == 0 && self.jitter_ns == 0
    }
}

/// A program waiting for the instant it takes effect.
#[derive(Debug, Clone, Copy)]
struct Delayed {
    at_ns: u64,
    program: JointProgram,
}

/// Where a received program goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// Apply it now, at the rendezvous (no delay).
    Now,
    /// Queued: it takes effect at this instant (ns), later than the rendezvous.
    At(u64),
}

/// The latency rule of every joint of a run (see the module doc).
pub struct LatencyRule {
    joints_per_leg: usize,
    /// Per joint (`leg * joints_per_leg + joint`).
    specs: Vec<LatencySpec>,
    jitter: Vec<ChaCha8Rng>,
    queues: Vec<VecDeque<Delayed>>,
    /// Per leg: the latest measurement instant its controller has seen.
    measured_ns: Vec<Option<u64>>,
    active: bool,
}

impl LatencyRule {
    /// `per_joint[j]` is joint slot j's latency on every leg (missing slots: none).
    pub fn new(seed: u64, legs: usize, joints_per_leg: usize, per_joint: &[LatencySpec]) -> Self {
        let n = legs * joints_per_leg;
        let specs: Vec<LatencySpec> = (0..n)
            .map(|i| {
                per_joint
                    .get(i % joints_per_leg)
                    .copied()
                    .unwrap_or_default()
            })
            .collect();
        let active = specs.iter().any(|s| !s.is_zero());
        let depth = if active { 8 } else { 0 };
        LatencyRule {
            joints_per_leg,
            jitter: (0..n)
                .map(|i| {
                    let (leg, j) = (i / joints_per_leg, i % joints_per_leg);
                    stream_rng(seed, LATENCY_STREAM, leg as u32, j as u32)
                })
                .collect(),
            specs,
            queues: (0..n).map(|_| VecDeque::with_capacity(depth)).collect(),
            measured_ns: vec![None; legs],
            active,
        }
    }

    /// No joint has a latency: the plant behaves exactly as without the rule.
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// The leg's controller is shown an observation of `kind` at `t`.
    pub fn observed(&mut self, leg: usize, kind: ObservationKind, t_ns: u64) {
        if kind == ObservationKind::Sample {
            self.measured_ns[leg] = Some(t_ns);
        }
    }

    /// Decides when program `p`, returned for joint `joint` of `leg` at rendezvous `t`, takes
    /// effect; a delayed one is queued here.
    pub fn receive(&mut self, leg: usize, joint: usize, t_ns: u64, p: &JointProgram) -> Effect {
        let i = leg * self.joints_per_leg + joint;
        let s = self.specs[i];
        // A Keep changes nothing, now or later (behind a delayed program it keeps that one).
        if s.is_zero() || ProgramAction::from_u32(p.action) == Some(ProgramAction::Keep) {
            return Effect::Now;
        }
        let jitter = uniform_ns(&mut self.jitter[i], s.jitter_ns);
        let ready = self.measured_ns[leg].map_or(t_ns, |m| m + s.latency_ns + jitter);
        let after = self.queues[i].back().map_or(0, |d| d.at_ns);
        let at = t_ns.max(ready).max(after);
        if at == t_ns {
            return Effect::Now;
        }
        self.queues[i].push_back(Delayed {
            at_ns: at,
            program: *p,
        });
        Effect::At(at)
    }

    /// The earliest instant a queued program takes effect.
    pub fn next_due(&self) -> Option<u64> {
        self.queues
            .iter()
            .filter_map(|q| q.front().map(|d| d.at_ns))
            .min()
    }

    /// The next program of joint index `i` due at or before `t`, removed from its queue.
    pub fn take_due(&mut self, i: usize, t_ns: u64) -> Option<(u64, JointProgram)> {
        let q = &mut self.queues[i];
        if q.front().is_some_and(|d| d.at_ns <= t_ns) {
            q.pop_front().map(|d| (d.at_ns, d.program))
        } else {
            None
        }
    }

    /// Joints (indices) the rule holds queues for.
    pub fn joints(&self) -> usize {
        self.queues.len()
    }
}

/// Uniform integer in `[0, width]` from one 64-bit draw (multiply-shift: bias below 2⁻⁶⁴·width,
/// and no rejection loop, so every program costs exactly one draw).
fn uniform_ns(rng: &mut ChaCha8Rng, width: u64) -> u64 {
    if width == 0 {
        return 0;
    }
    ((u128::from(rng.next_u64()) * (u128::from(width) + 1)) >> 64) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on_off(t: &[f64]) -> JointProgram {
        JointProgram::on_off(false, t).unwrap()
    }

    #[test]
    fn zero_latency_applies_now_and_queues_nothing() {
        let mut r = LatencyRule::new(1, 2, 1, &[LatencySpec::default()]);
        assert!(!r.is_active());
        r.observed(0, ObservationKind::Sample, 5);
        assert_eq!(r.receive(0, 0, 5, &on_off(&[1e-3])), Effect::Now);
        assert_eq!(r.next_due(), None);
    }

    #[test]
    fn a_program_waits_for_the_latest_measurement_plus_latency() {
        let spec = LatencySpec::from_s(3e-3, 0.0);
        let mut r = LatencyRule::new(1, 1, 1, &[spec]);
        // No measurement yet: nothing delays the first program.
        assert_eq!(r.receive(0, 0, 0, &on_off(&[1e-3])), Effect::Now);
        // Measured at 10 ms, answered at the iteration start 12 ms: takes effect at 13 ms.
        r.observed(0, ObservationKind::Sample, 10_000_000);
        r.observed(0, ObservationKind::IterationStart, 12_000_000);
        assert_eq!(
            r.receive(0, 0, 12_000_000, &on_off(&[1e-3])),
            Effect::At(13_000_000)
        );
        // The rest covered the latency: answered at 14 ms, no delay.
        assert_eq!(r.take_due(0, 12_999_999).map(|d| d.0), None);
        assert_eq!(r.take_due(0, 13_000_000).map(|d| d.0), Some(13_000_000));
        assert_eq!(r.receive(0, 0, 14_000_000, &on_off(&[1e-3])), Effect::Now);
    }

    #[test]
    fn programs_keep_their_order_and_keep_is_never_queued() {
        let spec = LatencySpec::from_s(2.5e-3, 0.0);
        let mut r = LatencyRule::new(1, 1, 1, &[spec]);
        r.observed(0, ObservationKind::Sample, 1_000_000);
        assert_eq!(
            r.receive(0, 0, 1_000_000, &JointProgram::analog(1.0)),
            Effect::At(3_500_000)
        );
        r.observed(0, ObservationKind::Sample, 2_000_000);
        assert_eq!(
            r.receive(0, 0, 2_000_000, &JointProgram::analog(2.0)),
            Effect::At(4_500_000)
        );
        assert_eq!(r.receive(0, 0, 2_000_000, &JointProgram::KEEP), Effect::Now);
        assert_eq!(r.next_due(), Some(3_500_000));
        let (at, p) = r.take_due(0, 10_000_000).unwrap();
        assert_eq!((at, p.volts), (3_500_000, 1.0));
        assert_eq!(r.take_due(0, 10_000_000).unwrap().1.volts, 2.0);
        assert_eq!(r.take_due(0, 10_000_000).map(|d| d.0), None);
    }

    #[test]
    fn jitter_is_seeded_bounded_and_per_joint() {
        let spec = LatencySpec::from_s(1e-3, 1e-3);
        let draws = |seed| {
            let mut r = LatencyRule::new(seed, 1, 2, &[spec, spec]);
            let mut out = Vec::new();
            for k in 0..50u64 {
                let t = k * 10_000_000;
                r.observed(0, ObservationKind::Sample, t);
                for j in 0..2 {
                    if let Effect::At(at) = r.receive(0, j, t, &on_off(&[1e-4])) {
                        out.push(at - t);
                        while r.take_due(j, u64::MAX).is_some() {}
                    }
                }
            }
            out
        };
        let a = draws(7);
        assert_eq!(a.len(), 100);
        assert_eq!(a, draws(7));
        assert_ne!(a, draws(8));
        assert!(
            a.iter().all(|&d| (1_000_000..=2_000_000).contains(&d)),
            "{a:?}"
        );
        assert!(a.iter().any(|&d| d > 1_500_000) && a.iter().any(|&d| d < 1_500_000));
    }
}
