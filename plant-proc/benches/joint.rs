//! One controller iteration of each preset through `TruePlant::advance`.
//!
//! Targets: `mems-leg` SAA iteration (3 instants, 1 sample at 2 ms) under 2 µs; `macro-testbed`
//! HA iteration (13 instants up to 50 ms, 6 samples every 8.3 ms) under 10 µs.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use models::joint::{Deviations, TruePlant, UncertaintySpec, preset, simulate_on_off};
use rand::SeedableRng;

/// One span of constant input, optionally ending in a sample.
#[derive(Clone, Copy)]
struct Span {
    u: f64,
    dt: f64,
    sample: bool,
}

/// Merges toggle instants and sample times into spans, as the plant engine does.
fn spans(initial_on: bool, instants: &[f64], samples: &[f64]) -> Vec<Span> {
    let mut events: Vec<(f64, bool)> = instants.iter().map(|&t| (t, false)).collect();
    events.extend(samples.iter().map(|&t| (t, true)));
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut t, mut on, mut out) = (0.0, initial_on, Vec::new());
    for (te, sample) in events {
        out.push(Span {
            u: if on { 1.0 } else { 0.0 },
            dt: te - t,
            sample,
        });
        t = te;
        if !sample {
            on = !on;
        }
    }
    out
}

fn ha_instants() -> Vec<f64> {
    let mut v = vec![2e-3];
    let mut on = 10e-3;
    while on < 50e-3 {
        v.extend([on, on + 1e-3]);
        on += 1.0 / 150.0;
    }
    v
}

/// Runs one iteration from rest; returns the sum of samples so nothing is optimised away.
fn iteration(plant: &TruePlant, state: &mut models::joint::JointState, spans: &[Span]) -> f64 {
    state.x.fill(0.0);
    let mut acc = 0.0;
    for s in spans {
        plant.advance(state, s.u, s.dt);
        if s.sample {
            acc += plant.output(state);
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let mems = TruePlant::nominal(&preset("mems-leg").unwrap());
    let mems_spans = spans(false, &[0.5e-3, 0.89e-3, 1.27e-3], &[2e-3]);
    let mut state = mems.rest_state();
    c.bench_function("mems-leg SAA iteration (exact)", |b| {
        b.iter(|| iteration(&mems, &mut state, black_box(&mems_spans)))
    });

    let mac = TruePlant::nominal(&preset("macro-testbed").unwrap());
    let ha_samples: Vec<f64> = (1..=6).map(|n| n as f64 * 8.3e-3).collect();
    let ha_spans = spans(true, &ha_instants(), &ha_samples);
    let mut state = mac.rest_state();
    c.bench_function("macro-testbed HA iteration (exact)", |b| {
        b.iter(|| iteration(&mac, &mut state, black_box(&ha_spans)))
    });

    // The convenience wrapper, which allocates its output and sorts samples.
    c.bench_function("mems-leg SAA via simulate_on_off", |b| {
        b.iter(|| {
            simulate_on_off(
                &mems,
                false,
                black_box(&[0.5e-3, 0.89e-3, 1.27e-3]),
                &[2e-3],
            )
        })
    });

    // Nonlinear members take the adaptive solver; no target, shown for scale.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let d = Deviations {
        hardening: 0.7,
        hysteresis: -0.5,
        ..Deviations::ZERO
    };
    let spec = UncertaintySpec::Explicit(d);
    let mems_nl = TruePlant::from_spec(&preset("mems-leg").unwrap(), &spec, &mut rng).unwrap();
    let mut state = mems_nl.rest_state();
    c.bench_function("mems-leg SAA iteration (nonlinear, adaptive)", |b| {
        b.iter(|| iteration(&mems_nl, &mut state, black_box(&mems_spans)))
    });
    let mac_nl = TruePlant::from_spec(&preset("macro-testbed").unwrap(), &spec, &mut rng).unwrap();
    let mut state = mac_nl.rest_state();
    c.bench_function("macro-testbed HA iteration (nonlinear, adaptive)", |b| {
        b.iter(|| iteration(&mac_nl, &mut state, black_box(&ha_spans)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
