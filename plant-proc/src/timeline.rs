//! When things happen: the run's [`Timeline`] (immutable: iterations, their period, each leg's
//! phase, probes, scheduled disturbances) and each leg's [`LegClock`] (where the leg is in its
//! current iteration: the sample plan its controller asked for and how far it got). The
//! barrier asks these for each leg's next rendezvous; nothing here touches the physics.

use ipc_types::{Command, ObservationKind};

use crate::disturbance::ScheduledDisturbance;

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
    pub disturbances: Vec<ScheduledDisturbance>,
}

/// Where one leg is: its iteration, when that started, and the sample plan of its answer to
/// the iteration start.
#[derive(Debug, Clone, Copy)]
pub struct LegClock {
    /// 1-based; 0 before the first iteration start.
    pub iteration: u64,
    pub iter_start_ns: u64,
    /// Sample plan: first instant and period after the iteration start (ns), count, and
    /// whether the samples measure (else they are ticks).
    pub first_ns: u64,
    pub period_ns: u64,
    pub count: u32,
    pub measure: bool,
    /// Index of the next sample of the plan.
    pub next_sample: u32,
    /// The iteration's truth probe was taken.
    pub probed: bool,
    /// The leg was shut down.
    pub done: bool,
}

impl LegClock {
    /// Before the leg's first iteration.
    pub const START: LegClock = LegClock {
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

    /// The clock of the iteration that starts at `t` with the sample plan of `cmd`, or why
    /// the plan does not fit an iteration of `iteration_ns`.
    pub fn started(&self, t: u64, cmd: &Command, iteration_ns: u64) -> Result<LegClock, String> {
        let (first, period, count) = (cmd.sample_first_ns, cmd.sample_period_ns, cmd.sample_count);
        if count > 0 {
            let last = first + u64::from(count - 1) * period;
            if (count > 1 && period == 0) || last >= iteration_ns {
                return Err(format!(
                    "sample plan (first {first} ns, period {period} ns, count {count}) must \
                     lie inside the iteration [0, {iteration_ns}) ns with a period > 0"
                ));
            }
        }
        Ok(LegClock {
            iteration: self.iteration + 1,
            iter_start_ns: t,
            first_ns: first,
            period_ns: period,
            count,
            measure: cmd.sample_measure != 0,
            next_sample: 0,
            probed: false,
            done: false,
        })
    }

    /// The sensing circuit's period for the next sample: the plan's period, or for a single
    /// sample the time from the iteration start up to it.
    pub fn sample_period_ns(&self) -> u64 {
        if self.count > 1 {
            self.period_ns
        } else {
            self.first_ns
        }
    }
}

impl Timeline {
    /// When `leg` is shut down.
    pub fn end_ns(&self, leg: usize) -> u64 {
        self.leg_offset_ns[leg] + self.iterations * self.period_ns
    }

    /// The next rendezvous of `leg` (whose clock is `c`) and its kind; `None` once it is done.
    pub fn next_rendezvous(&self, leg: usize, c: &LegClock) -> Option<(u64, ObservationKind)> {
        if c.done {
            return None;
        }
        let next_iter = if c.iteration == 0 {
            self.leg_offset_ns[leg]
        } else {
            c.iter_start_ns + self.period_ns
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

    /// When the pending ground-truth probe of a leg with clock `c` is due, if one is.
    pub fn probe_due(&self, c: &LegClock) -> Option<u64> {
        let p = self.truth_probe_ns?;
        (c.iteration > 0 && !c.probed && !c.done && p < self.period_ns)
            .then_some(c.iter_start_ns + p)
    }

    /// Until when a leg's state can still be observed in its current iteration: its last
    /// sample and its truth probe. With resets (3.8) nothing after that matters.
    pub fn horizon(&self, c: &LegClock) -> u64 {
        if !self.reset_each_iteration {
            return u64::MAX;
        }
        if c.iteration == 0 {
            return 0;
        }
        let last_sample = (c.count > 0)
            .then(|| c.iter_start_ns + c.first_ns + u64::from(c.count - 1) * c.period_ns);
        let probe = self.truth_probe_ns.map(|p| c.iter_start_ns + p);
        last_sample.max(probe).unwrap_or(c.iter_start_ns)
    }
}
