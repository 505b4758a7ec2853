//! PWM baseline, §5.1 and Fig. 5.1: the LQG voltage command, held over each tick, is
//! compared with a rising sawtooth carrier at `carrier_hz`, phase-locked to the iteration
//! start (carrier periods start at `m / f_c`). With duty `D = V/u_max`, the input is on at
//! the start of each carrier period while the sawtooth is below `D`, and off from `D · T_c`.

use serde::{Deserialize, Serialize};

use crate::api::{IterationPlan, IterationReport, JointController, Program};
use crate::fields::{ConfigError, Fields, ns_to_s};
use crate::kind::{ControllerParams, KindDef, KindTable, Target};
use crate::lqg::{LqgController, LqgParams, NominalModel};
use crate::open_loop::OnOffSchedule;

/// `[controller.pwm]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PwmParams {
    /// Carrier frequency (Hz), (0, 1e8]. Default 5000 (§5.2.1; §5.3.1 uses 37 000).
    pub carrier_hz: f64,
}

impl Default for PwmParams {
    fn default() -> Self {
        PwmParams { carrier_hz: 5000.0 }
    }
}

impl PwmParams {
    /// §5.2.1 (macro testbed).
    pub const CARRIER_MACRO_HZ: f64 = 5000.0;
    /// §5.3.1 (MEMS leg).
    pub const CARRIER_MEMS_HZ: f64 = 37_000.0;

    pub fn validate(&self) -> Result<(), ConfigError> {
        Fields("controller.pwm").fixed(crate::keys::PWM, "carrier_hz", self.carrier_hz)
    }
}

/// The on-off schedule over `[t0, t0 + duration)` (seconds after the iteration start) for a
/// constant duty, expressed relative to `t0`. Duty ≤ 0: off; ≥ 1: on.
pub fn pwm_schedule(t0_s: f64, duration_s: f64, duty: f64, carrier_hz: f64) -> OnOffSchedule {
    if duty.is_nan() || duty <= 0.0 {
        return OnOffSchedule::default();
    }
    if duty >= 1.0 {
        return OnOffSchedule {
            initial_on: true,
            toggles_s: Vec::new(),
        };
    }
    let tc = 1.0 / carrier_hz;
    let end = t0_s + duration_s;
    let x = t0_s * carrier_hz;
    let mut m = x.floor();
    if x - m > 1.0 - 1e-9 {
        m += 1.0;
    }
    // The period containing t0 may have started just before it.
    let mut j = (m - 1.0).max(0.0) as u64;
    let mut on = Vec::new();
    loop {
        let start = j as f64 * tc;
        if start >= end {
            break;
        }
        let stop = start + duty * tc;
        let (a, b) = (start.max(t0_s), stop.min(end));
        if b > a {
            on.push((a - t0_s, b - t0_s));
        }
        j += 1;
    }
    OnOffSchedule::from_on_intervals(&on)
}

/// The PWM controller: an LQG command generator plus the carrier comparison.
#[derive(Debug, Clone)]
pub struct PwmController {
    lqg: LqgController,
    params: PwmParams,
    u_max_v: f64,
    ts_s: f64,
    duties: Vec<f64>,
    schedule: Vec<f64>,
    replaying: bool,
}

impl PwmController {
    pub fn new(
        lqg: LqgParams,
        params: PwmParams,
        model: &NominalModel,
    ) -> Result<Self, ConfigError> {
        params.validate()?;
        let ts_s = ns_to_s(lqg.sample_period_ns);
        Ok(PwmController {
            lqg: LqgController::new(lqg, model)?,
            params,
            u_max_v: model.u_max_v,
            ts_s,
            duties: Vec::new(),
            schedule: Vec::new(),
            replaying: false,
        })
    }

    pub fn params(&self) -> &PwmParams {
        &self.params
    }

    /// The command generator (gains, design).
    pub fn lqg(&self) -> &LqgController {
        &self.lqg
    }

    /// Duties (0..1) of the first iteration, one per tick.
    pub fn recorded_duties(&self) -> &[f64] {
        &self.duties
    }

    /// The whole-iteration schedule replaying the recorded duties (sensing off, §5.1).
    pub fn replay_schedule(&self) -> OnOffSchedule {
        let mut on = Vec::new();
        for (i, &d) in self.duties.iter().enumerate() {
            let t0 = i as f64 * self.ts_s;
            let s = pwm_schedule(t0, self.ts_s, d, self.params.carrier_hz);
            let mut level = s.initial_on;
            let mut last = 0.0;
            for &t in s.toggles_s.iter().chain(std::iter::once(&self.ts_s)) {
                if level && t > last {
                    on.push((t0 + last, t0 + t));
                }
                level = !level;
                last = t;
            }
        }
        OnOffSchedule::from_on_intervals(&on)
    }
}

impl JointController for PwmController {
    fn kind(&self) -> &'static str {
        "pwm"
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        let mut plan = self.lqg.begin_iteration(k);
        self.replaying = self.lqg.params().replay_after_first && k > 1 && !self.duties.is_empty();
        if k == 1 {
            self.duties.clear();
        }
        self.schedule.clear();
        plan.program = Program::OnOff {
            initial_on: false,
            toggles_s: Vec::new(),
        };
        if self.replaying {
            // Sensing off (§5.1): the LQG's tick plan without measurements; each tick
            // applies its recorded duty (one iteration's PWM exceeds one message).
            self.schedule = self.replay_schedule().toggles_s;
        }
        plan
    }

    fn on_sample(&mut self, index: u32, offset_ns: u64, y: f64) -> Program {
        if self.replaying {
            if index + 1 >= self.lqg.params().sample_count() {
                return Program::OnOff {
                    initial_on: false,
                    toggles_s: Vec::new(),
                };
            }
            let duty = self.duties.get(index as usize).copied().unwrap_or(0.0);
            let t0 = ns_to_s(offset_ns);
            return pwm_schedule(t0, self.ts_s, duty, self.params.carrier_hz).to_program();
        }
        let Program::Analog { volts } = self.lqg.on_sample(index, offset_ns, y) else {
            return Program::Keep;
        };
        let duty = (volts / self.u_max_v).clamp(0.0, 1.0);
        let last = index + 1 >= self.lqg.params().sample_count();
        if last {
            return Program::OnOff {
                initial_on: false,
                toggles_s: Vec::new(),
            };
        }
        if self.lqg.report().iteration == 1 {
            self.duties.push(duty);
        }
        let t0 = ns_to_s(offset_ns);
        let s = pwm_schedule(t0, self.ts_s, duty, self.params.carrier_hz);
        self.schedule.extend(s.toggles_s.iter().map(|t| t + t0));
        s.to_program()
    }

    fn report(&self) -> IterationReport {
        let mut r = self.lqg.report();
        if self.replaying {
            r.sensing_on = false;
            r.measurements = 0;
        }
        r
    }

    fn schedule_s(&self) -> Vec<f64> {
        self.schedule.clone()
    }

    fn gains(&self) -> Option<crate::api::Gains> {
        self.lqg.gains()
    }
}

/// `[controller.pwm]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "pwm",
    rows: crate::keys::PWM,
    note: "kind = \"pwm\" (with [controller.lqg])",
    children: &[],
};

/// The kind `pwm`: the LQG voltage command on a carrier.
pub const KIND: KindDef = KindDef {
    name: "pwm",
    tables: &[&crate::lqg::TABLE, &TABLE],
};

/// PWM's parameters: `[controller.lqg]` for the voltage command, `[controller.pwm]` for the
/// carrier.
#[derive(Debug, Clone, Copy)]
pub struct PwmWithLqg<'a> {
    pub lqg: &'a LqgParams,
    pub pwm: &'a PwmParams,
}

impl ControllerParams for PwmWithLqg<'_> {
    fn validate(&self) -> Result<(), ConfigError> {
        self.lqg.validate()?;
        self.pwm.validate()
    }
    fn reference(&self) -> Option<f64> {
        Some(self.lqg.r)
    }
    fn target(&self) -> Option<Target> {
        ControllerParams::target(self.lqg)
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        ControllerParams::latest_instants(self.lqg)
    }
    fn build(
        &self,
        model: Option<&NominalModel>,
        _: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        let m = model.ok_or(ConfigError::MissingModel { kind: "pwm" })?;
        let c = PwmController::new(self.lqg.clone(), self.pwm.clone(), m)?;
        Ok(Box::new(c))
    }
}
