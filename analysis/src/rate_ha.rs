//! Convergence-rate estimation for the HA on-off controller, §4.2-§4.3: the input-error
//! evolution (4.8)-(4.11) with the HA laws (4.21), the output-error bound (4.12)-(4.15), and the
//! error-bound recursion (4.16)-(4.20), next to the real HA controller run in-process against
//! the nominal joint.
//!
//! Notation: N samples at t_n = n·Ts (n = 1..N, t_0 = 0); interval n is [t_{n−1}, t_n);
//! ε_n^k is the output error at sample n in iteration k; w^k ≥ |ε^k| its bound.
//!
//! Choices where the text is ambiguous or inconsistent (each also stated where it is made):
//! - **ε (4.12).** (4.12) makes ε^k the response to the input error u^k − u^*, i.e.
//!   ε_n^k = z^k(t_n) − z^*(t_n) with z^* the response to the optimal τ^* (4.5). HA's three
//!   errors (y_p − r, y_s − y_p, y_d − r) vanish at τ^*, but the N samples do not each equal r
//!   (the duty ripple and the residual mode stay), so ε is taken against z^*, not r, and τ^* is
//!   the fixed point of the HA law (3.18) on the nominal model (found by iterating it).
//! - **F (4.14)/(4.15).** F_{n,i} = ‖C e^{A(t_n−s)} B‖_{∞, s∈[t_{i−1}, t_i]} for i ≤ n, 0 above
//!   the diagonal (input after t_n cannot reach z(t_n)). (4.14) multiplies by t_n, which turns
//!   |ε_n| into its L¹ norm over [t_0, t_n]; (4.15)-(4.20) then treat w as a bound on |ε| and
//!   add FΓw (units of s × w) to w. [`Reading::Consistent`] (default) drops t_n;
//!   [`Reading::AsPrinted`] keeps it, in SI units (in ms the result would differ).
//! - **Γ (4.10)/(4.11).** Γ_{n,i} = Σ over the switching instants τ_q in interval n of
//!   |∂τ_q/∂ε_i|, from the law as the controller implements it ((3.18) = (4.21)): τp moves by
//!   γp(r − y_p); τs and every duty-pulse start by γs(y_s − y_p); every duty-pulse end by
//!   γs(y_s − y_p) + (γd/f_d)(r − y_d), with y_d the mean of samples 3..N (so ∂/∂ε_i =
//!   (γd/f_d)/(N−2) for i ≥ 3; (4.21) writes e_3..e_5, which is 3..N for N = 5). (4.10) and
//!   (4.24) sum over i ≤ n only ([`GammaSupport::Causal`], default: Γ lower triangular), though
//!   (4.21) also makes the instants of interval 1 depend on ε_2 and those of interval 2 on
//!   ε_3..ε_N ([`GammaSupport::Full`]). Instants are assigned to intervals at τ¹ (Γ is held
//!   constant, as (4.20) does); instants at or after t_N (the last sample) reach no sample and
//!   are left out; a duty-pulse end clipped at the step end does not move. |∂τ/∂ε| of a sum of
//!   terms is taken as the sum of the terms' magnitudes, as (4.10) does (this is the triangle
//!   inequality the wrong way round, so (4.10) is not a lower bound on |T| in general).
//! - **"minimum possible adaptation gain" (4.10).** The change limits (3.17) cap a step at
//!   δτ_max; the gain of law ℓ is taken as γ_ℓ·min(1, δτ_max,ℓ/(γ_ℓ E_ℓ)) with E_ℓ the bound of
//!   its error signal in iteration 1 (E_p = w_1, E_s = w_1 + w_2, E_d = mean w_{3..N}), the
//!   smallest effective gain while w does not grow. The range clamps of τ are not modelled.
//! - **Plant.** F is the nominal kernel ((4.12) is linear superposition; §4.3.1 takes the
//!   nominal (3.31)); the family bounds (3.4) of the preset enter nowhere in (4.8)-(4.20).
//! - **Scalar errors.** The controller's error max(|y_p − r|, |y_s − y_p|, |y_d − r|) is a
//!   linear function of ε when z^* satisfies the three HA conditions, so it is bounded by
//!   max(w_1, w_1 + w_2, mean w_{3..N}); that is [`HaRateEstimate::predicted_error`].
//!
//! What the equations give (macro-testbed, §3.3.4 gains = `HaParams::default()`): FΓ ≥ 0, so
//! the spectral radius of (4.20) is 1 − ρ + ρ² with ρ = ρ(FΓ), which is ≥ 3/4 always and > 1
//! for ρ > 1. With the consistent reading ρ ≥ F_11·γp ≈ 157·0.009 = 1.41 (the τp loop alone
//! overshoots: the real error changes by 1 − 1.41 = −0.41 per iteration, which converges, but
//! (4.9) assumes ‖η^{k+1}‖ = ‖η^k‖ − |T|, true only if no instant steps past τ^*; after an
//! overshoot ‖η^{k+1}‖ = |T| − ‖η^k‖), so the bound grows ×1.58 per iteration: it holds, but
//! vacuously. As printed (t_n kept, SI), ρ(FΓ) ≈ 0.04 and the bound shrinks by ≈ 1 % per
//! iteration: it holds from the exact w¹ but needs hundreds of iterations where the controller
//! needs 5; from w¹ = F‖η¹‖₁ it starts below the true error (it bounds t_n|ε_n|, not |ε_n|).

use controllers::ha::{HaController, HaMeasurement, HaParams};
use controllers::sensing_off::SensingOffParams;
use models::joint::{JointPreset, TruePlant, simulate_on_off};
use models::noise::{NoiseSpec, SensorNoise};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::AnalysisError;
use crate::rate::{
    RatePoint, Reading, error_map, finite_or_inf, first_at_or_below, impulse_sup, pair, run_motion,
};

/// How w¹ is formed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum HaInitial {
    /// w¹ = F‖η¹‖₁ (4.15), η¹ = u(τ¹) − u(τ^*): the bound the text defines.
    InputError,
    /// w¹_n = |z¹(t_n) − z^*(t_n)|: the true initial error of the nominal model.
    Exact,
    /// w¹_n = e0 for every n: a given maximum initial error (Fig. 4.2), output units.
    Uniform(f64),
}

/// Which errors Γ of (4.10)/(4.11) couples to the instants of interval n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GammaSupport {
    /// i ≤ n, as (4.10) and (4.24) write the sum: Γ is lower triangular.
    Causal,
    /// Every error the law (4.21) uses (the instants of interval 1 also depend on ε_2, those of
    /// interval 2 on ε_3..ε_N): the full N×N matrix (4.11) allows.
    Full,
}

/// What the HA estimator needs.
#[derive(Debug, Clone, PartialEq)]
pub struct HaRateConfig {
    /// Controller parameters: r, τ¹, gains, f_d, Ts, t_N, change limits (3.17).
    pub params: HaParams,
    /// Iterations to predict, 1..=100 000.
    pub iterations: u32,
    /// How w¹ is formed.
    pub initial: HaInitial,
    /// Iterations of the nominal HA law used to find τ^*, 1..=1 000 000.
    pub optimum_iterations: u32,
    /// Which reading of (4.14): with or without the factor t_n.
    pub reading: Reading,
    /// Which Γ.
    pub gamma_support: GammaSupport,
}

impl HaRateConfig {
    /// `params` with the estimator's defaults: 30 iterations, w¹ = F‖η¹‖₁, 2000 iterations for
    /// τ^*, the consistent reading of (4.14) and the causal Γ of (4.10).
    pub fn new(params: HaParams) -> Self {
        Self {
            params,
            iterations: 30,
            initial: HaInitial::InputError,
            optimum_iterations: 2000,
            reading: Reading::Consistent,
            gamma_support: GammaSupport::Causal,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        self.params.validate()?;
        AnalysisError::closed("iterations", self.iterations.into(), 1.0, 1e5, "1..=100000")?;
        AnalysisError::closed(
            "optimum_iterations",
            self.optimum_iterations.into(),
            1.0,
            1e6,
            "1..=1000000",
        )?;
        if let HaInitial::Uniform(e0) = self.initial {
            AnalysisError::open_closed("initial error e0", e0, 0.0, 1e6, "(0, 1e6] output units")?;
        }
        Ok(())
    }
}

/// Sample times t_1..t_N of `p` (s), as the controller asks for them.
pub fn sample_times(p: &HaParams) -> Vec<f64> {
    (1..=p.sample_count())
        .map(|n| (u64::from(n) * p.sample_period_ns) as f64 * 1e-9)
        .collect()
}

/// F of (4.14)/(4.15) (1/s per unit input): F_{n,i} = sup over s ∈ [t_{i−1}, t_i] of
/// |C e^{A(t_n − s)} B| for i ≤ n, else 0; times t_n for [`Reading::AsPrinted`] (module doc).
pub fn f_matrix(preset: &JointPreset, t: &[f64], scale: Reading) -> DMatrix<f64> {
    let n = t.len();
    let edge = |i: usize| if i == 0 { 0.0 } else { t[i - 1] };
    DMatrix::from_fn(n, n, |row, col| {
        let factor = match scale {
            Reading::Consistent => 1.0,
            Reading::AsPrinted => t[row],
        };
        if col > row {
            0.0
        } else {
            factor * impulse_sup(&preset.model, t[row] - edge(col + 1), t[row] - edge(col))
        }
    })
}

/// The sensitivities of one switching instant to the N errors: which law moves it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Instant {
    /// τp: γp(r − y_p).
    Pulse,
    /// τs or a duty-pulse start: γs(y_s − y_p).
    DutyStart,
    /// A duty-pulse end: γs(y_s − y_p) + (γd/f_d)(r − y_d).
    DutyEnd,
}

/// The instants of (3.20) at `tau` before the step end, with the law that moves each.
fn instants(p: &HaParams, tau: [f64; 3]) -> Vec<(f64, Instant)> {
    let [tp, ts, td] = tau;
    let t_n = p.step_duration_s;
    let mut out = vec![(tp, Instant::Pulse)];
    if td > 0.0 {
        let period = 1.0 / p.f_d_hz;
        // The same formula as HaParams::schedule, so the instants are the controller's.
        let starts = (0u64..)
            .map(|i| ts + i as f64 * period)
            .take_while(|&start| start < t_n);
        for start in starts {
            out.push((start, Instant::DutyStart));
            // An end clipped at t_N does not move with τs or τd.
            if start + td < t_n {
                out.push((start + td, Instant::DutyEnd));
            }
        }
    }
    out
}

/// The effective gains (γp, γs, γd/f_d) of (4.10): each capped by its change limit (3.17) at
/// the error-signal bound of iteration 1 (module doc), s per unit error.
fn effective_gains(p: &HaParams, w1: &[f64]) -> [f64; 3] {
    let e_p = w1[0];
    let e_s = w1[0] + w1[1];
    let e_d = w1[2..].iter().sum::<f64>() / (w1.len() - 2) as f64;
    let cap = |g: f64, max: f64, e: f64| if g * e > max { max / e } else { g };
    [
        cap(p.gamma_p, p.max_change_p_s, e_p),
        cap(p.gamma_s, p.max_change_s_s, e_s),
        cap(p.gamma_d_eff_s, p.max_change_d_s, e_d),
    ]
}

/// Γ of (4.10)/(4.11) (s per unit error): Γ_{n,i} = Σ_{τ_q in interval n} |∂τ_q/∂ε_i| with
/// the effective `gains` (γp, γs, γd/f_d), instants at τ¹, full N×N (module doc).
pub fn gamma_matrix(
    p: &HaParams,
    t: &[f64],
    gains: [f64; 3],
    support: GammaSupport,
) -> DMatrix<f64> {
    let n = t.len();
    let [gp, gs, gd] = gains;
    let mut g = DMatrix::zeros(n, n);
    let tau1 = [p.tau_p_s, p.tau_s_s, p.tau_d_s];
    for (time, kind) in instants(p, p.clamp(tau1)) {
        let Some(row) = t.iter().position(|&tn| time < tn) else {
            continue;
        };
        match kind {
            Instant::Pulse => g[(row, 0)] += gp,
            Instant::DutyStart | Instant::DutyEnd => {
                g[(row, 0)] += gs;
                g[(row, 1)] += gs;
            }
        }
        if kind == Instant::DutyEnd {
            for i in 2..n {
                g[(row, i)] += gd / (n - 2) as f64;
            }
        }
    }
    if support == GammaSupport::Causal {
        g.fill_upper_triangle(0.0, 1);
    }
    g
}

/// ‖u(a) − u(b)‖₁ on each interval [t_{n−1}, t_n) (s): the measure of the set where two on-off
/// inputs differ, the η norms of (4.8).
fn input_error_norms(p: &HaParams, a: [f64; 3], b: [f64; 3], t: &[f64]) -> Vec<f64> {
    let sa = p.schedule(a);
    let sb = p.schedule(b);
    let mut edges: Vec<f64> = sa.toggles_s.iter().chain(&sb.toggles_s).copied().collect();
    edges.extend(t.iter().copied());
    edges.push(0.0);
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut out = vec![0.0; t.len()];
    for w in edges.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        if sa.level_after(mid) != sb.level_after(mid)
            && let Some(n) = t.iter().position(|&tn| mid < tn)
        {
            out[n] += w[1] - w[0];
        }
    }
    out
}

/// (4.15): F‖η‖₁ for the input error between τ and τ^* (output units), the bound on
/// |z(τ)(t_n) − z(τ^*)(t_n)| for every n.
fn output_error_bound(
    f: &DMatrix<f64>,
    p: &HaParams,
    tau: [f64; 3],
    tau_star: [f64; 3],
    t: &[f64],
) -> Vec<f64> {
    let eta = DVector::from_vec(input_error_norms(p, tau, tau_star, t));
    (f * eta).iter().copied().collect()
}

/// (4.15) for a given τ: F‖η‖₁ with η = u(τ) − u(τ^*), per sample (output units). Checks the
/// output-error bound on its own, apart from the recursion (4.20).
pub fn output_bound_at(
    preset: &JointPreset,
    config: &HaRateConfig,
    tau: [f64; 3],
    tau_star: [f64; 3],
) -> Result<Vec<f64>, AnalysisError> {
    config.validate()?;
    let p = &config.params;
    let t = sample_times(p);
    let f = f_matrix(preset, &t, config.reading);
    Ok(output_error_bound(&f, p, tau, tau_star, &t))
}

/// The estimate: F, Γ, the iteration map and w^k for every k.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaRateEstimate {
    /// Sample times t_1..t_N (s).
    pub sample_times_s: Vec<f64>,
    /// F (4.15), row-major N×N (1/s per unit input).
    pub f: Vec<Vec<f64>>,
    /// Γ (4.11), row-major N×N (s per unit error).
    pub gamma: Vec<Vec<f64>>,
    /// The effective gains (γp, γs, γd/f_d) used in Γ (s per unit error).
    pub gains: [f64; 3],
    /// τ^* (τp, τs, τd) the errors are measured against (s).
    pub tau_star_s: [f64; 3],
    /// Spectral radius of FΓ (`None` if the eigenvalue iteration failed).
    pub spectral_radius_fg: Option<f64>,
    /// Spectral radius of I − FΓ + (FΓ)²: the asymptotic factor of (4.20) per iteration.
    pub spectral_radius_map: Option<f64>,
    /// w^k|max (4.20) for k = 1..K, each an N-vector (output units).
    pub w: Vec<Vec<f64>>,
}

impl HaRateEstimate {
    /// max_n w_n^k: the bound on every sample's error |z^k(t_n) − z^*(t_n)|, per k.
    pub fn predicted_max(&self) -> Vec<f64> {
        self.w
            .iter()
            .map(|w| w.iter().fold(0.0_f64, |a, b| a.max(*b)))
            .collect()
    }

    /// mean_n w_n^k: the dissertation's J(τ^k) ≈ mean(w^k) (§4.3.2), per k.
    pub fn predicted_mean(&self) -> Vec<f64> {
        self.w
            .iter()
            .map(|w| w.iter().sum::<f64>() / w.len() as f64)
            .collect()
    }

    /// max(w_1, w_1 + w_2, mean w_{3..N}): the bound on the controller's error
    /// max(|y_p − r|, |y_s − y_p|, |y_d − r|), per k (module doc).
    pub fn predicted_error(&self) -> Vec<f64> {
        self.w.iter().map(|w| controller_error_bound(w)).collect()
    }
}

fn controller_error_bound(w: &[f64]) -> f64 {
    let d = w[2..].iter().sum::<f64>() / (w.len() - 2) as f64;
    w[0].max(w[0] + w[1]).max(d)
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// `None` if the Schur iteration does not converge (an unbounded loop in nalgebra's default).
fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    let schur = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 10_000)?;
    Some(
        schur
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max),
    )
}

/// The HA estimator (4.8)-(4.20) for `preset`'s nominal model under `config` (module doc for
/// every interpretation): F (4.15), Γ (4.11), w¹ per `config.initial`, then
/// w^{k+1}|max = (I − FΓ + (FΓ)²) w^k|max (4.20).
pub fn estimate_ha(
    preset: &JointPreset,
    config: &HaRateConfig,
) -> Result<HaRateEstimate, AnalysisError> {
    config.validate()?;
    let p = &config.params;
    let t = sample_times(p);
    let f = f_matrix(preset, &t, config.reading);
    let tau1 = p.clamp([p.tau_p_s, p.tau_s_s, p.tau_d_s]);
    let tau_star = ha_optimum(preset, p, config.optimum_iterations)?;
    let w1: Vec<f64> = match config.initial {
        HaInitial::InputError => output_error_bound(&f, p, tau1, tau_star, &t),
        HaInitial::Exact => {
            let plant = TruePlant::nominal(preset);
            let z1 = simulate_on_off(&plant, true, &p.schedule(tau1).toggles_s, &t);
            let zs = simulate_on_off(&plant, true, &p.schedule(tau_star).toggles_s, &t);
            z1.iter().zip(&zs).map(|(a, b)| (a - b).abs()).collect()
        }
        HaInitial::Uniform(e0) => vec![e0; t.len()],
    };
    let gains = effective_gains(p, &w1);
    let gamma = gamma_matrix(p, &t, gains, config.gamma_support);
    let x = &f * &gamma;
    let map = error_map(&x);
    let mut w = vec![w1];
    for _ in 1..config.iterations {
        let next = &map * DVector::from_column_slice(w.last().expect("non-empty"));
        w.push(next.iter().map(|v| finite_or_inf(*v)).collect());
    }
    Ok(HaRateEstimate {
        sample_times_s: t,
        f: rows(&f),
        gamma: rows(&gamma),
        gains,
        tau_star_s: tau_star,
        spectral_radius_fg: spectral_radius(&x),
        spectral_radius_map: spectral_radius(&map),
        w,
    })
}

/// τ^* of (4.5) for HA: the fixed point of the law (3.18) with limits (3.17) on the nominal
/// model, noise-free, after `iterations` adaptation steps from τ¹.
pub fn ha_optimum(
    preset: &JointPreset,
    p: &HaParams,
    iterations: u32,
) -> Result<[f64; 3], AnalysisError> {
    p.validate()?;
    let plant = TruePlant::nominal(preset);
    let t = sample_times(p);
    let mut tau = p.clamp([p.tau_p_s, p.tau_s_s, p.tau_d_s]);
    for _ in 0..iterations {
        let z = simulate_on_off(&plant, true, &p.schedule(tau).toggles_s, &t);
        tau = p.adapt(tau, &HaMeasurement::from_samples(&z));
    }
    Ok(tau)
}

/// The real HA controller run against the nominal joint, noise-free, per iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaMeasured {
    /// τ^k = (τp, τs, τd) applied in iteration k (s).
    pub tau_s: Vec<[f64; 3]>,
    /// z^k(t_n) for every k (output units).
    pub z: Vec<Vec<f64>>,
    /// The controller's error max(|y_p − r|, |y_s − y_p|, |y_d − r|) from the noise-free
    /// samples, per k (output units).
    pub error: Vec<f64>,
    /// max_n |z^k(t_n) − z^*(t_n)| per k, against the estimate's τ^* (output units).
    pub sample_error_max: Vec<f64>,
    /// |z^k(t_n) − z^*(t_n)| per k and n (output units).
    pub sample_error: Vec<Vec<f64>>,
}

/// Runs [`HaController`] with `config.params` (sensing always on, so that every iteration
/// adapts as the estimate assumes) against the nominal `preset` for `config.iterations`
/// iterations, in-process, noise-free and deterministic, and measures each iteration's errors.
pub fn measure_ha(
    preset: &JointPreset,
    config: &HaRateConfig,
    tau_star: [f64; 3],
) -> Result<HaMeasured, AnalysisError> {
    config.validate()?;
    let p = HaParams {
        sensing_off: SensingOffParams::ALWAYS_ON,
        ..config.params.clone()
    };
    let plant = TruePlant::nominal(preset);
    let t = sample_times(&p);
    let z_star = simulate_on_off(&plant, true, &p.schedule(tau_star).toggles_s, &t);
    let mut ctrl = HaController::new(p.clone())?;
    let mut noise = SensorNoise::new(0, 0, 0, NoiseSpec::None);
    let mut out = HaMeasured {
        tau_s: Vec::new(),
        z: Vec::new(),
        error: Vec::new(),
        sample_error_max: Vec::new(),
        sample_error: Vec::new(),
    };
    for k in 1..=u64::from(config.iterations) {
        out.tau_s.push(ctrl.tau());
        let m = run_motion(&plant, &mut ctrl, k, &mut noise, &t)?;
        let e: Vec<f64> =
            m.z.iter()
                .zip(&z_star)
                .map(|(a, b)| (a - b).abs())
                .collect();
        out.error.push(HaMeasurement::from_samples(&m.z).error(p.r));
        out.sample_error_max
            .push(e.iter().fold(0.0_f64, |a, b| a.max(*b)));
        out.sample_error.push(e);
        out.z.push(m.z);
    }
    Ok(out)
}

/// Predicted and measured HA convergence side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaRateComparison {
    /// The estimate.
    pub estimate: HaRateEstimate,
    /// The measurement.
    pub measured: HaMeasured,
    /// Controller error (max of the three HA errors): predicted bound vs measured, per k.
    pub error: Vec<RatePoint>,
    /// Largest sample error |z^k(t_n) − z^*(t_n)|: max_n w_n^k vs measured, per k.
    pub sample_error: Vec<RatePoint>,
}

/// [`estimate_ha`] and [`measure_ha`] for the same configuration.
pub fn compare_ha(
    preset: &JointPreset,
    config: &HaRateConfig,
) -> Result<HaRateComparison, AnalysisError> {
    let estimate = estimate_ha(preset, config)?;
    let measured = measure_ha(preset, config, estimate.tau_star_s)?;
    Ok(HaRateComparison {
        error: pair(&estimate.predicted_error(), &measured.error),
        sample_error: pair(&estimate.predicted_max(), &measured.sample_error_max),
        estimate,
        measured,
    })
}

/// The first iteration at which the predicted bound on the controller's error
/// ([`HaRateEstimate::predicted_error`]) is at or below `target`, for sample period
/// `sample_period_s` (s): the iterations of sensing an energy plan must budget (Fig. 4.4-4.7).
/// With `drive_at_sample_rate` the duty frequency f_d is set to 1/Ts, as §4.3 does ("f_d is a
/// sample and driving frequency"); otherwise `config.params.f_d_hz` is kept. `None` if the
/// bound has not reached `target` within `config.iterations`.
pub fn ha_iterations_to_target(
    preset: &JointPreset,
    config: &HaRateConfig,
    sample_period_s: f64,
    drive_at_sample_rate: bool,
    target: f64,
) -> Result<Option<u64>, AnalysisError> {
    AnalysisError::open_closed("sample_period_s", sample_period_s, 0.0, 10.0, "(0, 10] s")?;
    AnalysisError::open_closed("target", target, 0.0, 1e6, "(0, 1e6] output units")?;
    let mut c = config.clone();
    // Down to whole ns, so that t_N/3 (e.g. 60 Hz with t_N = 50 ms) still holds 3 samples.
    c.params.sample_period_ns = (sample_period_s * 1e9).floor() as u64;
    if drive_at_sample_rate {
        c.params.f_d_hz = 1.0 / sample_period_s;
        c.params.tau_d_s = c.params.tau_d_s.min(sample_period_s);
    }
    let e = estimate_ha(preset, &c)?;
    Ok(first_at_or_below(&e.predicted_error(), target))
}
