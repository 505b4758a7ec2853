//! Paced mode (`piezogait run --realtime [FACTOR]`): holds each rendezvous back until the
//! wall clock reaches its simulation time divided by `factor` (1 = real time, 0.1 = ten
//! times slower), so a person can watch and inject.
//!
//! Pacing only ever waits, and it waits before the rendezvous is published, so nothing
//! that enters the run depends on it: the trajectory hash is the same paced or not. A
//! rendezvous reached more than [`Pacer::TOLERANCE`] after its wall time is an overrun;
//! the schedule is then re-anchored at that rendezvous rather than sprinting to catch up,
//! so the motion stays watchable after a stall.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// What pacing did over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PacingReport {
    /// Simulated seconds per wall second asked for.
    pub factor: f64,
    /// Rendezvous that came later than the tolerance after their wall time.
    pub overruns: u64,
    /// Rendezvous paced.
    pub rendezvous: u64,
    /// Largest lateness (ms).
    pub max_lag_ms: f64,
    /// Total time spent waiting for the wall clock (s).
    pub waited_s: f64,
}

/// Paces simulation time to the wall clock.
#[derive(Debug, Clone)]
pub struct Pacer {
    factor: f64,
    /// Origin of the wall times below.
    epoch: Instant,
    /// Wall time (since `epoch`) and simulation time (ns) the schedule is anchored at.
    anchor: Option<(Duration, u64)>,
    report: PacingReport,
}

impl Pacer {
    /// Lateness that counts as an overrun.
    pub const TOLERANCE: Duration = Duration::from_millis(2);

    /// `factor` must be finite and positive (the launcher checks the range).
    pub fn new(factor: f64) -> Self {
        Pacer {
            factor,
            epoch: Instant::now(),
            anchor: None,
            report: PacingReport {
                factor,
                overruns: 0,
                rendezvous: 0,
                max_lag_ms: 0.0,
                waited_s: 0.0,
            },
        }
    }

    /// Waits until the wall time of simulation time `t_ns` (the first call anchors).
    pub fn pace(&mut self, t_ns: u64) {
        if let Some(wait) = self.schedule(self.epoch.elapsed(), t_ns) {
            std::thread::sleep(wait);
        }
    }

    /// The pacing decision for a rendezvous at simulation time `t_ns` reached at wall time
    /// `now` (since `epoch`): how long to wait, if at all. Updates the report and, after an
    /// overrun, the anchor. Separate from the sleeping so it can be checked without a clock.
    fn schedule(&mut self, now: Duration, t_ns: u64) -> Option<Duration> {
        self.report.rendezvous += 1;
        let Some((wall0, sim0)) = self.anchor else {
            self.anchor = Some((now, t_ns));
            return None;
        };
        let due = wall0 + self.wall_of(t_ns.saturating_sub(sim0));
        if now < due {
            self.report.waited_s += (due - now).as_secs_f64();
            return Some(due - now);
        }
        let lag = now - due;
        self.report.max_lag_ms = self.report.max_lag_ms.max(lag.as_secs_f64() * 1e3);
        if lag > Self::TOLERANCE {
            self.report.overruns += 1;
            self.anchor = Some((now, t_ns));
        }
        None
    }

    fn wall_of(&self, sim_ns: u64) -> Duration {
        Duration::from_secs_f64(sim_ns as f64 * 1e-9 / self.factor)
    }

    pub fn report(&self) -> PacingReport {
        self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn holds_rendezvous_to_the_scaled_wall_clock() {
        // Factor 0.5: 0.5 ms of simulation is due 1 ms of wall time after the anchor.
        let mut p = Pacer::new(0.5);
        assert_eq!(p.schedule(Duration::ZERO, 0), None);
        assert_eq!(p.schedule(MS / 4, 500_000), Some(MS * 3 / 4));
        assert_eq!(p.schedule(2 * MS, 1_000_000), None); // on time
        let r = p.report();
        assert_eq!((r.rendezvous, r.overruns), (3, 0));
        assert!((r.waited_s - 0.75e-3).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn a_stall_counts_one_overrun_and_re_anchors() {
        let mut p = Pacer::new(1.0);
        p.schedule(Duration::ZERO, 0);
        // Due at 1 ms, reached at 10 ms: 9 ms late, beyond the 2 ms tolerance.
        assert_eq!(p.schedule(10 * MS, 1_000_000), None);
        // On the new anchor (10 ms, 1 ms sim): due 0.5 ms later, so not late.
        assert_eq!(p.schedule(10 * MS, 1_500_000), Some(MS / 2));
        // 1 ms late is within the tolerance: counted as lag, not as an overrun.
        assert_eq!(p.schedule(12 * MS, 2_000_000), None);
        let r = p.report();
        assert_eq!(r.overruns, 1, "{r:?}");
        assert!((r.max_lag_ms - 9.0).abs() < 1e-9, "{r:?}");
    }
}
