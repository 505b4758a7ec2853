//! Seeds: identical draws and noise for a seed, independent streams across legs and joints.

use crate::joint::{Deviations, TruePlant, UncertaintySpec, preset, simulate_on_off};
use crate::noise::{NoiseSpec, SensorNoise};
use crate::seed::{PLANT_DRAW_STREAM, stream_rng, stream_seed};

use super::{SAA_INSTANTS, T_F};

fn draw(seed: u64, leg: u32, joint: u32) -> TruePlant {
    let mut rng = stream_rng(seed, PLANT_DRAW_STREAM, leg, joint);
    TruePlant::from_spec(
        &preset("mems-leg").unwrap(),
        &UncertaintySpec::Draw,
        &mut rng,
    )
    .unwrap()
}

fn bits(d: Deviations) -> [u64; 5] {
    [d.stiffness, d.damping, d.gain, d.hardening, d.hysteresis].map(f64::to_bits)
}

fn noise(seed: u64, leg: u32, joint: u32, n: usize) -> Vec<f64> {
    let mut s = SensorNoise::new(seed, leg, joint, NoiseSpec::Sigma(1e-3));
    (0..n).map(|_| s.sample()).collect()
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn same_seed_same_plant_and_noise_bit_for_bit() {
    let (p, q) = (draw(2024, 3, 1), draw(2024, 3, 1));
    assert_eq!(bits(p.deviations()), bits(q.deviations()));
    let y = |pl: &TruePlant| simulate_on_off(pl, false, &SAA_INSTANTS, &[T_F])[0].to_bits();
    assert_eq!(y(&p), y(&q));
    let (a, b) = (noise(2024, 3, 1, 1000), noise(2024, 3, 1, 1000));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn streams_are_pinned() {
    // Regression guard for the documented stability of seeds: these must never change.
    let seed = stream_seed(1, "sensor-noise", 0, 0);
    let got = (
        u64::from_le_bytes(seed[..8].try_into().unwrap()),
        noise(1, 0, 0, 1)[0].to_bits(),
        bits(draw(1, 0, 0).deviations())[0],
    );
    assert_eq!(
        got,
        (PINNED_SEED_WORD, PINNED_FIRST_NOISE, PINNED_FIRST_STIFFNESS),
        "{got:#x?}"
    );
}

const PINNED_SEED_WORD: u64 = 0x2db5_2f70_d2d6_7fc2;
// Box–Muller uses ln and sin_cos: pinned for this platform's libm (x86_64 glibc).
const PINNED_FIRST_NOISE: u64 = 0xbf48_4e1b_94a0_2c3b;
const PINNED_FIRST_STIFFNESS: u64 = 0x3f83_03ac_dd2f_6350;

#[test]
fn legs_joints_and_streams_are_independent() {
    let base = noise(7, 0, 0, 10_000);
    let others = [
        noise(7, 1, 0, 10_000),
        noise(7, 0, 1, 10_000),
        noise(8, 0, 0, 10_000),
    ];
    for o in &others {
        assert_ne!(o[0].to_bits(), base[0].to_bits());
        // 10k independent pairs: |r| has standard deviation 0.01.
        assert!(correlation(&base, o).abs() < 0.05);
    }
    let draws: Vec<[u64; 5]> = [(0, 0), (1, 0), (0, 1), (5, 2)]
        .iter()
        .map(|&(l, j)| bits(draw(7, l, j).deviations()))
        .collect();
    for i in 0..draws.len() {
        for j in 0..i {
            assert_ne!(draws[i], draws[j]);
        }
    }
    // The noise stream of a joint is not its plant-draw stream.
    let mut rng = stream_rng(7, PLANT_DRAW_STREAM, 0, 0);
    let mut noise_rng = stream_rng(7, "sensor-noise", 0, 0);
    use rand::Rng;
    assert_ne!(rng.next_u64(), noise_rng.next_u64());
}

#[test]
fn draws_fill_the_allowed_box() {
    let l = crate::joint::limits(&preset("mems-leg").unwrap()).unwrap();
    let ds: Vec<Deviations> = (0..2000).map(|s| draw(s, 0, 0).deviations()).collect();
    let max = |f: fn(&Deviations) -> f64| ds.iter().map(|d| f(d).abs()).fold(0.0, f64::max);
    assert!(max(|d| d.stiffness) <= l.stiffness && max(|d| d.stiffness) > 0.99 * l.stiffness);
    assert!(max(|d| d.damping) <= l.damping && max(|d| d.damping) > 0.99 * l.damping);
    assert!(max(|d| d.gain) <= l.gain && max(|d| d.gain) > 0.99 * l.gain);
    assert!(max(|d| d.hardening) <= 1.0 && max(|d| d.hysteresis) > 0.99);
    let mean = ds.iter().map(|d| d.stiffness).sum::<f64>() / ds.len() as f64;
    assert!(mean.abs() < 0.05 * l.stiffness);
}
