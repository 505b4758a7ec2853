//! On-off schedules (3.12)–(3.14) and the open-loop prober: a fixed schedule from the
//! configuration, no adaptation, reporting the measured samples.

use serde::{Deserialize, Serialize};

use crate::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};
use crate::fields::{ConfigError, Fields};
use crate::kind::{ControllerParams, KindDef, KindTable};
use crate::lqg::NominalModel;

/// An on-off input (3.12) over one iteration: `initial_on` from t = 0, each instant of
/// `toggles_s` (seconds after the iteration start, non-decreasing, finite, ≥ 0) flips it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OnOffSchedule {
    pub initial_on: bool,
    pub toggles_s: Vec<f64>,
}

impl OnOffSchedule {
    /// The schedule that is on exactly on the union of `intervals` (`[start, end)` seconds).
    /// Empty intervals are dropped and touching ones merged, so no two toggles coincide.
    pub fn from_on_intervals(intervals: &[(f64, f64)]) -> Self {
        let mut iv: Vec<(f64, f64)> = intervals
            .iter()
            .copied()
            .filter(|(a, b)| b > a)
            .map(|(a, b)| (a.max(0.0), b))
            .filter(|(a, b)| b > a)
            .collect();
        iv.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut merged: Vec<(f64, f64)> = Vec::with_capacity(iv.len());
        for (a, b) in iv {
            match merged.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        let mut out = OnOffSchedule::default();
        for (a, b) in merged {
            if a == 0.0 {
                out.initial_on = true;
            } else {
                out.toggles_s.push(a);
            }
            out.toggles_s.push(b);
        }
        out
    }

    /// The level just after `t` (toggles at exactly `t` included).
    pub fn level_after(&self, t: f64) -> bool {
        let flips = self.toggles_s.iter().filter(|&&x| x <= t).count();
        self.initial_on ^ (flips % 2 == 1)
    }

    /// The level at the end of the schedule (after every toggle).
    pub fn final_level(&self) -> bool {
        self.initial_on ^ (self.toggles_s.len() % 2 == 1)
    }

    /// Appends a toggle at `t_end` if the level is on there (end of motion: input off).
    pub fn ensure_off_at(&mut self, t_end: f64) {
        if self.final_level() {
            self.toggles_s.push(t_end);
        }
    }

    /// Total on-time within `[0, t_end)`.
    pub fn on_time(&self, t_end: f64) -> f64 {
        let mut level = self.initial_on;
        let mut last = 0.0;
        let mut total = 0.0;
        for &t in &self.toggles_s {
            let t = t.min(t_end);
            if level {
                total += t - last;
            }
            last = t;
            level = !level;
        }
        if level {
            total += t_end - last;
        }
        total
    }

    pub fn to_program(&self) -> Program {
        Program::OnOff {
            initial_on: self.initial_on,
            toggles_s: self.toggles_s.clone(),
        }
    }
}

/// `[controller.open_loop]`: a fixed schedule replayed every iteration.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct OpenLoopParams {
    /// Level from t = 0. Default `false`.
    pub initial_on: bool,
    /// Switching instants, seconds after the iteration start (non-decreasing, ≥ 0, ≤ 10 s).
    /// Default empty.
    pub toggles_s: Vec<f64>,
    /// First sample, ns after the iteration start. Default 0.
    pub sample_first_ns: u64,
    /// Sample period, ns (> 0 when `sample_count > 1`). Default 1 ms.
    pub sample_period_ns: u64,
    /// Number of samples per iteration (0..=100000). Default 0.
    pub sample_count: u32,
    /// Optional reference (output units): when set, the reported error is |y_last − r|.
    pub r: Option<f64>,
}

impl Default for OpenLoopParams {
    fn default() -> Self {
        OpenLoopParams {
            initial_on: false,
            toggles_s: Vec::new(),
            sample_first_ns: 0,
            sample_period_ns: 1_000_000,
            sample_count: 0,
            r: None,
        }
    }
}

impl OpenLoopParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = Fields("controller.open_loop");
        let mut prev = 0.0;
        for &t in &self.toggles_s {
            f.closed("toggles_s", t, prev, 10.0)?;
            prev = t;
        }
        let t = crate::keys::OPEN_LOOP;
        f.fixed(t, "sample_count", f64::from(self.sample_count))?;
        if self.sample_count > 1 {
            f.fixed(t, "sample_period_ns", self.sample_period_ns as f64)?;
        }
        if let Some(r) = self.r {
            f.fixed(t, "r", r)?;
        }
        Ok(())
    }
}

/// The open-loop prober.
#[derive(Debug, Clone)]
pub struct OpenLoopController {
    params: OpenLoopParams,
    samples: Vec<f64>,
    report: IterationReport,
}

impl OpenLoopController {
    pub fn new(params: OpenLoopParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(OpenLoopController {
            params,
            samples: Vec::new(),
            report: IterationReport::default(),
        })
    }

    pub fn params(&self) -> &OpenLoopParams {
        &self.params
    }

    /// Samples measured in the current (or last) iteration, in index order.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }
}

impl JointController for OpenLoopController {
    fn kind(&self) -> &'static str {
        "open-loop"
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        self.samples.clear();
        let p = &self.params;
        self.report = IterationReport {
            iteration: k,
            cost: f64::NAN,
            error: f64::NAN,
            sensing_on: p.sample_count > 0,
            converged: false,
            measurements: 0,
        };
        IterationPlan {
            program: Program::OnOff {
                initial_on: p.initial_on,
                toggles_s: p.toggles_s.clone(),
            },
            samples: SamplePlan {
                first_ns: p.sample_first_ns,
                period_ns: p.sample_period_ns,
                count: p.sample_count,
                measure: true,
            },
        }
    }

    fn on_sample(&mut self, _index: u32, _offset_ns: u64, y: f64) -> Program {
        self.samples.push(y);
        self.report.measurements += 1;
        if let Some(r) = self.params.r {
            self.report.error = (y - r).abs();
            self.report.cost = 0.5 * (y - r) * (y - r);
        }
        Program::Keep
    }

    fn report(&self) -> IterationReport {
        self.report
    }

    fn schedule_s(&self) -> Vec<f64> {
        self.params.toggles_s.clone()
    }
}

/// `[controller.open_loop]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "open_loop",
    rows: crate::keys::OPEN_LOOP,
    note: "kind = \"open-loop\"",
    children: &[],
};

/// The kind `open-loop`.
pub const KIND: KindDef = KindDef {
    name: "open-loop",
    tables: &[&TABLE],
};

impl ControllerParams for OpenLoopParams {
    fn validate(&self) -> Result<(), ConfigError> {
        OpenLoopParams::validate(self)
    }
    /// Its r only labels errors: there is no target to reach.
    fn reference(&self) -> Option<f64> {
        self.r
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        let last = crate::kind::last(&self.toggles_s);
        (last.into_iter())
            .map(|t| ("controller.open_loop.toggles_s", t))
            .collect()
    }
    fn build(
        &self,
        _: Option<&NominalModel>,
        _: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        Ok(Box::new(OpenLoopController::new(self.clone())?))
    }
}
