//! A sampled bang-bang (relay) law for one piezo joint, as a researcher would bring it to
//! piezogait: not one of the built-in controllers, written only against the public
//! [`JointController`] trait.
//!
//! Each iteration the joint starts driven (on). At `count` samples `period` apart it compares
//! the measured output y with the target r: at or above r it switches off, below it switches
//! on again. After the last sample the drive is off until the next iteration. Nothing adapts
//! from one iteration to the next: the law regulates within the iteration only, so it costs a
//! measurement per sample and at least one switch per crossing. Its error is the mean |y − r|
//! over the second half of the samples (the regulated part), and it reports itself converged
//! when that is below `tolerance`.

use controllers::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};

/// The law's parameters (`[controller.external.params]` of a scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangBangParams {
    /// Target output r (output units: rad for mems-leg).
    pub target: f64,
    /// Time between samples, ns.
    pub period_ns: u64,
    /// Samples per iteration (the first one `period_ns` after the iteration start).
    pub count: u32,
    /// Error below which an iteration counts as converged.
    pub tolerance: f64,
}

impl BangBangParams {
    /// Reads `target`, `period_us`, `count`, `tolerance` from `params` (all optional),
    /// refusing out-of-range values by name.
    pub fn from_json(params: &serde_json::Value) -> Result<Self, String> {
        let num = |key: &str, default: f64| match params.get(key) {
            None => Ok(default),
            Some(v) => v
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or(format!("params.{key} = {v}: allowed a finite number")),
        };
        let p = BangBangParams {
            target: num("target", 0.3)?,
            period_ns: (num("period_us", 50.0)? * 1e3).round() as u64,
            count: num("count", 40.0)? as u32,
            tolerance: num("tolerance", 0.02)?,
        };
        if p.period_ns == 0 || !(1..=100_000).contains(&p.count) || p.tolerance <= 0.0 {
            return Err(format!(
                "params {params}: allowed period_us > 0, count in 1..=100000, tolerance > 0"
            ));
        }
        Ok(p)
    }
}

/// The relay and what it keeps of the current iteration.
pub struct BangBang {
    p: BangBangParams,
    on: bool,
    iteration: u64,
    /// Switching instants of this iteration (s after its start), capacity reserved up front.
    switches: Vec<f64>,
    abs_error_sum: f64,
    sq_error_sum: f64,
    regulated: u32,
    report: IterationReport,
}

impl BangBang {
    pub fn new(p: BangBangParams) -> Self {
        BangBang {
            p,
            on: true,
            iteration: 0,
            switches: Vec::with_capacity(p.count as usize + 1),
            abs_error_sum: 0.0,
            sq_error_sum: 0.0,
            regulated: 0,
            report: IterationReport::default(),
        }
    }

    fn close(&mut self) {
        let n = f64::from(self.regulated.max(1));
        let error = self.abs_error_sum / n;
        self.report = IterationReport {
            iteration: self.iteration,
            cost: self.sq_error_sum / n,
            error,
            sensing_on: true,
            converged: error < self.p.tolerance,
            measurements: self.p.count,
        };
    }
}

impl JointController for BangBang {
    fn kind(&self) -> &'static str {
        "bang-bang"
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        self.iteration = k;
        self.on = true;
        self.switches.clear();
        self.abs_error_sum = 0.0;
        self.sq_error_sum = 0.0;
        self.regulated = 0;
        IterationPlan {
            program: Program::OnOff {
                initial_on: true,
                toggles_s: Vec::new(),
            },
            samples: SamplePlan {
                first_ns: self.p.period_ns,
                period_ns: self.p.period_ns,
                count: self.p.count,
                measure: true,
            },
        }
    }

    fn on_sample(&mut self, index: u32, offset_ns: u64, y: f64) -> Program {
        if index >= self.p.count / 2 {
            let e = y - self.p.target;
            self.abs_error_sum += e.abs();
            self.sq_error_sum += e * e;
            self.regulated += 1;
        }
        let last = index + 1 == self.p.count;
        let want_on = !last && y < self.p.target;
        if last {
            self.close();
        }
        if want_on == self.on {
            return Program::Keep;
        }
        self.on = want_on;
        self.switches.push(offset_ns as f64 * 1e-9);
        Program::OnOff {
            initial_on: want_on,
            toggles_s: Vec::new(),
        }
    }

    fn report(&self) -> IterationReport {
        self.report
    }

    fn schedule_s(&self) -> Vec<f64> {
        self.switches.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> BangBang {
        let p = BangBangParams::from_json(&serde_json::json!({"target": 0.3, "count": 4}));
        BangBang::new(p.unwrap())
    }

    #[test]
    fn switches_off_at_the_target_and_on_below_it() {
        let mut c = law();
        let plan = c.begin_iteration(1);
        assert_eq!(plan.samples.count, 4);
        assert!(matches!(
            plan.program,
            Program::OnOff {
                initial_on: true,
                ..
            }
        ));
        assert_eq!(c.on_sample(0, 50_000, 0.1), Program::Keep);
        let off = c.on_sample(1, 100_000, 0.31);
        assert!(matches!(
            off,
            Program::OnOff {
                initial_on: false,
                ..
            }
        ));
        let on = c.on_sample(2, 150_000, 0.29);
        assert!(matches!(
            on,
            Program::OnOff {
                initial_on: true,
                ..
            }
        ));
        // The last sample always ends the drive.
        let end = c.on_sample(3, 200_000, 0.1);
        assert!(matches!(
            end,
            Program::OnOff {
                initial_on: false,
                ..
            }
        ));
        let at = |ns: u64| ns as f64 * 1e-9;
        assert_eq!(c.schedule_s(), vec![at(100_000), at(150_000), at(200_000)]);
        let r = c.report();
        // Mean |y − r| over samples 2 and 3: (0.01 + 0.2) / 2.
        assert!((r.error - 0.105).abs() < 1e-12, "{r:?}");
        assert!(!r.converged);
        assert_eq!((r.iteration, r.measurements), (1, 4));
    }

    #[test]
    fn bad_params_are_named() {
        let e = BangBangParams::from_json(&serde_json::json!({"target": "high"})).unwrap_err();
        assert!(e.contains("params.target"), "{e}");
        let e = BangBangParams::from_json(&serde_json::json!({"count": 0})).unwrap_err();
        assert!(e.contains("count in 1..=100000"), "{e}");
    }
}
