//! Heuristic adaptive (HA) on-off controller, §3.3.
//!
//! Input law (3.20): on on `[0, τp)`, off on `[τp, τs)`, then from `τs` a square wave at
//! `f_d` that is on for `τd` at the start of each period, until `t_N`; off after `t_N`.
//! Samples at `Ts, 2Ts, … ≤ t_N`: `y_p = y(t1)`, `y_s = y(t2)`, `y_d` = mean of `y(t3..tN)`
//! (§3.3.1.2). After each measured iteration, (3.18) with the change limits (3.17):
//!
//! ```text
//! τp ← τp + clamp(γp (r − y_p),      ±δτp,max)
//! τs ← τs + clamp(γs (y_s − y_p),    ±δτs,max)
//! τd ← τd + clamp(γd/f_d (r − y_d),  ±δτd,max)
//! ```
//!
//! then each τ is clamped to its configured range and to `0 ≤ τp ≤ τs ≤ t_N`,
//! `0 ≤ τd ≤ 1/f_d`. The τd gain is configured directly as the effective gain
//! `gamma_d_eff_s = γd/f_d` (seconds per unit error): §3.3.4's "γd = 0.008" works as this
//! effective gain (see notes/seed-reading.md). Cost (3.19):
//! `J = (|y_p − r| + |y_s − y_p| + |y_d − r|)/3`; error `max(|y_p − r|, |y_s − y_p|, |y_d − r|)`.

use serde::{Deserialize, Serialize};

use crate::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};
use crate::fields::{ConfigError, Fields, s_to_ns};
use crate::kind::{ControllerParams, KindDef, KindTable, Reach, Target};
use crate::lqg::NominalModel;
use crate::open_loop::OnOffSchedule;
use crate::sensing_off::{ConvergenceStats, Mode, SensingOff, SensingOffParams, Verdict};

/// `[controller.ha]`. Times in seconds, except the sample period (ns).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct HaParams {
    /// Target output r (output units), finite. Default 0.5.
    pub r: f64,
    /// Initial pulse length τp¹ (s). Default 0.002.
    pub tau_p_s: f64,
    /// Initial standby end τs¹ (s). Default 0.010.
    pub tau_s_s: f64,
    /// Initial duty on-time τd¹ (s). Default 0.001.
    pub tau_d_s: f64,
    /// γp (s per unit error), [0, 1]. Default 0.009.
    pub gamma_p: f64,
    /// γs (s per unit error), [0, 1]. Default 0.008 (§3.3.4).
    pub gamma_s: f64,
    /// Effective τd gain γd/f_d of (3.18) (s per unit error), [0, 1]. Default 0.008.
    pub gamma_d_eff_s: f64,
    /// Duty switching frequency f_d (Hz), (0, 1e6]. Default 150.
    pub f_d_hz: f64,
    /// Sample period Ts (ns), ≥ 1000. Default 8 300 000 (8.3 ms, 120 Hz).
    pub sample_period_ns: u64,
    /// Step duration t_N (s), (0, 10], must hold at least 3 samples. Default 0.05.
    pub step_duration_s: f64,
    /// δτp,max of (3.17) (s), (0, 10]. Default 0.005.
    pub max_change_p_s: f64,
    /// δτs,max of (3.17) (s), (0, 10]. Default 0.005.
    pub max_change_s_s: f64,
    /// δτd,max of (3.17) (s), (0, 10]. Default 0.005.
    pub max_change_d_s: f64,
    /// Allowed range of τp (s), within [0, 10]. Default [0, 10].
    pub tau_p_range_s: [f64; 2],
    /// Allowed range of τs (s), within [0, 10]. Default [0, 10].
    pub tau_s_range_s: [f64; 2],
    /// Allowed range of τd (s), within [0, 10]. Default [0, 10].
    pub tau_d_range_s: [f64; 2],
    /// Sensing off after convergence (§5.1).
    pub sensing_off: SensingOffParams,
}

impl Default for HaParams {
    fn default() -> Self {
        HaParams {
            r: 0.5,
            tau_p_s: 0.002,
            tau_s_s: 0.010,
            tau_d_s: 0.001,
            gamma_p: 0.009,
            gamma_s: 0.008,
            gamma_d_eff_s: 0.008,
            f_d_hz: 150.0,
            sample_period_ns: models::defaults::HA_SAMPLE_PERIOD_NS,
            step_duration_s: 0.05,
            max_change_p_s: 0.005,
            max_change_s_s: 0.005,
            max_change_d_s: 0.005,
            tau_p_range_s: [0.0, 10.0],
            tau_s_range_s: [0.0, 10.0],
            tau_d_range_s: [0.0, 10.0],
            sensing_off: SensingOffParams::default(),
        }
    }
}

impl HaParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = Fields("controller.ha");
        let t = crate::keys::HA;
        let at = |k: &str| match k {
            "step_duration_s" => self.step_duration_s,
            "tau_p_s" => self.tau_p_s,
            "f_d_hz" => self.f_d_hz,
            _ => f64::NAN,
        };
        f.def(t, "r", self.r, &at)?;
        f.def(t, "step_duration_s", self.step_duration_s, &at)?;
        f.def(t, "tau_p_s", self.tau_p_s, &at)?;
        f.def(t, "tau_s_s", self.tau_s_s, &at)?;
        f.def(t, "f_d_hz", self.f_d_hz, &at)?;
        f.def(t, "tau_d_s", self.tau_d_s, &at)?;
        f.def(t, "gamma_p", self.gamma_p, &at)?;
        f.def(t, "gamma_s", self.gamma_s, &at)?;
        f.def(t, "gamma_d_eff_s", self.gamma_d_eff_s, &at)?;
        f.def(t, "sample_period_ns", self.sample_period_ns as f64, &at)?;
        if self.sample_count() < 3 {
            return Err(ConfigError::invalid(
                f.name("sample_period_ns"),
                "step_duration_s must hold at least 3 samples (y_p, y_s, y_d)",
            ));
        }
        f.def(t, "max_change_p_s", self.max_change_p_s, &at)?;
        f.def(t, "max_change_s_s", self.max_change_s_s, &at)?;
        f.def(t, "max_change_d_s", self.max_change_d_s, &at)?;
        f.range("tau_p_range_s", self.tau_p_range_s, 0.0, 10.0)?;
        f.range("tau_s_range_s", self.tau_s_range_s, 0.0, 10.0)?;
        f.range("tau_d_range_s", self.tau_d_range_s, 0.0, 10.0)?;
        self.sensing_off.validate("controller.ha.sensing_off")
    }

    /// Samples per iteration: every `Ts` up to and including `t_N`.
    pub fn sample_count(&self) -> u32 {
        if self.sample_period_ns == 0 {
            return 0;
        }
        (s_to_ns(self.step_duration_s) / self.sample_period_ns).min(u64::from(u32::MAX)) as u32
    }

    /// The on-off schedule (3.20) for switching times `tau = [τp, τs, τd]`.
    pub fn schedule(&self, tau: [f64; 3]) -> OnOffSchedule {
        let [tp, ts, td] = tau;
        let t_n = self.step_duration_s;
        let period = 1.0 / self.f_d_hz;
        let mut on = vec![(0.0, tp.min(t_n))];
        let mut i = 0u64;
        loop {
            let start = ts + i as f64 * period;
            if start >= t_n {
                break;
            }
            on.push((start, (start + td).min(t_n)));
            i += 1;
        }
        OnOffSchedule::from_on_intervals(&on)
    }

    /// Clamps `tau` to the configured ranges and to `0 ≤ τp ≤ τs ≤ t_N`, `0 ≤ τd ≤ 1/f_d`.
    pub fn clamp(&self, tau: [f64; 3]) -> [f64; 3] {
        let t_n = self.step_duration_s;
        let c = |v: f64, r: [f64; 2], lo: f64, hi: f64| v.clamp(r[0], r[1]).clamp(lo, hi.max(lo));
        let tp = c(tau[0], self.tau_p_range_s, 0.0, t_n);
        let ts = c(tau[1], self.tau_s_range_s, tp, t_n);
        let td = c(tau[2], self.tau_d_range_s, 0.0, 1.0 / self.f_d_hz);
        [tp, ts, td]
    }

    /// One adaptation step (3.18) with the limits (3.17) and the clamps of [`Self::clamp`].
    pub fn adapt(&self, tau: [f64; 3], m: &HaMeasurement) -> [f64; 3] {
        let step = |g: f64, e: f64, max: f64| (g * e).clamp(-max, max);
        self.clamp([
            tau[0] + step(self.gamma_p, self.r - m.y_p, self.max_change_p_s),
            tau[1] + step(self.gamma_s, m.y_s - m.y_p, self.max_change_s_s),
            tau[2] + step(self.gamma_d_eff_s, self.r - m.y_d, self.max_change_d_s),
        ])
    }
}

/// The three measurements of one iteration (§3.3.1.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HaMeasurement {
    pub y_p: f64,
    pub y_s: f64,
    pub y_d: f64,
}

impl HaMeasurement {
    /// From the samples `y(t1..tN)` (at least 3).
    pub fn from_samples(y: &[f64]) -> Self {
        let rest = &y[2..];
        HaMeasurement {
            y_p: y[0],
            y_s: y[1],
            y_d: rest.iter().sum::<f64>() / rest.len() as f64,
        }
    }

    /// `max(|y_p − r|, |y_s − y_p|, |y_d − r|)`.
    pub fn error(&self, r: f64) -> f64 {
        (self.y_p - r)
            .abs()
            .max((self.y_s - self.y_p).abs())
            .max((self.y_d - r).abs())
    }

    /// (3.19): `(|y_p − r| + |y_s − y_p| + |y_d − r|) / 3`.
    pub fn cost(&self, r: f64) -> f64 {
        ((self.y_p - r).abs() + (self.y_s - self.y_p).abs() + (self.y_d - r).abs()) / 3.0
    }
}

/// The HA controller: immutable [`HaParams`] plus its adaptation state.
#[derive(Debug, Clone)]
pub struct HaController {
    params: HaParams,
    tau: [f64; 3],
    samples: Vec<f64>,
    got: Vec<bool>,
    received: u32,
    last: Option<HaMeasurement>,
    sensing: SensingOff,
    report: IterationReport,
}

impl HaController {
    pub fn new(params: HaParams) -> Result<Self, ConfigError> {
        params.validate()?;
        let tau = params.clamp([params.tau_p_s, params.tau_s_s, params.tau_d_s]);
        let n = params.sample_count() as usize;
        Ok(HaController {
            sensing: SensingOff::new(params.sensing_off),
            params,
            tau,
            samples: vec![f64::NAN; n],
            got: vec![false; n],
            received: 0,
            last: None,
            report: IterationReport::default(),
        })
    }

    pub fn params(&self) -> &HaParams {
        &self.params
    }

    /// Current switching times `[τp, τs, τd]` (s).
    pub fn tau(&self) -> [f64; 3] {
        self.tau
    }

    /// Measurements of the last measured iteration.
    pub fn last_measurement(&self) -> Option<HaMeasurement> {
        self.last
    }

    pub fn stats(&self) -> ConvergenceStats {
        self.sensing.stats()
    }

    /// Whether sensing is off (converged, replaying).
    pub fn converged(&self) -> bool {
        self.sensing.is_off()
    }

    fn finish(&mut self) {
        let m = HaMeasurement::from_samples(&self.samples);
        let r = self.params.r;
        let k = self.report.iteration;
        let error = m.error(r);
        self.last = Some(m);
        self.report.cost = m.cost(r);
        self.report.error = error;
        match self.sensing.record(k, error) {
            // A non-finite sample (sensor fault) never reaches τ.
            Verdict::Adapt | Verdict::Resume if error.is_finite() => {
                self.tau = self.params.adapt(self.tau, &m)
            }
            _ => {}
        }
        self.report.converged = self.sensing.is_off();
    }
}

impl JointController for HaController {
    fn kind(&self) -> &'static str {
        "ha"
    }

    fn cost_measure(&self) -> crate::api::CostMeasure {
        crate::api::CostMeasure::Absolute
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        let mode = self.sensing.begin();
        let measure = mode != Mode::Replay;
        self.samples.fill(f64::NAN);
        self.got.fill(false);
        self.received = 0;
        self.report = IterationReport {
            iteration: k,
            cost: f64::NAN,
            error: f64::NAN,
            sensing_on: measure,
            converged: self.sensing.is_off(),
            measurements: 0,
        };
        let ts = self.params.sample_period_ns;
        IterationPlan {
            program: self.params.schedule(self.tau).to_program(),
            samples: if measure {
                SamplePlan {
                    first_ns: ts,
                    period_ns: ts,
                    count: self.params.sample_count(),
                    measure: true,
                }
            } else {
                SamplePlan::NONE
            },
        }
    }

    fn on_sample(&mut self, index: u32, _offset_ns: u64, y: f64) -> Program {
        let i = index as usize;
        if self.report.sensing_on && i < self.samples.len() && !self.got[i] {
            self.samples[i] = y;
            self.got[i] = true;
            self.received += 1;
            self.report.measurements += 1;
            self.sensing.count_measurements(1);
            if self.received as usize == self.samples.len() {
                self.finish();
            }
        }
        Program::Keep
    }

    fn report(&self) -> IterationReport {
        self.report
    }

    fn schedule_s(&self) -> Vec<f64> {
        let s = self.params.schedule(self.tau);
        s.toggles_s
    }
}

/// `[controller.ha]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "ha",
    rows: crate::keys::HA,
    note: "kind = \"ha\": the hybrid approach (§3.3)",
    children: &[&crate::sensing_off::TABLE],
};

/// The kind `ha`.
pub const KIND: KindDef = KindDef {
    name: "ha",
    tables: &[&TABLE],
};

impl ControllerParams for HaParams {
    fn validate(&self) -> Result<(), ConfigError> {
        HaParams::validate(self)
    }
    fn reference(&self) -> Option<f64> {
        Some(self.r)
    }
    fn target(&self) -> Option<Target> {
        let reach = Reach::Held;
        Some(Target {
            table: "ha",
            r: self.r,
            reach,
        })
    }
    fn sensing_off(&self) -> Option<SensingOffParams> {
        Some(self.sensing_off)
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        vec![("controller.ha.step_duration_s", self.step_duration_s)]
    }
    fn build(
        &self,
        _: Option<&NominalModel>,
        _: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        Ok(Box::new(HaController::new(self.clone())?))
    }
}
