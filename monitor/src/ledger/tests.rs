//! The ledger against the dissertation's numbers (Tables 5.1/5.2, (2.1a), (2.4), (2.31)) and
//! its own invariants.

use super::*;
use crate::config::SensingKind;

const C: f64 = 1e-9;
const V: f64 = 20.0;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Asserts that `actual` is within the relative tolerance `tol` of `expected`.
#[track_caller]
fn assert_rel(actual: f64, expected: f64, tol: f64) {
    assert!(rel(actual, expected) < tol, "{actual} vs {expected}");
}

/// `switches` evenly spaced level changes per iteration at `rate` iterations/s for `secs`.
fn drive_switches(switches: u32, rate: f64, secs: f64) -> PowerReport {
    let mut l = Ledger::new(PowerConfig::default(), 1, 1);
    let (period, n_iter) = (1.0 / rate, (secs * rate).round() as u64);
    let mut on = false;
    for k in 0..n_iter {
        for s in 0..switches {
            on = !on;
            l.on_edge(
                0,
                0,
                k as f64 * period + (s as f64 + 0.5) * period / switches as f64,
                on,
            );
        }
        l.on_iteration_end(0, k + 1, (k + 1) as f64 * period);
    }
    l.finish(secs)
}

#[test]
fn table_5_1_pwm_500_switches() {
    let r = drive_switches(500, 5.0, 4.0);
    let f_d = 500.0 * 5.0;
    assert!(rel(r.components_uw.actuator, 0.5 * C * V * V * f_d * 1e6) < 1e-9);
    assert!(rel(r.components_uw.driving, 0.15e-6 * f_d * 1e6) < 1e-9);
    assert_rel(r.components_uw.actuator, 500.0, 1e-9);
    assert_rel(r.components_uw.driving, 375.0, 1e-9);
    assert_eq!(r.counts.edges, 500 * 20);
    assert_eq!(r.components_uw.sensing, 0.0);
}

#[test]
fn table_5_1_ha_15_switches() {
    let r = drive_switches(15, 5.0, 4.0);
    assert_rel(r.components_uw.actuator, 15.0, 1e-9);
    assert_rel(r.components_uw.driving, 11.25, 1e-9);
}

#[test]
fn eq2_1b_doubles_actuator_and_repeats_are_free() {
    let cfg = PowerConfig {
        actuator_model: models::power::actuator::ActuatorSwitchingModel::Eq2_1b,
        ..Default::default()
    };
    let mut l = Ledger::new(cfg, 1, 1);
    l.on_edge(0, 0, 0.1, true);
    l.on_edge(0, 0, 0.2, true); // not a switch
    l.on_edge(0, 0, 0.3, false);
    let r = l.finish(1.0);
    assert!(rel(r.energy_uj.actuator, 2.0 * C * V * V * 1e6) < 1e-12);
    assert_eq!((r.counts.edges, r.counts.ignored_edges), (2, 1));
}

#[test]
fn sensing_through_ledger_matches_chapter5() {
    for (ts, uw) in [(1e-3, 2400.0), (2e-3, 1600.0), (6.7e-3, 1100.0)] {
        let mut l = Ledger::new(PowerConfig::default(), 1, 1);
        let n = 1000;
        (0..n).for_each(|k| l.on_sample(0, 0, k as f64 * ts, ts));
        let r = l.finish(n as f64 * ts);
        let expected = (15.0 * 47.6e-6 + 1.6e-6 / ts + 1.06e-4) * 1e6;
        assert!(rel(r.components_uw.sensing, expected) < 1e-9);
        assert!(
            rel(r.components_uw.sensing, uw) < 0.05,
            "Ts {ts}: {}",
            r.components_uw.sensing
        );
    }
    let cfg = PowerConfig {
        sensing: SensingKind::StateOfTheArt,
        ..Default::default()
    };
    let mut l = Ledger::new(cfg, 1, 1);
    (0..1000).for_each(|k| l.on_sample(0, 0, k as f64 * 1e-3, 1e-3));
    assert!(
        rel(
            l.finish(1.0).components_uw.sensing,
            1.6 * 1000f64.powf(0.65)
        ) < 1e-9
    );
}

#[test]
fn analog_dc_hold_gives_400_uw_driving() {
    let mut l = Ledger::new(PowerConfig::default(), 1, 2);
    l.on_analog(0, 0, 2.0, V);
    let r = l.finish(12.0);
    // (2.4) 2·20 V·10 µA for 10 s of 12; (2.1a) C·V²/(2·1 s) for 10 s.
    assert!(rel(r.energy_uj.driving, 2.0 * 20.0 * 10e-6 * 10.0 * 1e6) < 1e-12);
    assert!(rel(r.energy_uj.actuator, C * V * V / 2.0 * 10.0 * 1e6) < 1e-12);
    let mut l = Ledger::new(PowerConfig::default(), 1, 2);
    l.on_analog(0, 0, 0.0, V);
    let r = l.finish(10.0);
    assert_rel(r.components_uw.driving, 400.0, 1e-9);
    assert_rel(r.components_uw.actuator, 0.2, 1e-9);
}

#[test]
fn analog_eq2_1a_integrates_the_history() {
    let mut l = Ledger::new(PowerConfig::default(), 1, 1);
    l.on_analog(0, 0, 0.0, 10.0);
    l.on_analog(0, 0, 0.5, 20.0);
    l.on_analog(0, 0, 0.75, 0.0);
    let e = l.finish(1.0).energy_uj.actuator;
    let integral = 100.0 * 0.5 + 400.0 * 0.25;
    assert!(rel(e, C / 2.0 * integral * 1e6) < 1e-12);
}

#[test]
fn analog_step_charge_square_wave_equals_switching() {
    let cfg = PowerConfig {
        analog_actuator_model: AnalogActuatorModel::StepCharge,
        ..Default::default()
    };
    let (mut a, mut s) = (Ledger::new(cfg, 1, 1), Ledger::new(cfg, 1, 1));
    for k in 0..10 {
        let on = k % 2 == 0;
        a.on_analog(0, 0, k as f64 * 0.01, if on { V } else { 0.0 });
        s.on_edge(0, 0, k as f64 * 0.01, on);
    }
    let (ra, rs) = (a.finish(1.0), s.finish(1.0));
    assert!(rel(ra.energy_uj.actuator, rs.energy_uj.actuator) < 1e-12);
}

#[test]
fn totals_are_sums_and_iterations_monotone() {
    let mut l = Ledger::new(PowerConfig::default(), 3, 2);
    // The power.csv rows at every iteration end, as the monitor writes them.
    let mut ends: Vec<Vec<PowerRow>> = Vec::new();
    for k in 0..200u64 {
        let t = k as f64 * 1e-3;
        let leg = (k % 3) as usize;
        l.on_edge(leg, (k % 2) as usize, t, k % 4 < 2);
        l.on_sample(leg, 1, t, 2e-3);
        if leg == 2 {
            l.on_analog(2, 0, t, (k % 7) as f64);
        }
        if k % 20 == 19 {
            (0..3).for_each(|g| l.on_iteration_end(g, k / 20 + 1, t));
            ends.push(l.snapshot(t));
        }
    }
    let r = l.finish(0.25);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    for c in [r.energy_uj, r.components_uw]
        .iter()
        .chain(r.legs.iter().flat_map(|g| [&g.energy_uj, &g.components_uw]))
    {
        assert!(close(c.total, c.actuator + c.driving + c.sensing));
    }
    let sum = |f: fn(&Components) -> f64| r.legs.iter().map(|g| f(&g.energy_uj)).sum::<f64>();
    assert!(close(r.energy_uj.total, sum(|c| c.total)));
    assert!(close(r.energy_uj.actuator, sum(|c| c.actuator)));
    assert!(close(r.energy_uj.driving, sum(|c| c.driving)));
    assert!(close(r.energy_uj.sensing, sum(|c| c.sensing)));
    assert_eq!(ends.len(), 10);
    for w in ends.windows(2) {
        for (a, b) in w[0].iter().zip(&w[1]) {
            assert_eq!((a.leg, a.component), (b.leg, b.component));
            assert!(b.energy_j >= a.energy_j, "{a:?} → {b:?}");
        }
    }
    for row in ends.last().unwrap() {
        let g = &r.legs[row.leg];
        assert!(row.component != Component::Total || row.energy_j * 1e6 <= g.energy_uj.total);
    }
    assert!(r.legs[2].energy_uj.driving > r.legs[1].energy_uj.driving); // the amplifier
    let snap = l.snapshot(0.25);
    assert_eq!(snap.len(), 12);
    let leg2_total = snap
        .iter()
        .find(|p| p.leg == 2 && p.component == Component::Total)
        .unwrap();
    assert!(close(leg2_total.energy_j * 1e6, r.legs[2].energy_uj.total));
}

#[test]
fn invalid_events_are_rejected_not_charged() {
    let mut l = Ledger::new(PowerConfig::default(), 1, 1);
    l.on_edge(1, 0, 0.0, true);
    l.on_edge(0, 1, 0.0, true);
    l.on_sample(0, 0, f64::NAN, 1e-3);
    l.on_sample(0, 0, 0.0, 0.0);
    l.on_analog(0, 0, 1.0, 5.0);
    l.on_analog(0, 0, 0.5, 5.0); // earlier than the previous update
    l.on_analog(0, 0, 2.0, f64::INFINITY);
    l.on_iteration_end(0, 1, 1.0);
    l.on_iteration_end(0, 2, 0.5);
    let r = l.finish(1.0);
    assert_eq!(r.counts.rejected_events, 7);
    assert_eq!(
        (r.counts.edges, r.counts.samples, r.counts.analog_updates),
        (0, 0, 1)
    );
    assert_eq!(r.energy_uj.sensing, 0.0);
}

#[test]
fn report_json_field_names() {
    let mut l = Ledger::new(PowerConfig::default(), 1, 1);
    l.on_edge(0, 0, 0.1, true);
    l.on_iteration_end(0, 1, 0.2);
    let v = serde_json::to_value(l.finish(0.2)).unwrap();
    for k in ["actuator", "driving", "sensing", "total"] {
        assert!(v["components_uw"][k].is_f64() && v["energy_uj"][k].is_f64());
        assert!(v["legs"][0]["components_uw"][k].is_f64());
    }
    for k in [
        "budget_uw",
        "battery_j",
        "average_power_uw",
        "margin_uw",
        "projected_runtime_s",
    ] {
        assert!(v["battery"][k].is_f64(), "{k}");
    }
    assert_eq!(v["battery"]["within_budget"], true);
    assert_eq!(v["counts"]["edges"], 1);
    assert!(v["counts"]["samples"].is_u64() && v["counts"]["analog_updates"].is_u64());
    assert!(v["sim_time_s"].is_f64() && v["legs"][0]["leg"] == 0);
}
