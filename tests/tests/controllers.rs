//! Issue 4 acceptance through full co-simulations (real processes) and `piezogait sweep`.

use piezogait_tests::{piezogait_cmd, run_ok, scratch};

/// First iteration of each leg whose error (`error_1` of iterations.csv: the macro testbed's
/// output is normalised) is below `tol`.
fn first_below(dir: &std::path::Path, legs: usize, tol: f64) -> Vec<Option<u64>> {
    let text = std::fs::read_to_string(dir.join("iterations.csv")).unwrap();
    let mut out = vec![None; legs];
    let col = |name| piezogait_tests::csv_column(&text, name);
    let rows = col("leg")
        .into_iter()
        .zip(col("iteration"))
        .zip(col("error_1"));
    for ((leg, it), err) in rows {
        let (leg, it, err): (usize, u64, f64) = (
            leg.parse().unwrap(),
            it.parse().unwrap(),
            err.parse().unwrap(),
        );
        if err < tol && out[leg].is_none() {
            out[leg] = Some(it);
        }
    }
    out
}

#[test]
fn ha_converges_within_10_iterations_nominally_and_at_every_corner() {
    let d = scratch("ha-nominal");
    let s = run_ok("ha-macro", &d, &["--set", "plant.uncertainty=none"]);
    let k = first_below(&d, 1, 0.01)[0].expect("nominal HA never reached 0.01");
    assert!(k <= 10, "nominal: first below 0.01 at iteration {k}");
    assert_eq!(s["legs"][0]["controller"], "ha");
    // One leg per corner of the bounded family (±stiffness, ±gain, ±damping of (3.33)).
    let d = scratch("ha-corners");
    run_ok(
        "ha-macro",
        &d,
        &[
            "--set",
            "plant.uncertainty=corners",
            "--set",
            "plant.legs=8",
        ],
    );
    for (leg, k) in first_below(&d, 8, 0.01).into_iter().enumerate() {
        let k = k.unwrap_or_else(|| panic!("corner {leg}: HA never reached 0.01"));
        assert!(k <= 10, "corner {leg}: first below 0.01 at iteration {k}");
    }
    // The literal corners: ±5 % stiffness, ±5 % gain, ±20 % damping of (3.31).
    let d = scratch("ha-parametric");
    run_ok(
        "ha-macro",
        &d,
        &[
            "--set",
            "plant.uncertainty=parametric-corners",
            "--set",
            "plant.legs=8",
        ],
    );
    for (leg, k) in first_below(&d, 8, 0.01).into_iter().enumerate() {
        let k = k.unwrap_or_else(|| panic!("parametric corner {leg}: HA never reached 0.01"));
        assert!(
            k <= 10,
            "parametric corner {leg}: first below 0.01 at iteration {k}"
        );
    }
}

fn sweep(variant: &str) -> serde_json::Value {
    let d = scratch(&format!("sweep-{variant}"));
    let o = piezogait_cmd(&[
        "sweep",
        "saa-mems",
        "--seeds",
        "100",
        "--in-process",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "plant.iterations=300",
        "--set",
        &format!("controller.saa.variant={variant}"),
        // Measure every motion, and end (Step 9) by replaying τ̂ unperturbed.
        "--set",
        "controller.saa.sensing_off.hold_iterations=0",
        "--set",
        "controller.saa.max_iterations=299",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.join("sweep.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn saa_ends_within_001_rad_in_95_percent_of_100_noisy_runs_plain_and_secant() {
    let plain = sweep("plain");
    let secant = sweep("secant");
    for (name, s) in [("plain", &plain), ("secant", &secant)] {
        let g = &s["aggregate"];
        let end = g["fraction_end_within"].as_f64().unwrap();
        println!(
            "{name}: end within {end}, first within median {} p90 {}",
            g["first_within_median"], g["first_within_p90"]
        );
        assert!(end >= 0.95, "{name}: only {end} end within 0.01 rad");
    }
    let median = secant["aggregate"]["first_within_median"].as_f64().unwrap();
    assert!(median < 10.0, "secant median motions to 0.01 rad: {median}");
    let plain_median = plain["aggregate"]["first_within_median"].as_f64().unwrap();
    assert!(
        median < plain_median,
        "the improved variant must need fewer motions"
    );
    // Issue 17: first_within is judged on the estimate τ̂ (an independent computation of
    // plain SPSA gives median 65), not on the applied probe τ̂ + c_k·σ, which lands within
    // tolerance by chance about twice as early.
    assert_eq!(plain["first_within_on"], "estimate");
    assert!(
        (52.0..=78.0).contains(&plain_median),
        "plain SPSA: median iterations to an estimate within 0.01 rad {plain_median}, want 65 ± 20 %"
    );
    let applied = plain["aggregate"]["first_within_applied_median"]
        .as_f64()
        .unwrap();
    assert!(
        applied < 0.75 * plain_median,
        "the applied probe ({applied}) reaches tolerance before the estimate ({plain_median})"
    );
}

#[test]
fn lqg_and_pwm_report_their_gains_and_meet_4_percent() {
    for (scenario, dc_gain) in [
        ("lqg-macro", 32300.0 / 38590.0),
        ("pwm-macro", 32300.0 / 38590.0),
    ] {
        let d = scratch(scenario);
        let s = run_ok(scenario, &d, &[]);
        let leg = &s["legs"][0];
        assert_eq!(leg["lqr_gain"].as_array().unwrap().len(), 2, "{scenario}");
        assert!(leg["kalman_gain"].as_array().is_some(), "{scenario}");
        let e = leg["final_error"].as_f64().unwrap();
        assert!(e <= 0.04 * dc_gain, "{scenario}: final error {e}");
    }
}

#[test]
fn every_shipped_scenario_runs_losslessly() {
    let o = piezogait_cmd(&["scenarios"]);
    let names: Vec<String> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().to_owned())
        .collect();
    assert!(names.len() >= 9, "{names:?}");
    for n in &names {
        let d = scratch(&format!("shipped-{n}"));
        let s = run_ok(n, &d, &["--set", "plant.iterations=3"]);
        assert_eq!(s["lost_messages"], 0, "{n}");
        assert_eq!(s["monitor_counts_match"], true, "{n}");
    }
}
