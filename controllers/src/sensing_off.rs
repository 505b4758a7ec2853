//! "Sensing off after convergence" (§4.3.4, §5.1), shared by HA and SAA.
//!
//! Once the controller's error stays within `tolerance` for `hold_iterations` consecutive
//! measured iterations, it stops asking for samples and replays the converged schedule
//! open-loop (SAA: the unperturbed τ̂); the measurement that completed the hold is not used
//! for adaptation, so the replayed schedule is the one that was measured within tolerance.
//! Every `recheck_every`-th open-loop iteration (0 = never) is measured again; if its error
//! exceeds `tolerance`, adaptation resumes with that measurement (the hold count restarts).

use serde::{Deserialize, Serialize};

use crate::fields::{ConfigError, Fields};

/// `[controller.<kind>.sensing_off]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingOffParams {
    /// Convergence tolerance on the controller's error measure (output units), (0, 10].
    /// Default 0.01.
    pub tolerance: f64,
    /// Consecutive measured iterations within `tolerance` before sensing turns off
    /// (0 = never turn sensing off). Default 3.
    pub hold_iterations: u32,
    /// Every `recheck_every`-th open-loop iteration is a measured re-check (0 = never).
    /// Default 0.
    pub recheck_every: u32,
}

impl Default for SensingOffParams {
    fn default() -> Self {
        SensingOffParams {
            tolerance: 0.01,
            hold_iterations: 3,
            recheck_every: 0,
        }
    }
}

impl SensingOffParams {
    /// Sensing never turns off.
    pub const ALWAYS_ON: SensingOffParams = SensingOffParams {
        tolerance: 0.01,
        hold_iterations: 0,
        recheck_every: 0,
    };

    /// `prefix` is the dotted name of this table, e.g. `controller.ha.sensing_off`.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let f = Fields(prefix);
        let t = crate::keys::SENSING_OFF;
        f.fixed(t, "tolerance", self.tolerance)?;
        f.fixed(t, "hold_iterations", f64::from(self.hold_iterations))?;
        f.fixed(t, "recheck_every", f64::from(self.recheck_every))
    }
}

/// What the controller does in an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Measure and adapt.
    Adapt,
    /// Replay the converged schedule, no measurement.
    Replay,
    /// Replay the converged schedule and measure once to re-check it.
    Recheck,
}

/// Outcome of a measured iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Keep adapting with this measurement.
    Adapt,
    /// Within tolerance long enough (or re-check passed): do not adapt, replay from now on.
    Converged,
    /// A re-check failed: adapt with this measurement, sensing stays on.
    Resume,
}

/// Counters for reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ConvergenceStats {
    /// First iteration (1-based) after which sensing turned off, if it did.
    pub converged_at: Option<u64>,
    /// First iteration whose error was within tolerance.
    pub first_within_tolerance: Option<u64>,
    /// Iterations that took measurements.
    pub measured_iterations: u64,
    /// Samples taken in total.
    pub measurements: u64,
    /// Re-check iterations, and how many of them failed.
    pub rechecks: u64,
    pub recheck_failures: u64,
}

/// The policy's state.
#[derive(Debug, Clone, PartialEq)]
pub struct SensingOff {
    params: SensingOffParams,
    consecutive: u32,
    off: bool,
    open_loop_count: u32,
    mode: Mode,
    stats: ConvergenceStats,
}

impl SensingOff {
    pub fn new(params: SensingOffParams) -> Self {
        SensingOff {
            params,
            consecutive: 0,
            off: false,
            open_loop_count: 0,
            mode: Mode::Adapt,
            stats: ConvergenceStats::default(),
        }
    }

    pub fn params(&self) -> &SensingOffParams {
        &self.params
    }

    /// Decides the mode of the iteration that starts now.
    pub fn begin(&mut self) -> Mode {
        self.mode = if !self.off {
            Mode::Adapt
        } else {
            self.open_loop_count += 1;
            let every = self.params.recheck_every;
            if every > 0 && self.open_loop_count.is_multiple_of(every) {
                Mode::Recheck
            } else {
                Mode::Replay
            }
        };
        self.mode
    }

    /// The mode of the current iteration.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Whether the controller is in the converged (sensing-off) state.
    pub fn is_off(&self) -> bool {
        self.off
    }

    /// Forces the converged state (e.g. SAA termination, Step 9).
    pub fn force_off(&mut self, iteration: u64) {
        if !self.off {
            self.off = true;
            self.open_loop_count = 0;
            self.stats.converged_at.get_or_insert(iteration);
        }
    }

    /// Counts `n` samples of the current iteration.
    pub fn count_measurements(&mut self, n: u32) {
        self.stats.measurements += u64::from(n);
    }

    /// Records the error of a measured iteration (call once per measured iteration).
    pub fn record(&mut self, iteration: u64, error: f64) -> Verdict {
        self.stats.measured_iterations += 1;
        let ok = error.is_finite() && error <= self.params.tolerance;
        if ok {
            self.stats.first_within_tolerance.get_or_insert(iteration);
        }
        match self.mode {
            Mode::Recheck => {
                self.stats.rechecks += 1;
                if ok {
                    Verdict::Converged
                } else {
                    self.stats.recheck_failures += 1;
                    self.off = false;
                    self.consecutive = 0;
                    Verdict::Resume
                }
            }
            Mode::Adapt | Mode::Replay => {
                self.consecutive = if ok { self.consecutive + 1 } else { 0 };
                let hold = self.params.hold_iterations;
                if hold > 0 && self.consecutive >= hold {
                    self.force_off(iteration);
                    Verdict::Converged
                } else {
                    Verdict::Adapt
                }
            }
        }
    }

    pub fn stats(&self) -> ConvergenceStats {
        self.stats
    }
}

/// `[controller.<kind>.sensing_off]` in the scenario reference.
pub const TABLE: crate::table::KindTable = crate::table::KindTable {
    name: "sensing_off",
    rows: crate::keys::SENSING_OFF,
    note: "sensing off after convergence (§5.1)",
    children: &[],
};
