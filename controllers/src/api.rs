//! The contract between a joint controller and the lockstep shell.
//!
//! A controller never reads a clock and never talks to the transport. The shell calls it at
//! rendezvous only: [`JointController::begin_iteration`] at the start of each leg step
//! iteration (the plant has just reset the joint to rest, (3.8)), and
//! [`JointController::on_sample`] at each sample instant the controller asked for. Times are
//! offsets from the start of the current iteration: integer nanoseconds for rendezvous,
//! `f64` seconds for switching instants (which may fall anywhere, not on a grid).

use nalgebra::{DMatrix, DVector, RowDVector};

/// What the plant applies to one joint from the rendezvous at which it is returned.
#[derive(Debug, Clone, PartialEq)]
pub enum Program {
    /// Keep applying the current program.
    Keep,
    /// On-off drive (3.12): `initial_on` holds from now; each instant in `toggles_s`
    /// (seconds after now, non-decreasing, finite, >= 0) flips the level; after the last
    /// toggle the level persists until the next program.
    OnOff {
        initial_on: bool,
        toggles_s: Vec<f64>,
    },
    /// Analog drive: hold `volts` (clamped by the plant to [0, u_max]) until the next program.
    Analog { volts: f64 },
}

/// Sample instants a controller asks for in one iteration: `count` samples at
/// `first_ns + i * period_ns` after the iteration start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SamplePlan {
    pub first_ns: u64,
    pub period_ns: u64,
    pub count: u32,
    /// `false`: the instants are rendezvous only — no measurement is taken and no sensing
    /// energy spent (`on_sample` gets NaN). Lets an analog controller replay a recorded
    /// voltage sequence with its sensor off (§5.1).
    pub measure: bool,
}

impl SamplePlan {
    pub const NONE: SamplePlan = SamplePlan {
        first_ns: 0,
        period_ns: 0,
        count: 0,
        measure: true,
    };

    /// The plan two joints of one leg can share (a leg is sampled once per instant, all its
    /// joints together): equal plans, or either one if the other asks for no samples. `None`
    /// if they conflict.
    pub fn shared_with(self, other: SamplePlan) -> Option<SamplePlan> {
        if other.count == 0 || self == other {
            Some(self)
        } else if self.count == 0 {
            Some(other)
        } else {
            None
        }
    }

    /// Offset of sample `i` after the iteration start.
    pub fn offset_ns(&self, i: u32) -> u64 {
        self.first_ns + u64::from(i) * self.period_ns
    }
}

/// The program and sample requests for one iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationPlan {
    pub program: Program,
    pub samples: SamplePlan,
}

/// What a controller reports about the iteration that just ended (called by the shell right
/// before `begin_iteration` of the next one, and at the end of the run).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IterationReport {
    /// 1-based iteration index the report is about.
    pub iteration: u64,
    /// The controller's own cost for that iteration ((3.19) for HA, (3.41) for SAA, mean
    /// squared tracking error for LQG/PWM), NaN when it took no measurement.
    pub cost: f64,
    /// The controller's error measure for convergence (HA: max(|y_p − r|, |y_s − y_p|,
    /// |y_d − r|); SAA: |y_f − r|; LQG/PWM: |y(t_end) − r|), NaN when not measured.
    pub error: f64,
    /// Whether the controller asked for measurements in that iteration.
    pub sensing_on: bool,
    /// Whether the convergence criterion held at the end of that iteration.
    pub converged: bool,
    /// Measurements used in that iteration.
    pub measurements: u32,
}

/// What a controller's [`IterationReport::cost`] measures, hence its unit (issue 17: CSV
/// column names carry it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CostMeasure {
    /// A squared output error (SAA's (3.41), LQG/PWM's mean squared error, open loop): in the
    /// output unit squared.
    #[default]
    Squared,
    /// A mean of absolute output errors (HA's (3.19)): in the output unit.
    Absolute,
}

/// One on-off adaptive (or baseline) controller of one leg joint.
pub trait JointController: Send {
    /// Short name for reports: "ha", "saa", "lqg", "pwm", "open-loop".
    fn kind(&self) -> &'static str;
    /// Start iteration `k` (1-based).
    fn begin_iteration(&mut self, k: u64) -> IterationPlan;
    /// Sample `index` (0-based within the iteration) measured `offset_ns` after the iteration
    /// start with value `y` (output units, noise included). Returns what to apply from now.
    fn on_sample(&mut self, index: u32, offset_ns: u64, y: f64) -> Program;
    /// Report about the last finished iteration (see [`IterationReport`]).
    fn report(&self) -> IterationReport;
    /// Switching instants of the current schedule (seconds after iteration start), for
    /// `iterations.csv`. Empty for analog controllers.
    fn schedule_s(&self) -> Vec<f64>;
    /// Switching instants of the controller's current estimate at the start of this
    /// iteration, where it differs from what it applies (SAA applies τ̂ + c_k·σ, a probe around
    /// its estimate τ̂): what a noise-free evaluation of the estimate needs (issue 17). By
    /// default the applied schedule.
    fn estimate_s(&self) -> Vec<f64> {
        self.schedule_s()
    }
    /// What [`IterationReport::cost`] measures (by default a squared error).
    fn cost_measure(&self) -> CostMeasure {
        CostMeasure::Squared
    }
    /// The feedback gains of a model-based baseline (LQG, PWM), for reports.
    fn gains(&self) -> Option<Gains> {
        None
    }
}

/// LQR gain K (convention u = u_ss − K·(x̂ − x_ss), normalised input u = V/u_max; the last
/// entry belongs to the input-disturbance state when the design has one) and steady-state
/// Kalman gain L in filter form x̂ = x̂⁻ + L·(y − C·x̂⁻).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    pub lqr: Vec<f64>,
    pub kalman: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_share_equal_plans_or_one_that_asks_for_none() {
        let at = |first_ns| SamplePlan {
            first_ns,
            period_ns: first_ns,
            count: 1,
            measure: true,
        };
        assert_eq!(at(3).shared_with(at(3)), Some(at(3)));
        assert_eq!(at(3).shared_with(SamplePlan::NONE), Some(at(3)));
        assert_eq!(SamplePlan::NONE.shared_with(at(3)), Some(at(3)));
        assert_eq!(at(3).shared_with(at(2)), None);
    }
}

/// The nominal linear model of a joint (plain nalgebra values; no plant-proc types).
#[derive(Debug, Clone, PartialEq)]
pub struct NominalModel {
    /// n × n.
    pub a: DMatrix<f64>,
    /// n, for the normalized input u ∈ [0, 1].
    pub b: DVector<f64>,
    /// 1 × n.
    pub c: RowDVector<f64>,
    /// Supply voltage (V): u = 1 ↔ u_max.
    pub u_max_v: f64,
}
