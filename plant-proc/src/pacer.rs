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
    /// Wall instant and simulation time (ns) the schedule is anchored at.
    anchor: Option<(Instant, u64)>,
    report: PacingReport,
}

impl Pacer {
    /// Lateness that counts as an overrun.
    pub const TOLERANCE: Duration = Duration::from_millis(2);

    /// `factor` must be finite and positive (the launcher checks the range).
    pub fn new(factor: f64) -> Self {
        Pacer {
            factor,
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
        self.report.rendezvous += 1;
        let now = Instant::now();
        let Some((wall0, sim0)) = self.anchor else {
            self.anchor = Some((now, t_ns));
            return;
        };
        let due = wall0 + self.wall_of(t_ns.saturating_sub(sim0));
        if now < due {
            std::thread::sleep(due - now);
            self.report.waited_s += (due - now).as_secs_f64();
            return;
        }
        let lag = now - due;
        self.report.max_lag_ms = self.report.max_lag_ms.max(lag.as_secs_f64() * 1e3);
        if lag > Self::TOLERANCE {
            self.report.overruns += 1;
            self.anchor = Some((now, t_ns));
        }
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

    #[test]
    fn holds_rendezvous_to_the_scaled_wall_clock() {
        // 2 ms of simulation at factor 0.5 take 4 ms of wall time.
        let mut p = Pacer::new(0.5);
        let start = Instant::now();
        for k in 0..=4 {
            p.pace(k * 500_000);
        }
        let took = start.elapsed();
        assert!(took >= Duration::from_millis(4), "{took:?}");
        let r = p.report();
        assert_eq!(r.rendezvous, 5);
        assert!(r.waited_s > 0.003, "{r:?}");
    }

    #[test]
    fn a_stall_counts_one_overrun_and_re_anchors() {
        let mut p = Pacer::new(1.0);
        p.pace(0);
        std::thread::sleep(Duration::from_millis(10));
        p.pace(1_000_000); // due at 1 ms, reached at ≥ 10 ms
        p.pace(1_500_000); // on the new anchor: due 0.5 ms later, not late
        let r = p.report();
        assert_eq!(r.overruns, 1, "{r:?}");
        assert!(r.max_lag_ms >= 8.0, "{r:?}");
    }
}
