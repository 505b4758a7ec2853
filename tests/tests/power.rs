//! Issue 5 acceptance: the monitor's ledger equals an independent recomputation from the
//! truth the plant published (edges.csv, samples.csv), with the Chapter 2 models written out
//! here from the dissertation's numbers.

use piezogait_tests::{run_ok, scratch};

/// ½·C·V² per switch with C = 1 nF, V = 20 V (Tables 5.1/5.2), in J.
const ACTUATOR_J: f64 = 0.5 * 1e-9 * 20.0 * 20.0;
/// E_switch of §2.2.2, J.
const DRIVE_J: f64 = 0.15e-6;

/// (2.31) with Table 2.1 (p1 = 15 V, p2 = 1.6e-6 W/Hz, p3 = 1.06e-4 W) and I_q = 47.6 µA.
fn sensing_power_w(ts: f64) -> f64 {
    15.0 * 47.6e-6 + 1.6e-6 / ts + 1.06e-4
}

fn column(text: &str, name: &str) -> Vec<f64> {
    (piezogait_tests::csv_column(text, name).iter())
        .map(|v| v.parse().unwrap())
        .collect()
}

fn check(scenario: &str) {
    let d = scratch(&format!("power-{scenario}"));
    let s = run_ok(scenario, &d, &[]);
    let edges = std::fs::read_to_string(d.join("edges.csv")).unwrap();
    let samples = std::fs::read_to_string(d.join("samples.csv")).unwrap();
    let n_edges = column(&edges, "time_s").len() as f64;
    let sensing_j: f64 = column(&samples, "period_s")
        .iter()
        .map(|&ts| sensing_power_w(ts) * ts)
        .sum();
    let e = |c: &str| s["power"]["components"][c]["energy_uJ"].as_f64().unwrap();
    let close = |got: f64, want_j: f64, what: &str| {
        let want = want_j * 1e6;
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{scenario} {what}: ledger {got} µJ, recomputed {want} µJ"
        );
    };
    close(e("actuator"), n_edges * ACTUATOR_J, "actuator");
    close(e("driving"), n_edges * DRIVE_J, "driving");
    close(e("sensing"), sensing_j, "sensing");
    let total = s["power"]["energy_uJ"].as_f64().unwrap();
    let parts: f64 = ["actuator", "driving", "sensing"]
        .iter()
        .map(|k| e(k))
        .sum();
    assert!(
        (total - parts).abs() < 1e-9 * total,
        "{scenario}: total is the sum"
    );
    let sim = s["sim_time_s"].as_f64().unwrap();
    let avg = s["power"]["total_uW"].as_f64().unwrap();
    assert!(
        (avg - total / sim).abs() < 1e-6 * avg,
        "{scenario}: average power = energy / time"
    );
}

#[test]
fn ledger_matches_a_recomputation_from_the_published_truth() {
    check("ha-macro");
    check("pwm-macro");
    check("saa-mems");
}

fn compare(case: &str) -> Vec<serde_json::Value> {
    let d = scratch(&format!("compare-{case}"));
    let o = piezogait_tests::piezogait_cmd(&["compare", case, "--out", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for ext in ["md", "csv", "svg", "png"] {
        assert!(
            d.join(format!("compare-{case}.{ext}")).exists(),
            "{ext} missing"
        );
    }
    let text = std::fs::read_to_string(d.join(format!("compare-{case}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// §5.2/§5.3: on-off control needs less total power than LQG and PWM, for both systems.
#[test]
fn compare_shows_the_dissertations_ordering() {
    for (case, onoff) in [("macro-testbed", "ha"), ("mems-leg", "saa")] {
        let rows = compare(case);
        let total = |c: &str| {
            rows.iter()
                .find(|r| r["controller"] == c)
                .and_then(|r| r["total_uw"].as_f64())
                .unwrap_or_else(|| panic!("{case}: no {c} row"))
        };
        assert!(total(onoff) < total("lqg"), "{case}: {onoff} vs lqg");
        assert!(total(onoff) < total("pwm"), "{case}: {onoff} vs pwm");
    }
}

/// Analog drive: (2.4) amplifier power 2·V_s·I_q from the first analog update to the end
/// (±20 V, 10 µA: §2.1.2's 400 µW) and (2.1a) actuator energy C·u²/(2·T_act) per second held,
/// T_act the iteration period — recomputed from analog.csv.
#[test]
fn analog_ledger_matches_a_recomputation_from_the_published_truth() {
    let d = scratch("power-lqg");
    let s = run_ok("lqg-macro", &d, &[]);
    let text = std::fs::read_to_string(d.join("analog.csv")).unwrap();
    let (t, v) = (column(&text, "time_s"), column(&text, "voltage_v"));
    let end = s["sim_time_s"].as_f64().unwrap();
    let t_act = 0.2;
    let mut actuator_j = 0.0;
    for i in 0..t.len() {
        let until = t.get(i + 1).copied().unwrap_or(end);
        actuator_j += 1e-9 * v[i] * v[i] / (2.0 * t_act) * (until - t[i]);
    }
    let driving_j = 2.0 * 20.0 * 10e-6 * (end - t[0]);
    let e = |c: &str| s["power"]["components"][c]["energy_uJ"].as_f64().unwrap();
    let (got_a, got_d) = (e("actuator"), e("driving"));
    assert!(
        (got_d - driving_j * 1e6).abs() <= 1e-6 * got_d,
        "driving {got_d} vs {}",
        driving_j * 1e6
    );
    assert!(
        (got_a - actuator_j * 1e6).abs() <= 1e-6 * got_a.max(1e-9),
        "actuator {got_a} vs {}",
        actuator_j * 1e6
    );
}
