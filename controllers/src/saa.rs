//! Stochastic approximation adaptive (SAA) on-off controller, §3.4.
//!
//! `Q` switching instants τ (3.38), each toggling the input level (3.40); the level on
//! `[0, τ1)` is `initial_on` (default off: (3.40) puts u = 1 on `[τ(2q−1), τ(2q))`, and
//! starting off also puts the reported optimum [0.5, 0.89, 1.27] ms closest to 0.3 rad; the
//! text never states the initial level, so it is a scenario option). At `t_f` the program
//! turns the input off if it is on (end of motion). One measurement per motion, at `t_f`.
//!
//! A leg step needs more than the adaptive rise: with `release_s` the level the instants
//! leave at `t_f` is held past `t_f` and these fixed toggles follow it (e.g. a shaped
//! release that puts the foot down). They are part of every motion but not adapted: the
//! objective stays `y(t_f) = r`.
//!
//! Every perturbed evaluation is one real motion: iteration k applies `τ̂_k + c_k σ_k`
//! (Step 4), measures `y_f` (Step 5), forms `Y = ½(y_f − r)²` (3.41)/(3.44) and updates τ̂.
//!
//! * `variant = "plain"`: one-measurement SPSA, `ĝ = Y/(c_k σ)` (3.43),
//!   `τ̂ ← τ̂ − a_k ĝ` (3.42).
//! * `variant = "secant"` (default): the same perturbed motions and one measurement each, but
//!   all measurements so far feed a Gaussian local linear model `y_f(τ̂ + Δ) ≈ y₀ + gᵀΔ`
//!   ([`LocalLinearModel`], recursive least squares with forgetting). The perturbations are
//!   Bernoulli ±1 drawn in balanced (Hadamard) blocks ([`spsa::BalancedBernoulli`]); the first
//!   Q + 1 motions only identify the model; from then on τ̂ takes the step minimizing the
//!   expected squared error of the next motion (a secant/Newton step on the scalar `y_f`,
//!   shrunk by the gradient uncertainty, ≤ `max_step_s`, active-set handling of the ordering
//!   and (3.46) constraints, [`spsa::constrained_newton_step`]). Once the slope is known the
//!   probe `c_k` shrinks so that it moves `y_f` by ≈ `probe_snr · noise_std`.
//!
//! What was tried (MEMS leg, r 0.3, τ¹ [0.7, 1.1, 1.7] ms, noise N(0, 0.01²), 100 seeds ×
//! 300 motions; "reach" = first motion whose noise-free y_f is within 0.01, "late" = share of
//! the last 50 motions within 0.01):
//!
//! | variant                                                  | reach median/p90 | late  |
//! |----------------------------------------------------------|------------------|-------|
//! | plain, a 1.3e-5, c 5e-5, A 2000                          | 32 / 58          | 49 %  |
//! | secant, plain Bernoulli σ, steps from motion 1           | 7 / 27           | 71 %  |
//! | + balanced σ, Q + 1 identification motions, active set   | 6 / 8            | 71 %  |
//! | + forgetting 0.995 (was 0.95), probe_snr 0.3 (was 1)     | 6 / 7            | 100 % |
//!
//! (the last row is the default; the first and last are re-measured by `tests/saa.rs` on
//! plant-proc's nominal `mems-leg`, the middle rows on the exact linear (3.58)).
//!
//! Repeated Bernoulli patterns identify nothing new, and a secant step along one random
//! direction led some runs to τ2 ≈ τ3, where the step pushes two instants across each other
//! and sorting undoes it (hence the active set). Stepping after 1–3 motions instead of Q + 1
//! gave p90 9–10. With forgetting 0.95 the model's y₀ chases the noise. Both variants end
//! with τ̂ within 0.01 in ≥ 99 % of runs; plain's perturbed motions stay ±0.01–0.03 off.
//!
//! After each update: clamp to `[0, t_f]`, sort (the toggle set, hence the motion, is the
//! same), and apply (3.46) (`τ̂ ≤ τ¹` componentwise when the first measured `y_f > r`).
//! Step 9: terminate when the step `‖Δτ̂‖∞ < step_bound_s` or after `max_iterations`
//! perturbed motions; then replay τ̂ unperturbed (sensing off, see [`crate::sensing_off`]).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};
use crate::fields::{ConfigError, Fields, s_to_ns};
use crate::kind::{ControllerParams, KindDef, KindTable, Reach, Target};
use crate::lqg::NominalModel;
use crate::open_loop::OnOffSchedule;
use crate::sensing_off::{ConvergenceStats, Mode, SensingOff, SensingOffParams, Verdict};
use crate::spsa::{self, GainSequence, LocalLinearModel};

/// Which update rule SAA uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SaaVariant {
    /// One-measurement SPSA (3.42)–(3.44) as in the dissertation.
    Plain,
    /// Same motions and single measurement; local linear model + expected-Newton step.
    #[default]
    Secant,
}

/// `[controller.saa]`. Times in seconds.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SaaParams {
    /// Target output at `t_f` (output units), finite. Default 0.3.
    pub r: f64,
    /// Initial switching instants τ¹ (s), 1..=64 of them, non-decreasing in `[0, t_f]`.
    /// Default [0.7e-3, 1.1e-3, 1.7e-3] (§3.4.3).
    pub tau_init_s: Vec<f64>,
    /// Final (measurement) time `t_f` (s), (0, 10]. Default 0.002.
    pub t_f_s: f64,
    /// Input level on `[0, τ1)`. Default `false` (see the module doc).
    pub initial_on: bool,
    /// Fixed toggles after `t_f` (s), increasing, each > `t_f`; the input ends off after the
    /// last one (`initial_on` + instants + these toggles must be even). Empty (default): the
    /// input turns off at `t_f`.
    pub release_s: Vec<f64>,
    /// Update rule. Default `secant`.
    pub variant: SaaVariant,
    /// `a` of (3.42) (s² per unit cost), (0, 1]. Omitted: chosen by (3.45) after
    /// `calibration_motions` (plain variant only). Default omitted; §3.4.3 uses 1.3e-5.
    pub a: Option<f64>,
    /// `c` of (3.43) (s), (0, t_f]. Default 5e-5.
    pub c: f64,
    /// `A_g` of (3.42) (iterations), [0, 1e9]. Default 2000.
    pub a_g: f64,
    /// α of (3.42), (0, 2]. Default 0.602.
    pub alpha: f64,
    /// γ of (3.43), [0, 2]. Default 0.101.
    pub gamma: f64,
    /// (3.45): smallest desired change of τ̂ at k = 1 (s), (0, t_f]. Default 5e-6.
    pub desired_change_s: f64,
    /// (3.45): perturbed motions (at τ̂¹, no step) whose least-squares gradient fit gives
    /// `max|g⁰|`, [Q + 1, 1000]. Default 8.
    pub calibration_motions: u32,
    /// Step 9: stop when `‖Δτ̂‖∞` falls below this (s), [0, t_f]; 0 disables. Default 0.
    pub step_bound_s: f64,
    /// Step 9: stop after this many perturbed motions, [1, 1e9]. Default 1e6.
    pub max_iterations: u64,
    /// Apply constraint (3.46). Default `true`.
    pub constrain_346: bool,
    /// Secant: assumed measurement noise standard deviation (output units), (0, 10].
    /// Default 0.01 (§3.4.3).
    pub noise_std: f64,
    /// Secant: prior standard deviation of each `∂y_f/∂τ_i` (output units per s), > 0.
    /// Omitted: `3 · max(|r|, noise_std) / t_f`. Default omitted.
    pub gradient_prior: Option<f64>,
    /// Secant: forgetting factor per motion, (0, 1]. Default 0.995.
    pub forgetting: f64,
    /// Secant: largest step of any τ̂ component per motion (s), (0, t_f]. Default 2e-4.
    pub max_step_s: f64,
    /// Secant: probe size once the slope is known, as a multiple of `noise_std` of the
    /// expected output change, (0, 100]. Default 0.3.
    pub probe_snr: f64,
    /// Secant: smallest probe `c_k` (s), (0, c]. Default 2e-6.
    pub c_min_s: f64,
    /// Sensing off after convergence.
    pub sensing_off: SensingOffParams,
}

impl Default for SaaParams {
    fn default() -> Self {
        SaaParams {
            r: 0.3,
            tau_init_s: vec![0.7e-3, 1.1e-3, 1.7e-3],
            t_f_s: 2e-3,
            initial_on: false,
            release_s: Vec::new(),
            variant: SaaVariant::Secant,
            a: None,
            c: 5e-5,
            a_g: 2000.0,
            alpha: 0.602,
            gamma: 0.101,
            desired_change_s: 5e-6,
            calibration_motions: 8,
            step_bound_s: 0.0,
            max_iterations: 1_000_000,
            constrain_346: true,
            noise_std: 0.01,
            gradient_prior: None,
            forgetting: 0.995,
            max_step_s: 2e-4,
            probe_snr: 0.3,
            c_min_s: 2e-6,
            sensing_off: SensingOffParams::default(),
        }
    }
}

impl SaaParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = Fields("controller.saa");
        let t = crate::keys::SAA;
        let q = self.tau_init_s.len();
        let at = |k: &str| match k {
            "t_f_s" => self.t_f_s,
            "len(tau_init_s)" => q as f64,
            "c" => self.c,
            _ => f64::NAN,
        };
        f.def(t, "r", self.r, &at)?;
        f.def(t, "t_f_s", self.t_f_s, &at)?;
        let tf = self.t_f_s;
        f.int("tau_init_s (length)", q as u64, 1, 64)?;
        let mut prev = 0.0;
        for &t in &self.tau_init_s {
            f.closed("tau_init_s", t, prev, tf)?;
            prev = t;
        }
        self.validate_release()?;
        if let Some(a) = self.a {
            f.def(t, "a", a, &at)?;
        }
        for (key, v) in [
            ("c", self.c),
            ("a_g", self.a_g),
            ("alpha", self.alpha),
            ("gamma", self.gamma),
            ("desired_change_s", self.desired_change_s),
            ("calibration_motions", f64::from(self.calibration_motions)),
            ("step_bound_s", self.step_bound_s),
            ("max_iterations", self.max_iterations as f64),
            ("noise_std", self.noise_std),
        ] {
            f.def(t, key, v, &at)?;
        }
        if let Some(g) = self.gradient_prior {
            f.def(t, "gradient_prior", g, &at)?;
        }
        for (key, v) in [
            ("forgetting", self.forgetting),
            ("max_step_s", self.max_step_s),
            ("probe_snr", self.probe_snr),
            ("c_min_s", self.c_min_s),
        ] {
            f.def(t, key, v, &at)?;
        }
        self.sensing_off.validate("controller.saa.sensing_off")
    }

    fn validate_release(&self) -> Result<(), ConfigError> {
        let f = Fields("controller.saa");
        let mut prev = self.t_f_s;
        for &t in &self.release_s {
            if !(t.is_finite() && t > prev && t <= 10.0) {
                return Err(ConfigError::OutOfRange {
                    field: f.name("release_s"),
                    value: t.to_string(),
                    allowed: format!("({prev}, 10] s: after t_f and after the previous toggle"),
                });
            }
            prev = t;
        }
        let toggles = usize::from(self.initial_on) + self.tau_init_s.len() + self.release_s.len();
        if !self.release_s.is_empty() && toggles % 2 == 1 {
            return Err(ConfigError::invalid(
                f.name("release_s"),
                format!(
                    "{} toggles after {} instants (initial_on = {}) leave the input on; the input must end off",
                    self.release_s.len(),
                    self.tau_init_s.len(),
                    self.initial_on
                ),
            ));
        }
        Ok(())
    }

    /// The schedule (3.40) for instants `tau` (sorted, within `[0, t_f]`): off after `t_f`,
    /// or held and then toggled at `release_s`.
    pub fn schedule(&self, tau: &[f64]) -> OnOffSchedule {
        let mut s = OnOffSchedule {
            initial_on: self.initial_on,
            toggles_s: tau.to_vec(),
        };
        if self.release_s.is_empty() {
            s.ensure_off_at(self.t_f_s);
        } else {
            s.toggles_s.extend_from_slice(&self.release_s);
        }
        s
    }

    fn gains(&self, a: f64) -> GainSequence {
        GainSequence {
            a,
            big_a: self.a_g,
            alpha: self.alpha,
            c: self.c,
            gamma: self.gamma,
        }
    }
}

/// The SAA controller: immutable [`SaaParams`], its seeded ChaCha8 perturbation stream and
/// its adaptation state.
#[derive(Debug, Clone)]
pub struct SaaController {
    params: SaaParams,
    rng: ChaCha8Rng,
    tau_hat: Vec<f64>,
    upper: Option<Vec<f64>>,
    first_seen: bool,
    k: u64,
    sigma: Vec<f64>,
    balanced: spsa::BalancedBernoulli,
    c_k: f64,
    applied: Vec<f64>,
    a: Option<f64>,
    calibration: Vec<(Vec<f64>, f64)>,
    model: LocalLinearModel,
    terminated: bool,
    last_y: f64,
    sensing: SensingOff,
    report: IterationReport,
}

impl SaaController {
    /// With an explicit perturbation stream.
    pub fn new(params: SaaParams, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        params.validate()?;
        let q = params.tau_init_s.len();
        let g_std = params
            .gradient_prior
            .unwrap_or(3.0 * params.r.abs().max(params.noise_std) / params.t_f_s);
        let y0_std = 10.0 * (params.r.abs() + params.noise_std);
        let model = LocalLinearModel::new(
            q,
            0.0,
            y0_std,
            g_std,
            params.noise_std * params.noise_std,
            params.forgetting,
        );
        Ok(SaaController {
            rng,
            tau_hat: params.tau_init_s.clone(),
            upper: None,
            first_seen: false,
            k: 0,
            sigma: vec![0.0; q],
            balanced: spsa::BalancedBernoulli::new(q),
            c_k: 0.0,
            applied: params.tau_init_s.clone(),
            a: params.a,
            calibration: Vec::new(),
            model,
            terminated: false,
            last_y: f64::NAN,
            sensing: SensingOff::new(params.sensing_off),
            report: IterationReport::default(),
            params,
        })
    }

    /// With `ChaCha8Rng::seed_from_u64(seed)`.
    pub fn with_seed(params: SaaParams, seed: u64) -> Result<Self, ConfigError> {
        Self::new(params, ChaCha8Rng::seed_from_u64(seed))
    }

    pub fn params(&self) -> &SaaParams {
        &self.params
    }

    /// Current estimate τ̂ (s).
    pub fn tau_hat(&self) -> &[f64] {
        &self.tau_hat
    }

    /// Instants applied in the current iteration (τ̂ + c_k σ, projected; or τ̂ when replaying).
    pub fn applied(&self) -> &[f64] {
        &self.applied
    }

    /// Perturbed motions so far (the SPSA index k).
    pub fn spsa_iterations(&self) -> u64 {
        self.k
    }

    /// The gain `a` in use (None while (3.45) is still calibrating; secant never uses it).
    pub fn gain_a(&self) -> Option<f64> {
        self.a
    }

    /// Secant: the local model's gradient estimate `∂y_f/∂τ` (output units per s).
    pub fn gradient_estimate(&self) -> Vec<f64> {
        self.model.gradient()
    }

    /// Secant: the local model (anchored at τ̂).
    pub fn local_model(&self) -> &LocalLinearModel {
        &self.model
    }

    /// Whether Step 9 terminated the search.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// Last measured `y_f`.
    pub fn last_measurement(&self) -> f64 {
        self.last_y
    }

    pub fn stats(&self) -> ConvergenceStats {
        self.sensing.stats()
    }

    /// Clamp to `[0, t_f]`, sort, then (3.46) if active.
    fn project(&self, tau: &mut [f64]) {
        let tf = self.params.t_f_s;
        for t in tau.iter_mut() {
            *t = t.clamp(0.0, tf);
        }
        tau.sort_by(f64::total_cmp);
        if let Some(up) = &self.upper {
            for (t, u) in tau.iter_mut().zip(up) {
                *t = t.min(*u);
            }
        }
    }

    fn probe_size(&self) -> f64 {
        let plain = self.params.gains(0.0).c_k(self.k);
        if self.params.variant == SaaVariant::Plain {
            return plain;
        }
        let g = self.model.gradient();
        let g2: f64 = g.iter().map(|x| x * x).sum();
        let q = g.len();
        let p = self.model.covariance();
        let var: f64 = (1..=q).map(|i| p[(i, i)]).sum();
        if g2 > 0.0 && var < 0.25 * g2 {
            let c = self.params.probe_snr * self.params.noise_std / g2.sqrt();
            c.min(plain).max(self.params.c_min_s.min(plain))
        } else {
            plain
        }
    }

    fn step_plain(&mut self, y_cost: f64) -> Option<Vec<f64>> {
        let q = self.tau_hat.len();
        let Some(a) = self.a else {
            let delta: Vec<f64> = (0..q).map(|i| self.applied[i] - self.tau_hat[i]).collect();
            self.calibration.push((delta, y_cost));
            if self.calibration.len() >= self.params.calibration_motions as usize {
                self.a = Some(self.choose_a());
            }
            return None;
        };
        let mut g = vec![0.0; q];
        spsa::one_measurement_gradient(y_cost, self.c_k, &self.sigma, &mut g);
        let ak = self.params.gains(a).a_k(self.k);
        Some(g.iter().map(|gi| -ak * gi).collect())
    }

    /// (3.45) with `max|g⁰|` from the least-squares fit of the calibration motions; falls
    /// back to the mean `|Y|/c_k` (the one-measurement estimate's magnitude) if the fit fails.
    fn choose_a(&self) -> f64 {
        let (d, v): (Vec<Vec<f64>>, Vec<f64>) = self.calibration.iter().cloned().unzip();
        let g_max = spsa::fit_gradient(&d, &v)
            .map(|g| g.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
            .filter(|m| *m > 0.0 && m.is_finite())
            .unwrap_or_else(|| {
                v.iter().map(|y| y.abs()).sum::<f64>() / v.len() as f64 / self.params.c
            });
        let p = &self.params;
        let a =
            spsa::gain_from_desired_change(p.desired_change_s, g_max.max(1e-12), p.a_g, p.alpha);
        a.clamp(f64::MIN_POSITIVE, 1.0)
    }

    fn step_secant(&mut self, delta: &[f64], y: f64) -> Option<Vec<f64>> {
        self.model.update(delta, y);
        if self.k < self.tau_hat.len() as u64 + 1 {
            // Identification: the first Q + 1 (balanced) probes fix y₀ and g.
            return None;
        }
        let cons = spsa::schedule_constraints(
            self.tau_hat.len(),
            self.params.t_f_s,
            self.upper.as_deref(),
        );
        Some(spsa::constrained_newton_step(
            &self.model,
            self.params.r,
            &self.tau_hat,
            &cons,
            self.params.max_step_s,
        ))
    }

    /// Applies `step` to τ̂ (projected) and returns `‖Δτ̂‖∞`.
    fn apply_step(&mut self, step: &[f64]) -> f64 {
        let mut next: Vec<f64> = self.tau_hat.iter().zip(step).map(|(t, s)| t + s).collect();
        self.project(&mut next);
        let actual: Vec<f64> = next.iter().zip(&self.tau_hat).map(|(n, t)| n - t).collect();
        self.model.shift(&actual);
        self.tau_hat = next;
        actual.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
    }

    fn adapt(&mut self, y: f64) {
        let q = self.tau_hat.len();
        let delta: Vec<f64> = (0..q).map(|i| self.applied[i] - self.tau_hat[i]).collect();
        let cost = 0.5 * (y - self.params.r).powi(2);
        let step = match self.params.variant {
            SaaVariant::Plain => self.step_plain(cost),
            SaaVariant::Secant => self.step_secant(&delta, y),
        };
        let moved = step.map(|s| self.apply_step(&s));
        let p = &self.params;
        let small = moved.is_some_and(|m| p.step_bound_s > 0.0 && m < p.step_bound_s);
        if small || self.k >= p.max_iterations {
            self.terminated = true;
            self.sensing.force_off(self.report.iteration);
        }
    }
}

impl JointController for SaaController {
    fn kind(&self) -> &'static str {
        "saa"
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        let mode = self.sensing.begin();
        if mode == Mode::Adapt {
            self.k += 1;
            match self.params.variant {
                SaaVariant::Plain => spsa::bernoulli(&mut self.rng, &mut self.sigma),
                SaaVariant::Secant => self.balanced.next(&mut self.rng, &mut self.sigma),
            }
            self.c_k = self.probe_size();
            let mut tau: Vec<f64> = (self.tau_hat.iter().zip(&self.sigma))
                .map(|(t, s)| t + self.c_k * s)
                .collect();
            let tf = self.params.t_f_s;
            tau.iter_mut().for_each(|t| *t = t.clamp(0.0, tf));
            tau.sort_by(f64::total_cmp);
            self.applied = tau;
        } else {
            self.applied = self.tau_hat.clone();
        }
        let measure = mode != Mode::Replay;
        self.report = IterationReport {
            iteration: k,
            cost: f64::NAN,
            error: f64::NAN,
            sensing_on: measure,
            converged: self.sensing.is_off(),
            measurements: 0,
        };
        let tf_ns = s_to_ns(self.params.t_f_s);
        IterationPlan {
            program: self.params.schedule(&self.applied).to_program(),
            samples: if measure {
                SamplePlan {
                    first_ns: tf_ns,
                    period_ns: tf_ns.max(1),
                    count: 1,
                    measure: true,
                }
            } else {
                SamplePlan::NONE
            },
        }
    }

    fn on_sample(&mut self, index: u32, _offset_ns: u64, y: f64) -> Program {
        if !self.report.sensing_on || index != 0 || self.report.measurements > 0 {
            return Program::Keep;
        }
        self.report.measurements = 1;
        self.sensing.count_measurements(1);
        self.last_y = y;
        let r = self.params.r;
        let error = (y - r).abs();
        self.report.error = error;
        self.report.cost = 0.5 * (y - r) * (y - r);
        if !y.is_finite() {
            return Program::Keep;
        }
        if !self.first_seen {
            // (3.46) is decided by the first measured motion y_f¹.
            self.first_seen = true;
            if self.params.constrain_346 && y > r {
                self.upper = Some(self.params.tau_init_s.clone());
            }
        }
        let mode = self.sensing.mode();
        match self.sensing.record(self.report.iteration, error) {
            Verdict::Adapt if mode == Mode::Adapt => self.adapt(y),
            Verdict::Resume => {
                self.terminated = false;
                if self.params.variant == SaaVariant::Secant {
                    self.applied = self.tau_hat.clone();
                    self.adapt(y);
                }
            }
            _ => {}
        }
        self.report.converged = self.sensing.is_off();
        Program::Keep
    }

    fn report(&self) -> IterationReport {
        self.report
    }

    fn schedule_s(&self) -> Vec<f64> {
        self.params.schedule(&self.applied).toggles_s
    }

    fn estimate_s(&self) -> Vec<f64> {
        self.params.schedule(&self.tau_hat).toggles_s
    }
}

/// `[controller.saa]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "saa",
    rows: crate::keys::SAA,
    note: "kind = \"saa\": the SPSA-based approach (§3.4)",
    children: &[&crate::sensing_off::TABLE],
};

/// The kind `saa`.
pub const KIND: KindDef = KindDef {
    name: "saa",
    tables: &[&TABLE],
};

impl ControllerParams for SaaParams {
    fn validate(&self) -> Result<(), ConfigError> {
        SaaParams::validate(self)
    }
    fn reference(&self) -> Option<f64> {
        Some(self.r)
    }
    fn target(&self) -> Option<Target> {
        let reach = Reach::Switching {
            t_f_s: self.t_f_s,
            switches: self.tau_init_s.len(),
            initial_on: self.initial_on,
        };
        Some(Target {
            table: "saa",
            r: self.r,
            reach,
        })
    }
    fn sensing_off(&self) -> Option<SensingOffParams> {
        Some(self.sensing_off)
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        let mut out = vec![("controller.saa.t_f_s", self.t_f_s)];
        if let Some(t) = crate::kind::last(&self.release_s) {
            out.push(("controller.saa.release_s", t));
        }
        out
    }
    fn build(
        &self,
        _: Option<&NominalModel>,
        seed: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        Ok(Box::new(SaaController::with_seed(self.clone(), seed)?))
    }
}
