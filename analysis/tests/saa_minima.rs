//! Tests of the SAA local-minimum analysis (3.53)-(3.57), Appendix C.
mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use analysis::saa_minima::axis;
use analysis::{
    AnalysisError, DerivativeForm, GronwallForm, MinimaModel, SaaAnalyzer, SaaMinimaConfig,
    analyze_saa_minima,
};
use models::joint::{JointPreset, TruePlant, UncertaintySpec, preset, simulate_on_off};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TF: f64 = 2e-3;
const H: f64 = 10e-6;
const FORMS: [GronwallForm; 2] = [GronwallForm::Printed, GronwallForm::Kernel];

fn mems() -> MinimaModel {
    MinimaModel::from_preset(&preset("mems-leg").unwrap())
}

fn analyzer(model: MinimaModel, initial_on: bool, g: GronwallForm) -> SaaAnalyzer {
    SaaAnalyzer::new(model, TF, H, initial_on, g).unwrap()
}

/// τ on the 10 µs grid: the reported optimum, the initial guess, one near the sign change of
/// ∂y_f/∂τ1 (t_f − τ1 ≈ half a period) and one with Q = 4.
fn taus() -> Vec<Vec<f64>> {
    vec![
        vec![0.5e-3, 0.89e-3, 1.27e-3],
        vec![0.7e-3, 1.1e-3, 1.7e-3],
        vec![0.2e-3, 0.6e-3, 1.5e-3],
        vec![0.1e-3, 0.45e-3, 0.9e-3, 1.6e-3],
    ]
}

/// `mems-leg`, or with C′ = C (`tight`): then the corners use the whole Lipschitz budget the
/// sensitivity bounds allow, which makes the containment test sharper.
fn joint(tight: bool) -> JointPreset {
    let mut p = preset("mems-leg").unwrap();
    if tight {
        p.bounds.c_xb_prime = p.bounds.c_xb.clone();
        p.bounds.c_u_prime = p.bounds.c_u.clone();
    }
    p
}

fn y_f(spec: UncertaintySpec, seed: u64, initial_on: bool, tau: &[f64]) -> f64 {
    y_f_of(&joint(false), spec, seed, initial_on, tau)
}

fn y_f_of(p: &JointPreset, spec: UncertaintySpec, seed: u64, initial_on: bool, tau: &[f64]) -> f64 {
    let plant = TruePlant::from_spec(p, &spec, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
    simulate_on_off(&plant, initial_on, tau, &[TF])[0]
}

/// Central difference of y_f in τ_q with step `d` (s).
fn fd(spec: UncertaintySpec, seed: u64, initial_on: bool, tau: &[f64], q: usize, d: f64) -> f64 {
    fd_of(&joint(false), spec, seed, initial_on, tau, q, d)
}

fn fd_of(
    j: &JointPreset,
    spec: UncertaintySpec,
    seed: u64,
    initial_on: bool,
    tau: &[f64],
    q: usize,
    d: f64,
) -> f64 {
    let mut p = tau.to_vec();
    let mut m = tau.to_vec();
    p[q] += d;
    m[q] -= d;
    (y_f_of(j, spec, seed, initial_on, &p) - y_f_of(j, spec, seed, initial_on, &m)) / (2.0 * d)
}

#[test]
fn nominal_derivative_equals_finite_difference_of_exact_response() {
    for initial_on in [false, true] {
        let an = analyzer(mems(), initial_on, GronwallForm::Printed);
        for tau in taus() {
            let s = an.sensitivity(&tau).unwrap();
            let z = y_f(UncertaintySpec::None, 0, initial_on, &tau);
            assert!((s.y_f_nominal - z).abs() < 1e-12, "{tau:?}");
            for (q, sw) in s.switches.iter().enumerate() {
                let f = fd(UncertaintySpec::None, 0, initial_on, &tau, q, 1e-8);
                assert!(
                    (sw.nominal - f).abs() <= 1e-5 * (1.0 + f.abs()),
                    "on={initial_on} {tau:?} q={q}: {} vs FD {f}",
                    sw.nominal
                );
            }
        }
    }
}

#[test]
fn zero_bounds_collapse_every_range_to_the_nominal_value() {
    let zero = mems().scaled(0.0).unwrap();
    for g in FORMS {
        let an = analyzer(zero.clone(), false, g);
        for tau in taus() {
            let s = an.sensitivity(&tau).unwrap();
            assert_eq!((s.y_f.lo, s.y_f.hi), (s.y_f_nominal, s.y_f_nominal));
            for sw in &s.switches {
                for form in [DerivativeForm::Printed, DerivativeForm::Jump] {
                    let r = sw.range(form);
                    let tol = 1e-9 * sw.nominal.abs().max(1.0);
                    assert!(r.width() == 0.0, "{g:?} {form:?} {r:?}");
                    assert!((r.lo - sw.nominal).abs() <= tol, "{g:?} {form:?} {r:?}");
                }
            }
        }
    }
}

#[test]
fn ranges_shrink_monotonically_with_the_bounds() {
    let tau = [0.5e-3, 0.89e-3, 1.27e-3];
    for g in FORMS {
        let mut prev: Option<Vec<f64>> = None;
        for factor in [1.0, 0.5, 0.1, 0.01, 0.001] {
            let an = analyzer(mems().scaled(factor).unwrap(), false, g);
            let s = an.sensitivity(&tau).unwrap();
            let mut widths = vec![s.y_f.width()];
            for sw in &s.switches {
                for form in [DerivativeForm::Printed, DerivativeForm::Jump] {
                    let r = sw.range(form);
                    assert!(r.contains(sw.nominal), "{g:?} {factor} {r:?}");
                    widths.push(r.width());
                }
            }
            if let Some(p) = &prev {
                assert!(p.iter().zip(&widths).all(|(a, b)| b < a), "{g:?} {factor}");
            }
            if factor == 0.001 {
                // Linear in the bounds near zero: the relative width is of the order of the factor.
                for sw in &s.switches {
                    let w = sw.range(DerivativeForm::Jump).width();
                    assert!(w < 0.02 * sw.nominal.abs(), "{g:?}: {w} vs {}", sw.nominal);
                }
            }
            prev = Some(widths);
        }
    }
}

#[test]
fn every_sampled_plant_has_its_derivative_and_output_inside_the_ranges() {
    for (g, tight, initial_on) in [
        (GronwallForm::Printed, false, false),
        (GronwallForm::Kernel, false, false),
        (GronwallForm::Printed, true, false),
        (GronwallForm::Kernel, true, false),
        (GronwallForm::Kernel, true, true),
    ] {
        let j = joint(tight);
        let an = analyzer(MinimaModel::from_preset(&j), initial_on, g);
        for tau in taus() {
            let s = an.sensitivity(&tau).unwrap();
            for (spec, seed) in common::family_specs() {
                let y = y_f_of(&j, spec, seed, initial_on, &tau);
                assert!(
                    s.y_f.contains(y),
                    "{g:?} {tau:?} {spec:?}: y_f {y} ∉ {:?}",
                    s.y_f
                );
                for (q, sw) in s.switches.iter().enumerate() {
                    let f = fd_of(&j, spec, seed, initial_on, &tau, q, 1e-6);
                    for form in [
                        DerivativeForm::Printed,
                        DerivativeForm::Jump,
                        DerivativeForm::Intersection,
                    ] {
                        let r = sw.range(form);
                        assert!(
                            r.contains(f),
                            "{g:?} {form:?} {tau:?} {spec:?} q={q}: FD {f} ∉ {r:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_family_really_spreads_the_derivative() {
    // The ranges are not vacuous: some sampled plant's derivative differs from the nominal one
    // by a visible fraction of the range's half-width.
    let an = analyzer(mems(), false, GronwallForm::Kernel);
    let tau = [0.5e-3, 0.89e-3, 1.27e-3];
    let s = an.sensitivity(&tau).unwrap();
    let sw = &s.switches[0];
    let spread = common::family_specs()
        .into_iter()
        .map(|(spec, seed)| (fd(spec, seed, false, &tau, 0, 1e-6) - sw.nominal).abs())
        .fold(0.0, f64::max);
    assert!(
        spread > 0.05 * 0.5 * sw.range(DerivativeForm::Jump).width(),
        "{spread}"
    );
}

fn coarse() -> SaaMinimaConfig {
    let a = axis(0.1e-3, 1.9e-3, 0.2e-3);
    SaaMinimaConfig {
        axes_s: vec![a.clone(), a.clone(), a],
        ..SaaMinimaConfig::default()
    }
}

#[test]
fn scan_is_independent_of_threads_and_reports_progress() {
    let calls = AtomicUsize::new(0);
    let max = AtomicUsize::new(0);
    let progress = |done: usize, total: usize| {
        assert!(done <= total);
        calls.fetch_add(1, Ordering::Relaxed);
        max.fetch_max(done, Ordering::Relaxed);
    };
    let mut results = Vec::new();
    for threads in [1, 2, 3] {
        calls.store(0, Ordering::Relaxed);
        let cfg = SaaMinimaConfig {
            threads,
            ..coarse()
        };
        let r = analyze_saa_minima(&mems(), &cfg, &progress).unwrap();
        // C(10, 3) strictly ordered triples of a 10-value axis.
        assert_eq!(r.points.len(), 120);
        assert_eq!(calls.load(Ordering::Relaxed), 120);
        assert_eq!(max.load(Ordering::Relaxed), 120);
        results.push(r);
    }
    assert_eq!(results[0].points, results[1].points);
    assert_eq!(results[0].points, results[2].points);
    assert_eq!(results[0].summary, results[2].summary);
}

#[test]
fn scan_is_consistent_with_its_points() {
    let r = analyze_saa_minima(&mems(), &coarse(), &|_, _| {}).unwrap();
    let s = &r.summary;
    let stationary: Vec<_> = r
        .points
        .iter()
        .filter(|p| p.possibly_stationary())
        .collect();
    assert_eq!(s.stationary_points, stationary.len());
    let reach = s.reachable_output.unwrap();
    for p in &r.points {
        assert!(reach.lo <= p.sensitivity.y_f.lo && p.sensitivity.y_f.hi <= reach.hi);
        for (q, sw) in p.sensitivity.switches.iter().enumerate() {
            let zero = sw.range(r.config.form).contains_zero();
            assert!(!zero || p.possibly_zero[q]);
        }
    }
    for gap in &s.free_output_gaps {
        for p in &stationary {
            let y = p.sensitivity.y_f;
            assert!(y.hi <= gap.lo || y.lo >= gap.hi, "{gap:?} overlaps {y:?}");
        }
    }
    if let Some(b) = &s.initial_box {
        let inside = r.points.iter().filter(|p| {
            p.sensitivity
                .tau_s
                .iter()
                .zip(&b.tau_ranges_s)
                .all(|(t, i)| i.lo - 1e-12 <= *t && *t <= i.hi + 1e-12)
        });
        let pts: Vec<_> = inside.collect();
        assert_eq!(pts.len(), b.points);
        assert!(pts.iter().all(|p| !p.possibly_stationary()));
    }
    if let Some(b) = &s.monotone_box {
        let signs = b.signs.as_ref().unwrap();
        for p in r.points.iter().filter(|p| {
            p.sensitivity
                .tau_s
                .iter()
                .zip(&b.tau_ranges_s)
                .all(|(t, i)| i.lo - 1e-12 <= *t && *t <= i.hi + 1e-12)
        }) {
            assert_eq!(&p.signs, signs);
        }
    }
}

#[test]
fn bad_inputs_are_rejected_with_the_parameter_named() {
    let an = analyzer(mems(), false, GronwallForm::Printed);
    assert!(matches!(
        an.sensitivity(&[0.5e-3, 0.895e-3]),
        Err(AnalysisError::InstantOffGrid { q: 2, .. })
    ));
    assert!(matches!(
        an.sensitivity(&[]),
        Err(AnalysisError::OutOfRange { .. })
    ));
    assert!(matches!(
        an.sensitivity(&[0.5e-3, 2.5e-3]),
        Err(AnalysisError::OutOfRange { name: "tau_q", .. })
    ));
    assert!(matches!(
        an.sensitivity(&[0.9e-3, 0.5e-3]),
        Err(AnalysisError::Schedule(_))
    ));
    assert!(matches!(
        an.sensitivity(&[f64::NAN]),
        Err(AnalysisError::Schedule(_))
    ));
    assert!(matches!(
        SaaAnalyzer::new(mems(), 2.005e-3, H, false, GronwallForm::Printed),
        Err(AnalysisError::OutOfRange { name: "t_f_s", .. })
    ));
    assert!(SaaAnalyzer::new(mems(), TF, -1.0, false, GronwallForm::Printed).is_err());
    assert!(mems().scaled(-1.0).is_err());
    assert!(mems().scaled(f64::NAN).is_err());
    let mut bad = mems();
    bad.bounds.c_u_prime[(1, 0)] = -1.0;
    assert!(matches!(
        SaaAnalyzer::new(bad, TF, H, false, GronwallForm::Printed),
        Err(AnalysisError::Bounds { what: "C_u'", .. })
    ));
    let run = |cfg: SaaMinimaConfig| analyze_saa_minima(&mems(), &cfg, &|_, _| {});
    assert!(matches!(
        run(SaaMinimaConfig {
            threads: 0,
            ..coarse()
        }),
        Err(AnalysisError::OutOfRange {
            name: "threads",
            ..
        })
    ));
    assert!(
        run(SaaMinimaConfig {
            axes_s: vec![],
            ..coarse()
        })
        .is_err()
    );
    assert!(
        run(SaaMinimaConfig {
            axes_s: vec![vec![1e-3, 0.5e-3]],
            ..coarse()
        })
        .is_err()
    );
    assert!(matches!(
        run(SaaMinimaConfig {
            axes_s: vec![vec![0.5e-3, 0.905e-3]],
            ..coarse()
        }),
        Err(AnalysisError::InstantOffGrid { .. })
    ));
}

#[test]
#[ignore = "full default grid (~10^4 points); run with --ignored --nocapture for the report"]
fn mems_leg_default_grid_report() {
    for gronwall in [GronwallForm::Printed, GronwallForm::Kernel] {
        for form in [
            DerivativeForm::Printed,
            DerivativeForm::Jump,
            DerivativeForm::Intersection,
        ] {
            let cfg = SaaMinimaConfig {
                gronwall,
                form,
                ..SaaMinimaConfig::default()
            };
            let start = std::time::Instant::now();
            let r = analyze_saa_minima(&mems(), &cfg, &|_, _| {}).unwrap();
            let el = start.elapsed();
            let s = &r.summary;
            let j = |v: &dyn erased::Ser| v.json();
            println!(
                "== {gronwall:?} {form:?}: {el:.2?} points {} stationary {} certain {}\n  reachable {}\n  free {}\n  gaps {}\n  fig3.11 {}\n  box {}\n  monotone {}\n  diss box {}",
                s.points,
                s.stationary_points,
                s.certain_points,
                j(&s.reachable_output),
                j(&s.free_output_range),
                j(&s.free_output_gaps),
                j(&s.figure_3_11_gap),
                j(&s.initial_box),
                j(&s.monotone_box),
                j(&s.dissertation_box),
            );
        }
    }
}

mod erased {
    pub trait Ser {
        fn json(&self) -> String;
    }
    impl<T: serde::Serialize> Ser for T {
        fn json(&self) -> String {
            serde_json::to_string(self).unwrap()
        }
    }
}
