//! Issue 7's co-simulation-backed analyses: `analyze rate` and `analyze energy` run real
//! co-simulations and must agree with the analysis crate's in-process driver and with the
//! power models.

use piezogait_tests::{piezogait_cmd, scratch};

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn ok(args: &[&str]) {
    let o = piezogait_cmd(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// HA on the nominal macro-testbed: the co-simulation measures exactly what the in-process
/// driver measures, converges within 0.01 by iteration 5 (§3.3.4), and the consistent
/// reading of (4.8)–(4.20) bounds it in every iteration.
#[test]
fn ha_rate_co_simulation_matches_the_driver_and_stays_under_the_bound() {
    let d = scratch("rate-ha");
    ok(&[
        "analyze",
        "rate",
        "--controller",
        "ha",
        "--iterations",
        "12",
        "--out",
        d.to_str().unwrap(),
    ]);
    let r = json(&d.join("rate.json"));
    assert_eq!(r["bound_holds"], true, "{r}");
    assert_eq!(r["first_at_or_below_0_01"]["measured_cosim"], 5);
    for p in r["points"].as_array().unwrap() {
        let (a, b) = (
            p["measured_cosim"].as_f64().unwrap(),
            p["measured_in_process"].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-6), "{p}");
        assert!(a <= p["predicted"].as_f64().unwrap(), "{p}");
    }
    assert!(d.join("rate.png").exists() && d.join("rate.svg").exists());
}

/// SAA: the mean over 40 seeded co-simulations equals the driver's mean over the same seeds;
/// `bound_holds` reports honestly whether the estimate (4.22)–(4.27) stayed above it.
#[test]
fn saa_rate_mean_over_40_runs_matches_the_driver() {
    let d = scratch("rate-saa");
    ok(&[
        "analyze",
        "rate",
        "--controller",
        "saa",
        "--runs",
        "40",
        "--iterations",
        "25",
        "--out",
        d.to_str().unwrap(),
    ]);
    let r = json(&d.join("rate.json"));
    let pts = r["points"].as_array().unwrap();
    let mut holds = true;
    for p in pts {
        let (a, b) = (
            p["measured_cosim"].as_f64().unwrap(),
            p["measured_in_process"].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-9, "{p}");
        holds &= p["predicted"].as_f64().is_none_or(|e| a <= e);
    }
    assert_eq!(r["bound_holds"], holds);
    // The controller itself converges: the mean error falls below 0.01 within 25 motions.
    assert!(
        r["first_at_or_below_0_01"]["measured_cosim"]
            .as_u64()
            .is_some(),
        "{r}"
    );
}

/// Energy of one switch (µJ): ½·C·V² on the actuator plus the drive's E_switch, with the
/// dissertation's 1 nF, 20 V and 0.15 µJ (Tables 5.1/5.2), written out here rather than taken
/// from the monitor's defaults so the test checks them.
const PER_SWITCH_UJ: f64 = (0.5 * 1e-9 * 20.0 * 20.0 + 0.15e-6) * 1e6;

/// Energy planning over SAA switch counts: real runs, the recommendation is their measured
/// minimum, and after sensing turns off each motion costs exactly its switches × (½CV² +
/// E_switch) = toggles × 0.35 µJ (1 nF, 20 V, 0.15 µJ; Tables 5.1/5.2).
#[test]
fn energy_plan_recommends_the_measured_minimum() {
    let d = scratch("energy-saa");
    ok(&[
        "analyze",
        "energy",
        "--controller",
        "saa",
        "--switches",
        "2,3,4",
        "--seeds",
        "2",
        "--iterations",
        "60",
        "--out",
        d.to_str().unwrap(),
    ]);
    let r = json(&d.join("energy.json"));
    let settings = r["settings"].as_array().unwrap();
    assert_eq!(settings.len(), 3);
    let best = settings
        .iter()
        .filter_map(|s| {
            Some((
                s["mean_energy_to_converge_uj"].as_f64()?,
                s["value"].as_f64()?,
            ))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert_eq!(r["recommended"]["value"].as_f64(), Some(best.1), "{r}");
    for s in settings {
        let q = s["value"].as_f64().unwrap() as u64;
        let toggles = q + q % 2; // an odd count ends on, so the motion adds an off at t_f
        let replay = s["energy_per_replay_iteration_uj"].as_f64().unwrap();
        assert!(
            (replay - toggles as f64 * PER_SWITCH_UJ).abs() < 1e-9,
            "Q = {q}: {replay} µJ"
        );
        assert_eq!(s["runs"].as_array().unwrap().len(), 2);
    }
    for f in [
        "energy.png",
        "energy.svg",
        "energy-evolution.png",
        "energy-evolution.svg",
    ] {
        assert!(d.join(f).exists(), "{f}");
    }
    // Bad flags are refused by name, and nothing is written.
    let bad = scratch("energy-bad").join("out");
    let o = piezogait_cmd(&[
        "analyze",
        "energy",
        "--controller",
        "saa",
        "--switches",
        "0",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--switches 0"));
    assert!(!bad.exists());
}
