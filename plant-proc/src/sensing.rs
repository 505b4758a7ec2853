//! Sensing: measurement noise d_v of (3.5) and the named, reproducible random streams of a run.
//!
//! Every random quantity of a run comes from its own ChaCha8 stream, derived from
//! (run seed, stream name, leg, joint) by [`stream_rng`], so adding a consumer or a leg never
//! shifts another stream. Suggested names: `"sensor-noise"` (used by [`SensorNoise`]) and
//! `"plant-draw"` (for [`TruePlant::from_spec`](crate::joint::TruePlant::from_spec)).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

/// Stream name [`SensorNoise`] draws from.
pub const SENSOR_NOISE_STREAM: &str = "sensor-noise";
/// Suggested stream name for plant draws.
pub const PLANT_DRAW_STREAM: &str = "plant-draw";

/// The measurement noise d_v of (3.5): white, zero-mean Gaussian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseSpec {
    /// Noise-free measurements.
    None,
    /// Standard deviation σ in output units (the circuit model (2.32) is mapped to σ elsewhere).
    Sigma(f64),
}

/// Why a [`NoiseSpec`] was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum NoiseError {
    /// σ must be finite and non-negative.
    #[error("noise sigma must be finite and >= 0 (output units), got {0}")]
    InvalidSigma(f64),
}

/// One joint's measurement-noise source: i.i.d. N(0, σ²) draws from its own stream.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorNoise {
    rng: ChaCha8Rng,
    sigma: f64,
    /// Second Box–Muller deviate, kept for the next draw.
    spare: Option<f64>,
}

impl SensorNoise {
    /// The noise of `(leg, joint)` in the run `run_seed`, from stream [`SENSOR_NOISE_STREAM`].
    ///
    /// # Panics
    /// If σ is negative or not finite; use [`Self::try_new`] to get an error instead.
    pub fn new(run_seed: u64, leg: u32, joint: u32, spec: NoiseSpec) -> Self {
        Self::try_new(run_seed, leg, joint, spec).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`Self::new`], returning an error for an invalid σ.
    pub fn try_new(
        run_seed: u64,
        leg: u32,
        joint: u32,
        spec: NoiseSpec,
    ) -> Result<Self, NoiseError> {
        let sigma = match spec {
            NoiseSpec::None => 0.0,
            NoiseSpec::Sigma(s) if s.is_finite() && s >= 0.0 => s,
            NoiseSpec::Sigma(s) => return Err(NoiseError::InvalidSigma(s)),
        };
        Ok(Self {
            rng: stream_rng(run_seed, SENSOR_NOISE_STREAM, leg, joint),
            sigma,
            spare: None,
        })
    }

    /// The standard deviation σ (output units).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// One N(0, σ²) draw; exactly 0 (and no randomness consumed) for [`NoiseSpec::None`].
    pub fn sample(&mut self) -> f64 {
        if self.sigma == 0.0 {
            return 0.0;
        }
        let z = match self.spare.take() {
            Some(z) => z,
            None => {
                let (z0, z1) = box_muller(&mut self.rng);
                self.spare = Some(z1);
                z0
            }
        };
        self.sigma * z
    }
}

/// Two independent standard normals by the Box–Muller transform. Written here rather than taken
/// from `rand_distr` so a seed's noise depends only on the ChaCha8 stream, not on a crate
/// version's sampling algorithm.
fn box_muller(rng: &mut ChaCha8Rng) -> (f64, f64) {
    // u1 in (0, 1] keeps ln finite; u2 in [0, 1).
    let u1 = 1.0 - unit(rng.next_u64());
    let u2 = unit(rng.next_u64());
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The ChaCha8 generator of stream `stream` for `(leg, joint)` in run `run_seed`.
///
/// The 256-bit seed is [`stream_seed`]: a stable hash written here (FNV-1a of the name, then
/// SplitMix64 mixing of every field), not `std`'s `DefaultHasher`, whose output may change
/// between Rust versions. Distinct inputs give unrelated streams.
pub fn stream_rng(run_seed: u64, stream: &str, leg: u32, joint: u32) -> ChaCha8Rng {
    ChaCha8Rng::from_seed(stream_seed(run_seed, stream, leg, joint))
}

/// The 32-byte seed behind [`stream_rng`]; stable across platforms and versions.
pub fn stream_seed(run_seed: u64, stream: &str, leg: u32, joint: u32) -> [u8; 32] {
    let mut h = splitmix64(run_seed ^ fnv1a(stream.as_bytes()));
    h = splitmix64(h ^ u64::from(leg));
    h = splitmix64(h ^ (u64::from(joint) << 32 | 0x5eed));
    let mut seed = [0u8; 32];
    for chunk in seed.chunks_exact_mut(8) {
        h = splitmix64(h);
        chunk.copy_from_slice(&h.to_le_bytes());
    }
    seed
}

/// 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// SplitMix64's output function (Steele, Lea & Flood 2014) applied to `x + golden gamma`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_is_pinned() {
        // Guards the stability promise: these values must never change.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn none_is_zero_and_sigma_scales() {
        let mut n = SensorNoise::new(1, 0, 0, NoiseSpec::None);
        assert!((0..10).all(|_| n.sample() == 0.0));
        let mut a = SensorNoise::new(1, 0, 0, NoiseSpec::Sigma(1.0));
        let mut b = SensorNoise::new(1, 0, 0, NoiseSpec::Sigma(2.0));
        for _ in 0..5 {
            assert_eq!(2.0 * a.sample(), b.sample());
        }
    }

    #[test]
    fn invalid_sigma_is_an_error() {
        for s in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(SensorNoise::try_new(1, 0, 0, NoiseSpec::Sigma(s)).is_err());
        }
    }

    #[test]
    fn moments_are_standard_normal() {
        let mut n = SensorNoise::new(42, 3, 1, NoiseSpec::Sigma(1.0));
        let xs: Vec<f64> = (0..100_000).map(|_| n.sample()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        let kurt =
            xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / xs.len() as f64 / var.powi(2);
        assert!(mean.abs() < 0.015 && (var - 1.0).abs() < 0.02 && (kurt - 3.0).abs() < 0.1);
    }
}
