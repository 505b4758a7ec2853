//! Convergence-rate estimation for the SAA on-off controller, §4.4: the SPSA adaptation law
//! (4.22), the expected input-error evolution (4.24), the output-error bound (4.25) and the
//! expected error-bound recursion (4.26) with the cost (4.27), next to the mean over seeded
//! runs of the real SAA controller against the nominal joint.
//!
//! One measurement at t_f (N = 1), so F and E\[Γ\] are scalars (§4.4.2). Choices where the
//! text is ambiguous or inconsistent (each also stated where it is made):
//! - **F (4.25).** F = ‖C e^{A(t_f−s)} B‖_{∞, s∈[0, t_f]} ([`Reading::Consistent`]), or t_f
//!   times that as (4.14) prints it ([`Reading::AsPrinted`]).
//! - **E\[Γ\] (4.22)/(4.24).** (4.22) writes the step of instant q, T_q = −a_k J/(c_k σ_q), with
//!   |σ_q| = 1 (Bernoulli ±1), so Σ_q |T_q| = Q a_k J/c_k whatever σ is. J = ½ε² (3.44) and
//!   (4.27) is evaluated at the bound, J ≈ ½w². Consistent: E[Γ^k] = Σ_q|T_q|/|ε| =
//!   Q a_k w^k/(2 c_k) (s per unit error), the secant gain that makes (4.9) an equality (the
//!   derivative a_k ε/c_k of (4.10) would double the claimed decrease, and its minimum over
//!   [0, w] is 0). As printed: E[Γ^k] = Q a_k (w^k)²/(2 c_k) (a step in seconds) times w in
//!   (4.24).
//! - **Gains.** a_k = a/(k + A)^α (3.42), c_k = c/k^γ (3.43), k the SPSA iteration (1-based),
//!   computed by controller-proc's [`GainSequence`]. If `a` is not given, the plain controller
//!   first spends `calibration_motions` motions without a step and then picks `a` by (3.45)
//!   from a fitted gradient; the estimate holds w for those motions and takes `a` from (3.45)
//!   with the nominal, noise-free gradient of J at τ¹.
//! - **Variant.** The estimate describes one-measurement SPSA (4.22) whatever the variant; the
//!   measured runs use the variant configured (the default `secant` converges much faster).
//! - **Noise.** J in (4.22) is the noise-free cost; measurement noise enters only the measured
//!   runs.
//! - **w¹.** By default the exact expectation over the 2^Q perturbation signs of the first
//!   motion's error |z_f(τ¹ + c_1σ) − r| (what E[‖ε¹‖] of (4.25) is), Q ≤ 16.
//!
//! What the equations give (mems-leg, r 0.3 rad, τ¹ [0.7, 1.1, 1.7] ms, t_f 2 ms, F ≈ 386 /s):
//! with the consistent reading F·E[Γ^k] = F Q a_k w/(2c_k) ≈ 1.6·w, so (4.26) contracts like
//! w − 1.6 w² and reaches 0.01 in ~46 (a = 1.3e-5) or ~66 ((3.45) a ≈ 9.8e-6 after 8
//! calibration motions) iterations. The default secant controller stays under it (after its
//! Q + 1 identification probes it is at 0.01 within ~6 motions) until ~200 iterations, when w
//! falls below the probes' residual error (~3e-3: (4.26) has no noise or probe floor). Plain
//! one-measurement SPSA, the law (4.22) describes, stays 2-3× above it: (4.9) credits the whole
//! step |T_q| = a_k J/c_k to a decrease of the input error, but that step is mostly the
//! zero-mean part J/(c_k σ_q); only its mean −a_k ∂J/∂τ_q descends ((4.23) does not imply
//! (4.9)). As printed, F = t_f·386 ≈ 0.77 and E\[Γ\] carries another factor w, so w hardly moves.

use controllers::saa::{SaaController, SaaParams};
use controllers::sensing_off::SensingOffParams;
use controllers::spsa::GainSequence;
use models::joint::{JointPreset, LinearModel, TruePlant, simulate_on_off};
use models::noise::{NoiseSpec, SensorNoise};
use serde::Serialize;

use crate::AnalysisError;
use crate::rate::{
    RatePoint, Reading, finite_or_inf, first_at_or_below, impulse_sup, pair, run_motion,
};

/// How w¹ is formed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum SaaInitial {
    /// E over the 2^Q sign patterns σ of |z_f(τ¹ + c_1σ) − r|: the expected error of the first
    /// (perturbed) motion on the nominal model. Q ≤ 16.
    Expected,
    /// w¹ = e0: a given initial error (Fig. 4.11 compares switch counts from one), output units.
    Uniform(f64),
}

/// What the SAA estimator needs.
#[derive(Debug, Clone, PartialEq)]
pub struct SaaRateConfig {
    /// Controller parameters: r, τ¹, t_f, initial level, SPSA gains (a, c, A, α, γ).
    pub params: SaaParams,
    /// Iterations (motions) to predict and measure, 1..=100 000.
    pub iterations: u32,
    /// How w¹ is formed.
    pub initial: SaaInitial,
    /// Which reading of (4.14)/(4.22).
    pub reading: Reading,
    /// Seeded runs for the measured mean, 1..=100 000 (§4.4.2 uses 40).
    pub runs: u32,
    /// Run seeds are `first_seed..first_seed + runs`.
    pub first_seed: u64,
    /// Measurement noise σ of the runs (output units), [0, 10]. Default 0.01 (§3.4.3).
    pub noise_std: f64,
}

impl SaaRateConfig {
    /// `params` with the estimator's defaults: 100 iterations, w¹ = expected first error,
    /// consistent reading, 40 runs from seed 0, noise 0.01.
    pub fn new(params: SaaParams) -> Self {
        Self {
            params,
            iterations: 100,
            initial: SaaInitial::Expected,
            reading: Reading::Consistent,
            runs: 40,
            first_seed: 0,
            noise_std: 0.01,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        self.params.validate()?;
        let it = f64::from(self.iterations);
        AnalysisError::closed("iterations", it, 1.0, 1e5, "1..=100000")?;
        AnalysisError::closed("runs", self.runs.into(), 1.0, 1e5, "1..=100000")?;
        AnalysisError::closed(
            "noise_std",
            self.noise_std,
            0.0,
            10.0,
            "[0, 10] output units",
        )?;
        match self.initial {
            SaaInitial::Expected => AnalysisError::closed(
                "switching instants Q (for w¹ = Expected)",
                self.params.tau_init_s.len() as f64,
                1.0,
                16.0,
                "1..=16",
            ),
            SaaInitial::Uniform(e0) => AnalysisError::open_closed(
                "initial error e0",
                e0,
                0.0,
                1e6,
                "(0, 1e6] output units",
            ),
        }
    }
}

/// F of (4.25) (1/s per unit input, or dimensionless × s for [`Reading::AsPrinted`]).
pub fn f_scalar(model: &LinearModel, t_f: f64, reading: Reading) -> f64 {
    let sup = impulse_sup(model, 0.0, t_f);
    match reading {
        Reading::Consistent => sup,
        Reading::AsPrinted => t_f * sup,
    }
}

/// E[Γ^k] of (4.22)/(4.24) at the bound w (module doc): Q a_k w/(2 c_k) (consistent) or
/// Q a_k w²/(2 c_k) (as printed).
pub fn expected_gamma(g: &GainSequence, q: usize, k: u64, w: f64, reading: Reading) -> f64 {
    let j = 0.5 * w * w;
    let step = q as f64 * g.a_k(k) * j / g.c_k(k);
    match reading {
        Reading::Consistent => step / w.max(f64::MIN_POSITIVE),
        Reading::AsPrinted => step,
    }
}

/// One step of (4.26): w^{k+1} = (1 − F E[Γ^k] + (F E[Γ^k])²) w^k.
pub fn next_bound(f: f64, gamma: f64, w: f64) -> f64 {
    let x = f * gamma;
    finite_or_inf((1.0 - x + x * x) * w)
}

/// The noise-free output at t_f of the SAA motion for instants `tau` (s).
fn z_f(plant: &TruePlant, p: &SaaParams, tau: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = tau.iter().map(|t| t.clamp(0.0, p.t_f_s)).collect();
    sorted.sort_by(f64::total_cmp);
    let s = p.schedule(&sorted);
    simulate_on_off(plant, s.initial_on, &s.toggles_s, &[p.t_f_s])[0]
}

/// a of (3.42): the given one, or (3.45) with the nominal gradient of J = ½(z_f − r)² at τ¹,
/// ∂J/∂τ_q = (z_f − r)·(u before τ_q − u after τ_q)·C e^{A(t_f − τ_q)} B.
pub fn gain_a(preset: &JointPreset, p: &SaaParams) -> f64 {
    if let Some(a) = p.a {
        return a;
    }
    let plant = TruePlant::nominal(preset);
    let m = &preset.model;
    let e = z_f(&plant, p, &p.tau_init_s) - p.r;
    let g_max = p
        .tau_init_s
        .iter()
        .enumerate()
        .map(|(q, &tau)| {
            let h = (&m.c * (&m.a * (p.t_f_s - tau)).exp() * &m.b)[(0, 0)];
            // Level before instant q: the initial level toggled q times.
            let on_before = p.initial_on ^ (q % 2 == 1);
            let sign = if on_before { 1.0 } else { -1.0 };
            (e * sign * h).abs()
        })
        .fold(0.0_f64, f64::max);
    controllers::spsa::gain_from_desired_change(
        p.desired_change_s,
        g_max.max(1e-12),
        p.a_g,
        p.alpha,
    )
    .clamp(f64::MIN_POSITIVE, 1.0)
}

/// The SPSA gain sequences of `p` with `a`.
fn gain_sequence(p: &SaaParams, a: f64) -> GainSequence {
    GainSequence {
        a,
        big_a: p.a_g,
        alpha: p.alpha,
        c: p.c,
        gamma: p.gamma,
    }
}

/// w¹ per `config.initial`.
fn initial_bound(preset: &JointPreset, config: &SaaRateConfig) -> f64 {
    let p = &config.params;
    match config.initial {
        SaaInitial::Uniform(e0) => e0,
        SaaInitial::Expected => {
            let plant = TruePlant::nominal(preset);
            let q = p.tau_init_s.len();
            let c1 = gain_sequence(p, 0.0).c_k(1);
            let patterns = 1u32 << q;
            let total: f64 = (0..patterns)
                .map(|bits| {
                    let tau: Vec<f64> = p
                        .tau_init_s
                        .iter()
                        .enumerate()
                        .map(|(i, t)| t + if bits >> i & 1 == 1 { c1 } else { -c1 })
                        .collect();
                    (z_f(&plant, p, &tau) - p.r).abs()
                })
                .sum();
            total / f64::from(patterns)
        }
    }
}

/// The SAA estimate: F, the gains, and w^k and E[Γ^k] for every k.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaRateEstimate {
    /// F of (4.25).
    pub f: f64,
    /// a of (3.42) used (given, or (3.45) on the nominal model).
    pub a: f64,
    /// Switching instants adapted, Q.
    pub switch_count: usize,
    /// Motions at the start without an SPSA step (calibration of `a` by (3.45)).
    pub calibration_motions: u32,
    /// w^k|max of (4.26), the bound on E|z_f^k − r|, k = 1..K (output units).
    pub w: Vec<f64>,
    /// E[Γ^k] used from iteration k to k+1.
    pub gamma: Vec<f64>,
}

impl SaaRateEstimate {
    /// (4.27): J(τ^k) ≈ ½ (w^k)², per k.
    pub fn predicted_cost(&self) -> Vec<f64> {
        self.w.iter().map(|w| 0.5 * w * w).collect()
    }
}

/// The SAA estimator (4.22)-(4.27) for `preset`'s nominal model (module doc).
pub fn estimate_saa(
    preset: &JointPreset,
    config: &SaaRateConfig,
) -> Result<SaaRateEstimate, AnalysisError> {
    config.validate()?;
    let q = config.params.tau_init_s.len();
    let w1 = initial_bound(preset, config);
    Ok(recursion(preset, config, q, w1))
}

/// (4.26) from w¹ with Q = `q` instants.
fn recursion(preset: &JointPreset, config: &SaaRateConfig, q: usize, w1: f64) -> SaaRateEstimate {
    let p = &config.params;
    let a = gain_a(preset, p);
    let g = gain_sequence(p, a);
    let f = f_scalar(&preset.model, p.t_f_s, config.reading);
    let calibration = if p.a.is_none() {
        p.calibration_motions
    } else {
        0
    };
    let mut w = vec![w1];
    let mut gamma = Vec::new();
    for k in 1..u64::from(config.iterations) {
        let wk = *w.last().expect("non-empty");
        let gk = if k <= u64::from(calibration) {
            0.0
        } else {
            expected_gamma(&g, q, k, wk, config.reading)
        };
        gamma.push(gk);
        w.push(next_bound(f, gk, wk));
    }
    SaaRateEstimate {
        f,
        a,
        switch_count: q,
        calibration_motions: calibration,
        w,
        gamma,
    }
}

/// Seeded runs of the real SAA controller against the nominal joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaMeasured {
    /// Mean over runs of |z_f^k − r| (noise-free output of motion k), per k.
    pub mean_error: Vec<f64>,
    /// Standard error of `mean_error` (sample standard deviation over runs / √runs), per k.
    pub standard_error: Vec<f64>,
    /// Mean over runs of ½(z_f^k − r)², per k.
    pub mean_cost: Vec<f64>,
    /// Per run (outer) and k (inner), |z_f^k − r| (Fig. 4.9's single runs).
    pub runs: Vec<Vec<f64>>,
}

/// The seed of run `run` for the controller's perturbation stream, as the controller host
/// derives it for leg 0, joint 0.
pub fn controller_seed(run: u64) -> u64 {
    models::seed::controller_seed(run, 0, 0)
}

/// Runs [`SaaController`] with `config.params` (sensing always on, so that every motion adapts
/// as the estimate assumes) `config.runs` times (run seeds
/// `first_seed..`, controller stream [`controller_seed`], noise from plant-proc's
/// `sensor-noise` stream of leg 0, joint 0) against the nominal `preset`, in-process and
/// deterministic, and averages |z_f^k − r| over the runs.
pub fn measure_saa(
    preset: &JointPreset,
    config: &SaaRateConfig,
) -> Result<SaaMeasured, AnalysisError> {
    config.validate()?;
    let plant = TruePlant::nominal(preset);
    let p = &SaaParams {
        sensing_off: SensingOffParams::ALWAYS_ON,
        ..config.params.clone()
    };
    let k_max = config.iterations as usize;
    let mut runs = Vec::with_capacity(config.runs as usize);
    for run in config.first_seed..config.first_seed + u64::from(config.runs) {
        let mut ctrl = SaaController::with_seed(p.clone(), controller_seed(run))?;
        let spec = NoiseSpec::Sigma(config.noise_std);
        let mut noise = SensorNoise::new(run, 0, 0, spec);
        let mut errors = Vec::with_capacity(k_max);
        for k in 1..=k_max as u64 {
            let m = run_motion(&plant, &mut ctrl, k, &mut noise, &[p.t_f_s])?;
            errors.push((m.z[0] - p.r).abs());
        }
        runs.push(errors);
    }
    let n = runs.len() as f64;
    let mean = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
        (0..k_max)
            .map(|k| runs.iter().map(|r| f(r[k])).sum::<f64>() / n)
            .collect()
    };
    let mean_error = mean(&|e| e);
    let standard_error = (0..k_max)
        .map(|k| {
            let m = mean_error[k];
            let ss: f64 = runs.iter().map(|r| (r[k] - m).powi(2)).sum();
            (ss / (n - 1.0).max(1.0)).sqrt() / n.sqrt()
        })
        .collect();
    Ok(SaaMeasured {
        mean_error,
        standard_error,
        mean_cost: mean(&|e| 0.5 * e * e),
        runs,
    })
}

/// Predicted and measured SAA convergence side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaRateComparison {
    /// The estimate.
    pub estimate: SaaRateEstimate,
    /// The measurement.
    pub measured: SaaMeasured,
    /// w^k vs the mean error over runs, per k.
    pub error: Vec<RatePoint>,
    /// (4.27) ½(w^k)² vs the mean cost over runs, per k.
    pub cost: Vec<RatePoint>,
    /// Per k, the fraction of runs whose error exceeds w^k (Fig. 4.9's violations).
    pub violating_fraction: Vec<f64>,
}

/// [`estimate_saa`] and [`measure_saa`] for the same configuration.
pub fn compare_saa(
    preset: &JointPreset,
    config: &SaaRateConfig,
) -> Result<SaaRateComparison, AnalysisError> {
    let estimate = estimate_saa(preset, config)?;
    let measured = measure_saa(preset, config)?;
    let violating_fraction = estimate
        .w
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let over = measured.runs.iter().filter(|r| r[k] > *w).count();
            over as f64 / measured.runs.len() as f64
        })
        .collect();
    Ok(SaaRateComparison {
        error: pair(&estimate.w, &measured.mean_error),
        cost: pair(&estimate.predicted_cost(), &measured.mean_cost),
        violating_fraction,
        estimate,
        measured,
    })
}

/// The first iteration at which the predicted bound w^k is at or below `target`, with
/// `switch_count` adapted instants (Q, 1..=64) instead of `config`'s: for energy planning
/// against the number of switches (Fig. 4.11-4.15). w¹ and `a` are those of `config` (its τ¹),
/// so every Q starts from the same initial error, as Fig. 4.11 compares. `None` if the bound
/// has not reached `target` within `config.iterations`.
pub fn saa_iterations_to_target(
    preset: &JointPreset,
    config: &SaaRateConfig,
    switch_count: usize,
    target: f64,
) -> Result<Option<u64>, AnalysisError> {
    config.validate()?;
    AnalysisError::closed("switch_count", switch_count as f64, 1.0, 64.0, "1..=64")?;
    AnalysisError::open_closed("target", target, 0.0, 1e6, "(0, 1e6] output units")?;
    let w1 = initial_bound(preset, config);
    let e = recursion(preset, config, switch_count, w1);
    Ok(first_at_or_below(&e.w, target))
}
