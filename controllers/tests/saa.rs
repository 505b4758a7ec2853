//! SAA (§3.4) on the MEMS leg (3.58): r 0.3 rad, τ¹ = [0.7, 1.1, 1.7] ms, t_f 2 ms,
//! a 1.3e-5, c 5e-5, A 2000, noise N(0, 0.01²).
mod common;

use common::*;
use controllers::api::{JointController, Program};
use controllers::saa::{SaaController, SaaParams, SaaVariant};
use controllers::sensing_off::SensingOffParams;
use models::joint::{TruePlant, UncertaintySpec, preset};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

const TF: f64 = 0.002;

fn params(v: SaaVariant) -> SaaParams {
    SaaParams {
        r: 0.3,
        tau_init_s: vec![0.7e-3, 1.1e-3, 1.7e-3],
        t_f_s: TF,
        variant: v,
        a: Some(1.3e-5),
        c: 5e-5,
        a_g: 2000.0,
        sensing_off: SensingOffParams::ALWAYS_ON,
        ..SaaParams::default()
    }
}

/// Results of seeded runs.
#[derive(Debug, Default)]
struct Study {
    /// First motion whose (noise-free) output was within 0.01 of r, per run.
    first_true: Vec<f64>,
    /// First motion whose measured output was within 0.01, per run.
    first_measured: Vec<f64>,
    /// Runs whose final unperturbed τ̂ gives |y_f − r| ≤ 0.01.
    end_ok: usize,
    /// Fraction of the last 50 motions within 0.01 (noise-free).
    late_ok: f64,
    runs: usize,
}

impl Study {
    fn print(&self, name: &str) {
        println!(
            "SAA {name}: motions to first |y_f − r| ≤ 0.01: median {} p90 {} (measured-output criterion: median {} p90 {}); \
             {}/{} runs end within 0.01 (τ̂ replayed); last-50 motions within 0.01: {:.1}%",
            percentile(&self.first_true, 0.5),
            percentile(&self.first_true, 0.9),
            percentile(&self.first_measured, 0.5),
            percentile(&self.first_measured, 0.9),
            self.end_ok,
            self.runs,
            100.0 * self.late_ok
        );
    }
}

fn study<P: Plant>(plant: &P, p: &SaaParams, seeds: std::ops::Range<u64>, motions: u64) -> Study {
    let mut st = Study::default();
    for seed in seeds {
        let mut c = SaaController::with_seed(p.clone(), seed).unwrap();
        let mut noise = Noise::new(0x5AA0_0000 + seed, 0.01);
        let (mut ft, mut fm) = (None, None);
        for k in 1..=motions {
            let tr = run_iteration(plant, &mut c, k, &mut noise, 20.0, TF);
            let (_, y, ym) = tr.samples[0];
            assert!((c.report().error - (ym - p.r).abs()).abs() < 1e-15);
            if (y - p.r).abs() <= 0.01 {
                ft.get_or_insert(k);
                if k > motions - 50 {
                    st.late_ok += 1.0 / 50.0;
                }
            }
            if (ym - p.r).abs() <= 0.01 {
                fm.get_or_insert(k);
            }
        }
        let y_hat = y_at(plant, p.initial_on, &p.schedule(c.tau_hat()).toggles_s, TF);
        st.end_ok += usize::from((y_hat - p.r).abs() <= 0.01);
        st.first_true.push(ft.map_or(f64::INFINITY, |x| x as f64));
        st.first_measured
            .push(fm.map_or(f64::INFINITY, |x| x as f64));
        st.runs += 1;
    }
    st.late_ok /= st.runs as f64;
    st
}

#[test]
fn saa_acceptance_100_runs_of_300_motions() {
    let plant = nominal("mems-leg");
    let p0 = params(SaaVariant::Plain);
    let y1 = y_at(&plant, false, &p0.schedule(&p0.tau_init_s).toggles_s, TF);
    let opt = y_at(
        &plant,
        false,
        &p0.schedule(&[0.5e-3, 0.89e-3, 1.27e-3]).toggles_s,
        TF,
    );
    let opt_on = y_at(
        &plant,
        true,
        &p0.schedule(&[0.5e-3, 0.89e-3, 1.27e-3]).toggles_s,
        TF,
    );
    println!(
        "SAA nominal y_f(τ¹) = {y1:.4}; reported optimum gives {opt:.4} (initially off), {opt_on:.4} (initially on)"
    );
    for v in [SaaVariant::Plain, SaaVariant::Secant] {
        let st = study(&plant, &params(v), 0..100, 300);
        st.print(&format!("{v:?} nominal"));
        assert!(st.end_ok >= 95, "{v:?}: {}", st.end_ok);
        if v == SaaVariant::Secant {
            assert!(percentile(&st.first_true, 0.5) < 10.0);
            assert!(percentile(&st.first_true, 0.9) <= 10.0);
            assert!(st.late_ok >= 0.95, "probes stay within 0.01");
        }
    }
}

#[test]
fn saa_at_the_corners_and_on_nonlinear_draws() {
    let pre = preset("mems-leg").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut plants: Vec<(String, TruePlant)> = (0..8)
        .map(|i| {
            (
                format!("corner {i}"),
                TruePlant::from_spec(&pre, &UncertaintySpec::Corner(i), &mut rng).unwrap(),
            )
        })
        .collect();
    for i in 0..2 {
        plants.push((
            format!("draw {i}"),
            TruePlant::from_spec(&pre, &UncertaintySpec::Draw, &mut rng).unwrap(),
        ));
    }
    for (name, plant) in &plants {
        for v in [SaaVariant::Plain, SaaVariant::Secant] {
            let runs = if plant.is_linear() { 20 } else { 5 };
            let st = study(plant, &params(v), 0..runs, 300);
            st.print(&format!("{v:?} {name}"));
            assert!(st.end_ok as f64 >= 0.9 * runs as f64, "{v:?} {name}");
            if v == SaaVariant::Secant {
                assert!(percentile(&st.first_true, 0.5) < 10.0, "{name}");
            }
        }
    }
}

#[test]
fn saa_auto_gain_by_3_45() {
    let plant = nominal("mems-leg");
    let p = SaaParams {
        a: None,
        ..params(SaaVariant::Plain)
    };
    let c = {
        let mut c = SaaController::with_seed(p.clone(), 3).unwrap();
        let mut noise = Noise::new(3, 0.01);
        for k in 1..=9 {
            run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF);
            if k < 8 {
                assert!(c.gain_a().is_none());
                assert_eq!(c.tau_hat(), &p.tau_init_s[..], "no step while calibrating");
            }
        }
        c
    };
    let a = c.gain_a().unwrap();
    println!("SAA (3.45): a = {a:.3e} (desired first change 5 µs); §3.4.3 uses 1.3e-5");
    assert!(a > 1e-7 && a < 1e-3, "{a}");
    let st = study(&plant, &p, 0..100, 300);
    st.print("Plain auto-a nominal");
    assert!(st.end_ok >= 95, "{}", st.end_ok);
}

#[test]
fn saa_program_follows_3_40_and_ends_off() {
    let p = params(SaaVariant::Plain);
    let s = p.schedule(&[0.5e-3, 0.9e-3, 1.3e-3]);
    assert!(!s.initial_on);
    assert_eq!(
        s.toggles_s,
        vec![0.5e-3, 0.9e-3, 1.3e-3, TF],
        "on at τ3 → off at t_f"
    );
    let on = SaaParams {
        initial_on: true,
        ..p.clone()
    };
    assert_eq!(
        on.schedule(&[0.5e-3, 0.9e-3, 1.3e-3]).toggles_s,
        vec![0.5e-3, 0.9e-3, 1.3e-3]
    );
    // One perturbed motion, one sample at t_f.
    let mut c = SaaController::with_seed(p.clone(), 1).unwrap();
    let plan = c.begin_iteration(1);
    assert_eq!(plan.samples.count, 1);
    assert_eq!(plan.samples.first_ns, 2_000_000);
    let Program::OnOff {
        initial_on,
        toggles_s,
    } = plan.program
    else {
        panic!()
    };
    assert!(!initial_on);
    assert_eq!(toggles_s.len(), 4);
    for (a, t) in c.applied().iter().zip(&p.tau_init_s) {
        assert!(((a - t).abs() - 5e-5).abs() < 1e-12, "τ̂ + c₁σ with c₁ = c");
    }
}

#[test]
fn saa_constraints_3_46_and_ordering() {
    // Start above the target: y_f¹ > r, so τ̂ stays in [0, τ¹] componentwise, ordered.
    let plant = nominal("mems-leg");
    for v in [SaaVariant::Plain, SaaVariant::Secant] {
        let p = SaaParams {
            r: 0.12,
            ..params(v)
        };
        let mut c = SaaController::with_seed(p.clone(), 5).unwrap();
        let mut noise = Noise::new(5, 0.01);
        for k in 1..=100 {
            run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF);
            let t = c.tau_hat();
            assert!(t.windows(2).all(|w| w[0] <= w[1]), "{t:?}");
            assert!(
                t.iter()
                    .zip(&p.tau_init_s)
                    .all(|(a, b)| *a >= 0.0 && a <= b),
                "{v:?} {t:?}"
            );
            assert!(c.applied().windows(2).all(|w| w[0] <= w[1]));
            assert!(c.applied().iter().all(|&a| (0.0..=TF).contains(&a)));
        }
        let y = y_at(&plant, false, &p.schedule(c.tau_hat()).toggles_s, TF);
        println!("SAA {v:?} r = 0.12 from above: y_f(τ̂) = {y:.4}");
        assert!((y - 0.12).abs() < 0.02, "{v:?}: {y}");
    }
}

#[test]
fn saa_is_deterministic_per_seed() {
    let plant = nominal("mems-leg");
    for v in [SaaVariant::Plain, SaaVariant::Secant] {
        let run = |seed: u64| {
            let mut c = SaaController::with_seed(params(v), seed).unwrap();
            let mut noise = Noise::new(99, 0.01);
            let mut out = Vec::new();
            for k in 1..=40 {
                run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF);
                out.extend(c.applied().iter().map(|x| x.to_bits()));
            }
            out
        };
        assert_eq!(run(4), run(4));
        assert_ne!(run(4), run(5));
        // A clone mid-run (state snapshot) continues bit for bit like the original.
        let mut a = SaaController::with_seed(params(v), 6).unwrap();
        let mut na = Noise::new(7, 0.01);
        for k in 1..=10 {
            run_iteration(&plant, &mut a, k, &mut na, 20.0, TF);
        }
        let mut b = a.clone();
        let mut nb = Noise::new(8, 0.01);
        let mut na = Noise::new(8, 0.01);
        for k in 11..=30 {
            run_iteration(&plant, &mut a, k, &mut na, 20.0, TF);
            run_iteration(&plant, &mut b, k, &mut nb, 20.0, TF);
            let bits =
                |c: &SaaController| c.applied().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b));
        }
        let a = SaaController::new(params(v), ChaCha8Rng::seed_from_u64(4)).unwrap();
        let b = SaaController::with_seed(params(v), 4).unwrap();
        assert_eq!(format!("{:?}", a.tau_hat()), format!("{:?}", b.tau_hat()));
    }
}

#[test]
fn saa_step_9_terminates_then_replays_unperturbed() {
    let plant = nominal("mems-leg");
    let p = SaaParams {
        max_iterations: 30,
        ..params(SaaVariant::Secant)
    };
    let mut c = SaaController::with_seed(p, 8).unwrap();
    let mut noise = Noise::new(8, 0.01);
    for k in 1..=30 {
        run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF);
    }
    assert!(c.terminated());
    let tau = c.tau_hat().to_vec();
    for k in 31..=40 {
        let tr = run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF);
        assert!(tr.samples.is_empty(), "sensing off");
        assert_eq!(c.applied(), &tau[..], "unperturbed τ̂");
        assert!(!c.report().sensing_on);
        assert!(c.report().error.is_nan());
    }
    assert_eq!(c.spsa_iterations(), 30);
}

#[test]
fn saa_sensing_off_with_rechecks() {
    let plant = nominal("mems-leg");
    let p = SaaParams {
        sensing_off: SensingOffParams {
            tolerance: 0.02,
            hold_iterations: 3,
            recheck_every: 10,
        },
        ..params(SaaVariant::Secant)
    };
    let mut c = SaaController::with_seed(p.clone(), 2).unwrap();
    let mut noise = Noise::new(2, 0.01);
    let mut measured = 0;
    for k in 1..=100 {
        measured += run_iteration(&plant, &mut c, k, &mut noise, 20.0, TF)
            .samples
            .len();
    }
    let st = c.stats();
    println!("SAA sensing-off: {st:?}");
    let at = st.converged_at.expect("converged");
    assert!(at <= 20, "{at}");
    assert_eq!(st.measurements as usize, measured);
    assert!(measured < 40, "{measured}");
    let y = y_at(&plant, false, &p.schedule(c.tau_hat()).toggles_s, TF);
    assert!((y - 0.3).abs() < 0.02, "{y}");
}

/// `release_s`: the rise is adapted, the fixed release follows it in every motion.
#[test]
fn release_toggles_follow_the_instants_and_are_validated() {
    let p = SaaParams {
        release_s: vec![8.5e-3, 9.1e-3, 9.7e-3],
        tau_init_s: vec![0.0, 0.6e-3, 1.2e-3],
        ..params(SaaVariant::Secant)
    };
    let mut c = SaaController::with_seed(p.clone(), 3).unwrap();
    let plan = c.begin_iteration(1);
    let Program::OnOff {
        initial_on,
        toggles_s,
    } = plan.program
    else {
        panic!("SAA gives an on-off program");
    };
    assert!(!initial_on);
    assert_eq!(toggles_s.len(), 6, "{toggles_s:?}");
    assert_eq!(&toggles_s[3..], &[8.5e-3, 9.1e-3, 9.7e-3]);
    assert!(toggles_s[..3].iter().all(|t| *t <= TF));
    // An odd count would leave the input on; a toggle before t_f is out of range.
    for (release, needle) in [
        (vec![8.5e-3, 9.1e-3], "must end off"),
        (
            vec![1.0e-3, 9.1e-3, 9.7e-3],
            "controller.saa.release_s = 0.001",
        ),
        (
            vec![8.5e-3, f64::NAN, 9.7e-3],
            "controller.saa.release_s = NaN",
        ),
    ] {
        let bad = SaaParams {
            release_s: release,
            ..p.clone()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
}
