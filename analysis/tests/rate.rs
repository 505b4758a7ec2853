//! Chapter 4 convergence-rate estimators against the real controllers (issue 7 item 4).
//!
//! Acceptance as the issue states it: HA on the nominal macro-testbed with §3.3.4's parameters
//! (`HaParams::default()`): the measured error never exceeds the estimated bound; SAA on the
//! nominal mems-leg (`SaaParams` defaults, and variant plain): the mean over 40 seeded runs stays
//! under the estimate. Where that is not what the equations give, the test asserts what is true
//! and says why.

use analysis::rate::first_at_or_below;
use analysis::rate_ha::{f_matrix, output_bound_at, sample_times};
use analysis::rate_saa::{SaaRateComparison, expected_gamma, next_bound};
use analysis::{
    AnalysisError, GammaSupport, HaInitial, HaRateConfig, Reading, SaaInitial, SaaRateConfig,
    compare_ha, compare_saa, estimate_ha, estimate_saa, ha_iterations_to_target, measure_saa,
    saa_iterations_to_target,
};
use controllers::ha::HaParams;
use controllers::saa::{SaaParams, SaaVariant};
use controllers::spsa::GainSequence;
use models::joint::{JointPreset, preset};

fn macro_testbed() -> JointPreset {
    preset("macro-testbed").unwrap()
}

fn mems_leg() -> JointPreset {
    preset("mems-leg").unwrap()
}

fn ha_config(reading: Reading, initial: HaInitial, iterations: u32) -> HaRateConfig {
    HaRateConfig {
        reading,
        initial,
        iterations,
        ..HaRateConfig::new(HaParams::default())
    }
}

#[test]
fn ha_f_and_gamma_have_the_structure_of_4_11_and_4_15() {
    let p = HaParams::default();
    let t = sample_times(&p);
    assert_eq!(t.len(), 6);
    let f = f_matrix(&macro_testbed(), &t, Reading::Consistent);
    for n in 0..6 {
        // Every diagonal entry is the sup of the impulse response over [0, Ts].
        assert!((f[(n, n)] - f[(0, 0)]).abs() < 1e-9 * f[(0, 0)]);
        for i in 0..6 {
            assert!(f[(n, i)] >= 0.0);
            if i > n {
                assert_eq!(f[(n, i)], 0.0, "input after t_n cannot reach z(t_n)");
            }
        }
    }
    // (3.31): b/ω_d ≈ 164 per s, reached after a quarter period (8 ms) < Ts = 8.3 ms.
    assert!((f[(0, 0)] - 156.8).abs() < 0.1, "{}", f[(0, 0)]);
    let printed = f_matrix(&macro_testbed(), &t, Reading::AsPrinted);
    assert!((printed[(3, 1)] - t[3] * f[(3, 1)]).abs() < 1e-12);

    let e = estimate_ha(&macro_testbed(), &HaRateConfig::new(p.clone())).unwrap();
    let g = &e.gamma;
    // Causal Γ: lower triangular; interval 1 holds τp only.
    assert_eq!(g[0][0], e.gains[0]);
    assert!(
        g.iter()
            .enumerate()
            .all(|(n, row)| row[n + 1..].iter().all(|v| *v == 0.0))
    );
    // With F and Γ lower triangular the eigenvalues of FΓ are the products of the diagonals,
    // so the spectral radius of (4.20) is max_n (1 − x_n + x_n²).
    let x: Vec<f64> = (0..6).map(|n| e.f[n][n] * g[n][n]).collect();
    let expected = x.iter().map(|x| 1.0 - x + x * x).fold(0.0, f64::max);
    assert!((e.spectral_radius_map.unwrap() - expected).abs() < 1e-9 * expected);
    assert!(x[0] > 1.4, "the τp loop alone: F_11·γp = {}", x[0]);

    let full = estimate_ha(
        &macro_testbed(),
        &HaRateConfig {
            gamma_support: GammaSupport::Full,
            ..HaRateConfig::new(p)
        },
    )
    .unwrap();
    // Interval 2 holds τs and the first duty-pulse end, which the τd law moves with y_d.
    assert!(
        full.gamma[1][2] > 0.0 && e.gamma[1][2] == 0.0,
        "Full: instants of interval 2 use ε_3..ε_N"
    );
}

/// The acceptance for HA, as the equations give it. The measured error never exceeds the
/// estimated bound in any iteration — but with the dimensionally consistent reading the bound
/// grows ×1.58 per iteration (FΓ ≥ 0 with F_11·γp = 1.41 > 1: (4.9) assumes no instant steps past
/// τ*, while the real τp loop converges by overshooting), so it holds vacuously. As printed
/// (t_n kept, SI) it shrinks by ~1 % per iteration: a true but very loose bound.
#[test]
fn ha_measured_error_never_exceeds_the_bound() {
    let pre = macro_testbed();
    let c = compare_ha(
        &pre,
        &ha_config(Reading::Consistent, HaInitial::InputError, 40),
    )
    .unwrap();
    for p in c.error.iter().chain(&c.sample_error) {
        assert!(p.measured <= p.predicted, "k {}: {p:?}", p.k);
    }
    let measured_k = first_at_or_below(&c.measured.error, 0.01).unwrap();
    assert!(
        measured_k <= 6,
        "the HA controller reaches 0.01 at k = {measured_k}"
    );
    assert!(
        c.estimate.spectral_radius_map.unwrap() > 1.5,
        "vacuous: the bound diverges"
    );
    assert!(first_at_or_below(&c.estimate.predicted_error(), 0.01).is_none());

    let printed = compare_ha(&pre, &ha_config(Reading::AsPrinted, HaInitial::Exact, 400)).unwrap();
    for p in printed.error.iter().chain(&printed.sample_error) {
        assert!(p.measured <= p.predicted, "as printed, k {}: {p:?}", p.k);
    }
    let rho = printed.estimate.spectral_radius_map.unwrap();
    assert!(rho > 0.98 && rho < 1.0, "{rho}");
    let predicted_k = first_at_or_below(&printed.estimate.predicted_error(), 0.01).unwrap();
    assert!(
        predicted_k > 20 * measured_k,
        "{predicted_k} vs {measured_k}"
    );
}

#[test]
fn ha_output_bound_4_15_holds_in_every_iteration() {
    // F‖η^k‖₁ ≥ |z^k − z^*| at every sample (Hölder): the part of the estimator that is a bound.
    let pre = macro_testbed();
    let cfg = HaRateConfig::new(HaParams::default());
    let c = compare_ha(&pre, &cfg).unwrap();
    for (k, tau) in c.measured.tau_s.iter().enumerate() {
        let bound = output_bound_at(&pre, &cfg, *tau, c.estimate.tau_star_s).unwrap();
        for (n, (b, e)) in bound.iter().zip(&c.measured.sample_error[k]).enumerate() {
            assert!(
                e <= &(b * (1.0 + 1e-9) + 1e-12),
                "k {} n {}: {e} > {b}",
                k + 1,
                n + 1
            );
        }
    }
    // Its first iterate is w¹ of the default (InputError) estimate.
    assert_eq!(
        c.estimate.w[0],
        output_bound_at(&pre, &cfg, c.measured.tau_s[0], c.estimate.tau_star_s).unwrap()
    );
}

#[test]
fn ha_as_printed_from_the_input_error_starts_below_the_error() {
    // With t_n kept, F‖η¹‖₁ bounds t_n|ε_n|, not |ε_n|: already w¹ is below the true error.
    let c = compare_ha(
        &macro_testbed(),
        &ha_config(Reading::AsPrinted, HaInitial::InputError, 5),
    )
    .unwrap();
    assert!(
        c.error[0].predicted < c.error[0].measured,
        "{:?}",
        c.error[0]
    );
}

#[test]
fn ha_iterations_to_target_per_sample_rate() {
    let pre = macro_testbed();
    let consistent = ha_config(Reading::Consistent, HaInitial::InputError, 2000);
    let printed = ha_config(Reading::AsPrinted, HaInitial::Exact, 2000);
    for hz in [80.0, 100.0, 120.0, 150.0] {
        let ts = 1.0 / hz;
        assert_eq!(
            ha_iterations_to_target(&pre, &consistent, ts, true, 0.03).unwrap(),
            None,
            "{hz} Hz: the consistent bound diverges"
        );
        let k = ha_iterations_to_target(&pre, &printed, ts, true, 0.03).unwrap();
        assert!(k.is_some_and(|k| k > 100), "{hz} Hz: {k:?}");
    }
    // 60 Hz with t_N = 50 ms is exactly three samples.
    assert!(ha_iterations_to_target(&pre, &printed, 1.0 / 60.0, true, 0.03).is_ok());
}

fn saa_compare(params: SaaParams) -> SaaRateComparison {
    compare_saa(&mems_leg(), &SaaRateConfig::new(params)).unwrap()
}

/// The SAA acceptance for the default (secant) controller: the mean of 40 seeded runs stays
/// under the estimate in every one of 100 iterations, within its sampling error where the
/// estimate equals the expectation exactly (w is held at w¹ = E|ε¹| while `a` is calibrated,
/// and the secant's first Q + 1 motions are pure probes around τ¹).
#[test]
fn saa_default_mean_stays_under_the_estimate() {
    let c = saa_compare(SaaParams::default());
    assert_eq!(c.measured.runs.len(), 40);
    let se = &c.measured.standard_error;
    for (i, p) in c.error.iter().enumerate() {
        assert!(
            p.measured <= p.predicted + 3.0 * se[i],
            "k {}: {p:?} se {}",
            p.k,
            se[i]
        );
        if p.k > 4 {
            assert!(p.measured < p.predicted, "k {}: {p:?}", p.k);
        }
    }
    assert!(first_at_or_below(&c.measured.mean_error, 0.01).unwrap() <= 8);
}

/// Plain one-measurement SPSA (the law (4.22) models) does NOT stay under the estimate: its
/// mean error is 2-3× the bound from iteration ~15 on and reaches 0.01 about twice as late.
/// Why: (4.9) credits the whole step |T_q| = a_k J/c_k to a decrease of the input error, but in
/// one-measurement SPSA that step is mostly the zero-mean term J/(c_k σ_q); only its mean
/// −a_k ∂J/∂τ_q descends. At ε ≈ 0.1 the credited decrease F·Q·a_k ε²/(2c_k) is ~10× the
/// expected one a_k|∂z_f/∂τ|²ε. (4.23), the expected monotone decrease, does not imply (4.9).
#[test]
fn saa_plain_mean_exceeds_the_estimate() {
    for a in [None, Some(1.3e-5)] {
        let c = saa_compare(SaaParams {
            variant: SaaVariant::Plain,
            a,
            ..SaaParams::default()
        });
        let se = &c.measured.standard_error;
        for (i, p) in c.error.iter().enumerate().skip(14) {
            assert!(p.measured > p.predicted + se[i], "a {a:?} k {}: {p:?}", p.k);
        }
        let last = c.error.last().unwrap();
        assert!(last.measured > 2.0 * last.predicted, "a {a:?}: {last:?}");
        let predicted_k = first_at_or_below(&c.estimate.w, 0.01).unwrap();
        assert!(predicted_k <= 70, "a {a:?}: {predicted_k}");
        assert_eq!(
            first_at_or_below(&c.measured.mean_error, 0.01),
            None,
            "a {a:?}"
        );
    }
}

#[test]
fn saa_expected_initial_error_matches_the_first_motions() {
    let c = saa_compare(SaaParams {
        variant: SaaVariant::Plain,
        ..SaaParams::default()
    });
    let w1 = c.estimate.w[0];
    let m1 = c.measured.mean_error[0];
    assert!(
        (m1 - w1).abs() < 3.0 * c.measured.standard_error[0],
        "{m1} vs {w1}"
    );
}

#[test]
fn saa_recursion_is_4_26() {
    let g = GainSequence {
        a: 1.3e-5,
        big_a: 2000.0,
        alpha: 0.602,
        c: 5e-5,
        gamma: 0.101,
    };
    let (w, k, q, f) = (0.1, 3, 3, 386.0);
    let gamma = expected_gamma(&g, q, k, w, Reading::Consistent);
    assert!((gamma - 3.0 * g.a_k(k) * w / (2.0 * g.c_k(k))).abs() < 1e-18);
    let printed = expected_gamma(&g, q, k, w, Reading::AsPrinted);
    assert!((printed - gamma * w).abs() < 1e-18);
    let x = f * gamma;
    assert!((next_bound(f, gamma, w) - (1.0 - x + x * x) * w).abs() < 1e-15);
}

#[test]
fn saa_more_switches_need_fewer_iterations() {
    let pre = mems_leg();
    let cfg = SaaRateConfig {
        iterations: 5000,
        ..SaaRateConfig::new(SaaParams::default())
    };
    let ks: Vec<u64> = (2..=6)
        .map(|q| {
            saa_iterations_to_target(&pre, &cfg, q, 0.01)
                .unwrap()
                .unwrap()
        })
        .collect();
    assert!(ks.windows(2).all(|w| w[1] < w[0]), "{ks:?}");
}

#[test]
fn saa_runs_are_deterministic_per_seed() {
    let pre = mems_leg();
    let cfg = SaaRateConfig {
        iterations: 20,
        runs: 3,
        ..SaaRateConfig::new(SaaParams::default())
    };
    let a = measure_saa(&pre, &cfg).unwrap();
    assert_eq!(a, measure_saa(&pre, &cfg).unwrap());
    let b = measure_saa(
        &pre,
        &SaaRateConfig {
            first_seed: 100,
            ..cfg
        },
    )
    .unwrap();
    assert_ne!(a.runs, b.runs);
}

#[test]
fn bad_parameters_are_rejected_by_name() {
    let ha = macro_testbed();
    let msg = |e: AnalysisError| e.to_string();
    let e = estimate_ha(
        &ha,
        &ha_config(Reading::Consistent, HaInitial::InputError, 0),
    );
    assert!(msg(e.unwrap_err()).contains("iterations"));
    let e = estimate_ha(
        &ha,
        &ha_config(Reading::Consistent, HaInitial::Uniform(-1.0), 5),
    );
    assert!(msg(e.unwrap_err()).contains("e0"));
    let bad_gain = HaRateConfig::new(HaParams {
        gamma_p: 2.0,
        ..HaParams::default()
    });
    assert!(msg(estimate_ha(&ha, &bad_gain).unwrap_err()).contains("gamma_p"));
    let cfg = HaRateConfig::new(HaParams::default());
    let e = ha_iterations_to_target(&ha, &cfg, -1.0, true, 0.01).unwrap_err();
    assert!(msg(e).contains("sample_period_s"));
    let e = ha_iterations_to_target(&ha, &cfg, 0.01, true, 0.0).unwrap_err();
    assert!(msg(e).contains("target"));
    // 40 Hz holds only one sample in t_N = 50 ms.
    let e = ha_iterations_to_target(&ha, &cfg, 0.025, true, 0.01).unwrap_err();
    assert!(msg(e).contains("sample_period_ns"));

    let mems = mems_leg();
    let cfg = SaaRateConfig::new(SaaParams::default());
    let e = saa_iterations_to_target(&mems, &cfg, 0, 0.01).unwrap_err();
    assert!(msg(e).contains("switch_count"));
    let noisy = SaaRateConfig {
        noise_std: -1.0,
        ..cfg.clone()
    };
    assert!(msg(measure_saa(&mems, &noisy).unwrap_err()).contains("noise_std"));
    let zero_runs = SaaRateConfig {
        runs: 0,
        ..cfg.clone()
    };
    assert!(msg(measure_saa(&mems, &zero_runs).unwrap_err()).contains("runs"));
    let uniform = SaaRateConfig {
        initial: SaaInitial::Uniform(f64::NAN),
        ..cfg
    };
    assert!(msg(estimate_saa(&mems, &uniform).unwrap_err()).contains("e0"));
}

#[test]
fn results_serialize_to_json() {
    let ha = compare_ha(
        &macro_testbed(),
        &ha_config(Reading::Consistent, HaInitial::InputError, 60),
    )
    .unwrap();
    let json = serde_json::to_value(&ha).unwrap();
    assert_eq!(json["error"][0]["k"], 1);
    assert!(json["error"][0]["predicted"].is_number());
    assert!(json["error"][0]["measured"].is_number());
    // A diverged bound is +∞, written as null, not NaN.
    assert!(ha.estimate.predicted_error().iter().all(|v| !v.is_nan()));
    let saa = compare_saa(
        &mems_leg(),
        &SaaRateConfig {
            iterations: 5,
            runs: 2,
            ..SaaRateConfig::new(SaaParams::default())
        },
    )
    .unwrap();
    let json = serde_json::to_string(&saa).unwrap();
    assert!(json.contains("\"cost\"") && json.contains("\"violating_fraction\""));
}

/// Prints the figures of the report (`--nocapture`).
#[test]
fn report() {
    let ha = compare_ha(
        &macro_testbed(),
        &ha_config(Reading::Consistent, HaInitial::InputError, 12),
    )
    .unwrap();
    let ha_printed = compare_ha(
        &macro_testbed(),
        &ha_config(Reading::AsPrinted, HaInitial::Exact, 400),
    )
    .unwrap();
    println!("HA macro-testbed, HaParams::default(): controller error, bound vs measured");
    println!("  k   consistent   as-printed   measured");
    for i in 0..12 {
        println!(
            "{:3}   {:10.3e}   {:10.3e}   {:8.2e}",
            i + 1,
            ha.error[i].predicted,
            ha_printed.error[i].predicted,
            ha.error[i].measured
        );
    }
    println!(
        "  reach 0.01: consistent {:?}, as printed {:?}, measured {:?}",
        first_at_or_below(&ha.estimate.predicted_error(), 0.01),
        first_at_or_below(&ha_printed.estimate.predicted_error(), 0.01),
        first_at_or_below(&ha.measured.error, 0.01)
    );
    println!(
        "  ρ(FΓ), ρ(map): consistent {:?} {:?}; as printed {:?} {:?}; τ* {:?}",
        ha.estimate.spectral_radius_fg,
        ha.estimate.spectral_radius_map,
        ha_printed.estimate.spectral_radius_fg,
        ha_printed.estimate.spectral_radius_map,
        ha.estimate.tau_star_s
    );
    let pre = macro_testbed();
    let printed = ha_config(Reading::AsPrinted, HaInitial::Exact, 3000);
    for hz in [60.0, 80.0, 100.0, 120.0, 150.0, 200.0, 300.0, 400.0, 500.0] {
        let at = |fd| {
            [0.03, 0.01].map(|t| ha_iterations_to_target(&pre, &printed, 1.0 / hz, fd, t).unwrap())
        };
        println!(
            "  {hz:5} Hz: as-printed iterations to 0.03/0.01: f_d = 1/Ts {:?}, f_d = 150 Hz {:?}",
            at(true),
            at(false)
        );
    }

    for (name, params) in [
        ("default (secant)", SaaParams::default()),
        (
            "plain",
            SaaParams {
                variant: SaaVariant::Plain,
                ..SaaParams::default()
            },
        ),
        (
            "plain, a = 1.3e-5",
            SaaParams {
                variant: SaaVariant::Plain,
                a: Some(1.3e-5),
                ..SaaParams::default()
            },
        ),
    ] {
        let c = compare_saa(
            &mems_leg(),
            &SaaRateConfig {
                iterations: 300,
                ..SaaRateConfig::new(params)
            },
        )
        .unwrap();
        println!(
            "SAA mems-leg {name}: a = {:.3e}, F = {:.1}; w vs mean of 40 runs (± s.e.)",
            c.estimate.a, c.estimate.f
        );
        for i in (0..10).chain([19, 49, 99, 199, 299]) {
            println!(
                "{:4}   {:9.3e}   {:9.3e} ± {:8.2e}   runs above w {:.2}",
                i + 1,
                c.error[i].predicted,
                c.error[i].measured,
                c.measured.standard_error[i],
                c.violating_fraction[i]
            );
        }
        println!(
            "  reach 0.01: predicted {:?}, measured mean {:?}",
            first_at_or_below(&c.estimate.w, 0.01),
            first_at_or_below(&c.measured.mean_error, 0.01)
        );
    }
    let cfg = SaaRateConfig {
        iterations: 5000,
        ..SaaRateConfig::new(SaaParams::default())
    };
    let plain = SaaRateConfig {
        params: SaaParams {
            variant: SaaVariant::Plain,
            a: Some(1.3e-5),
            ..SaaParams::default()
        },
        ..cfg.clone()
    };
    for q in 1..=12 {
        println!(
            "  Q = {q:2}: predicted iterations to 0.01: (3.45) a {:?}, a = 1.3e-5 {:?}",
            saa_iterations_to_target(&mems_leg(), &cfg, q, 0.01).unwrap(),
            saa_iterations_to_target(&mems_leg(), &plain, q, 0.01).unwrap()
        );
    }
}
