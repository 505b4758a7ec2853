//! Acceptance tests of the joint library (unit tests, so they build without the binaries).

mod bad_inputs;
mod bounds;
mod closed_form;
mod determinism;
mod integrators;
mod models;

use super::{TruePlant, preset};

/// The SAA schedule reported in §3.4.3: off [0, 0.5 ms), on [0.5, 0.89), off [0.89, 1.27), on.
pub(super) const SAA_INSTANTS: [f64; 3] = [0.5e-3, 0.89e-3, 1.27e-3];
/// Final measurement time t_f of the SAA motion (s).
pub(super) const T_F: f64 = 2e-3;

/// The HA schedule of §3.3 on the macro testbed: on for τp = 2 ms, off until τs = 10 ms, then
/// 150 Hz on-off with duty τd = 1 ms until 50 ms (input starts on).
pub(super) fn ha_instants() -> Vec<f64> {
    let mut v = vec![2e-3];
    let mut on = 10e-3;
    while on < 50e-3 {
        v.push(on);
        v.push(on + 1e-3);
        on += 1.0 / 150.0;
    }
    v
}

/// HA sample times, every 8.3 ms (§3.3.3).
pub(super) fn ha_samples() -> Vec<f64> {
    (1..=6).map(|n| n as f64 * 8.3e-3).collect()
}

pub(super) fn nominal(name: &str) -> TruePlant {
    TruePlant::nominal(&preset(name).expect("built-in preset"))
}

/// Walks an on-off schedule with a chosen advance function (exact or adaptive).
pub(super) fn walk(
    plant: &TruePlant,
    initial_on: bool,
    instants: &[f64],
    samples: &[f64],
    advance: impl Fn(&TruePlant, &mut super::JointState, f64, f64),
) -> Vec<f64> {
    let mut events: Vec<(f64, bool)> = instants.iter().map(|&t| (t, true)).collect();
    events.extend(samples.iter().map(|&t| (t, false)));
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    let mut state = plant.rest_state();
    let (mut t, mut on, mut out) = (0.0, initial_on, Vec::new());
    for (te, toggle) in events {
        advance(plant, &mut state, if on { 1.0 } else { 0.0 }, te - t);
        t = te;
        if toggle {
            on = !on;
        } else {
            out.push(plant.output(&state));
        }
    }
    out
}
