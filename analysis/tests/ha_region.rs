//! The HA convergence analysis of §3.3.3 on a coarse grid for `macro-testbed`.

use analysis::ha_region::interior_points;
use analysis::{HaConfig, analyze_ha};
use models::joint::preset;

fn coarse() -> HaConfig {
    let ts = 0.0083;
    HaConfig {
        tau_p_s: interior_points(0.0, ts, 4),
        tau_s_s: interior_points(ts, 2.0 * ts, 3),
        tau_d_s: interior_points(0.0, 1.0 / 150.0, 3),
        shift_fractions: vec![-1.0, 1.0],
        ..HaConfig::default()
    }
}

#[test]
fn coarse_region_is_structurally_sound() {
    let p = preset("macro-testbed").unwrap();
    let cfg = coarse();
    let start = std::time::Instant::now();
    let r = analyze_ha(&p, &cfg).unwrap();
    println!(
        "{}\n({:.2?} for {} points)",
        r.summary(),
        start.elapsed(),
        r.points.len()
    );
    assert_eq!(r.points.len(), 4 * 3 * 3);
    assert!(r.points.iter().all(|p| p.valid));
    assert!(
        r.points
            .iter()
            .all(|p| p.c_delta.iter().all(|v| v.is_finite() && *v > 0.0))
    );
    assert!(r.row_counts.iter().all(|c| *c <= r.points.len()));
    assert!(r.region_count <= r.row_counts.into_iter().min().unwrap());
    if r.region_count > 0 {
        let (lo, hi) = r.r_bounds.unwrap();
        assert!(lo.is_finite() && hi.is_finite());
        let g = r.gains.unwrap();
        for v in [g.gamma_p, g.gamma_s, g.gamma_d_over_fd] {
            assert!(v.is_finite() && v > 0.0, "{g:?}");
        }
    } else {
        assert!(r.r_bounds.is_none() && r.gains.is_none());
    }
}

#[test]
fn result_does_not_depend_on_thread_count() {
    let p = preset("macro-testbed").unwrap();
    let mut cfg = coarse();
    cfg.tau_p_s.truncate(2);
    let one = analyze_ha(
        &p,
        &HaConfig {
            threads: 1,
            ..cfg.clone()
        },
    )
    .unwrap();
    let two = analyze_ha(
        &p,
        &HaConfig {
            threads: 2,
            ..cfg.clone()
        },
    )
    .unwrap();
    let three = analyze_ha(&p, &HaConfig { threads: 3, ..cfg }).unwrap();
    assert_eq!(one.points, two.points);
    assert_eq!(one.points, three.points);
}

#[test]
fn bad_config_is_rejected() {
    let p = preset("macro-testbed").unwrap();
    let bad = HaConfig {
        shift_fractions: vec![0.0],
        ..coarse()
    };
    assert!(analyze_ha(&p, &bad).is_err());
}

/// The default grid; `cargo test -p analysis --release -- --ignored --nocapture` prints it.
#[test]
#[ignore = "default grid, a few seconds in release"]
fn default_grid_report() {
    let p = preset("macro-testbed").unwrap();
    let start = std::time::Instant::now();
    let r = analyze_ha(&p, &HaConfig::default()).unwrap();
    println!(
        "{}\n({:.2?} for {} points)",
        r.summary(),
        start.elapsed(),
        r.points.len()
    );
}

#[test]
fn progress_version_matches_and_counts_every_point() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let p = preset("macro-testbed").unwrap();
    let mut cfg = coarse();
    cfg.tau_p_s.truncate(2);
    let runs: Vec<_> = [1, 2]
        .into_iter()
        .map(|threads| {
            let (calls, last) = (AtomicUsize::new(0), AtomicUsize::new(0));
            let mut r = analysis::analyze_ha_with_progress(
                &p,
                &HaConfig {
                    threads,
                    ..cfg.clone()
                },
                &|done, total| {
                    calls.fetch_add(1, Ordering::Relaxed);
                    last.fetch_max(done, Ordering::Relaxed);
                    assert_eq!(total, 2 * 3 * 3);
                },
            )
            .unwrap();
            assert_eq!(calls.into_inner(), r.points.len());
            assert_eq!(last.into_inner(), r.points.len());
            // Everything but the thread count asked for must agree.
            r.config.threads = cfg.threads;
            r
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], analyze_ha(&p, &cfg).unwrap());
}

#[test]
fn closed_set_is_inside_the_region_and_whole_region_at_zero_gain() {
    use analysis::{HaLaw, closed_set};
    let p = preset("macro-testbed").unwrap();
    let r = analyze_ha(&p, &coarse()).unwrap();
    let law = HaLaw::SECTION_3_3_4;
    let c = closed_set(&r, &law).unwrap();
    assert_eq!(c.members.len(), r.points.len());
    assert!(c.count <= r.region_count);
    assert!(
        r.points
            .iter()
            .zip(&c.members)
            .all(|(p, m)| !m || p.in_region())
    );
    let still = HaLaw {
        gamma_p: 0.0,
        gamma_s: 0.0,
        gamma_d_over_fd: 0.0,
        ..law
    };
    let c0 = closed_set(&r, &still).unwrap();
    assert_eq!(c0.count, r.region_count);
    assert_eq!(c0.passes, 1);
    let bad = HaLaw {
        gamma_p: -1.0,
        ..law
    };
    assert!(closed_set(&r, &bad).is_err());
}
