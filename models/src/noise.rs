//! Measurement noise d_v of (3.5): a standard draw per joint from its own named stream
//! ([`SENSOR_NOISE_STREAM`]), scaled either by a fixed σ or by the sensing circuit's noise
//! (2.32) at the sample's period ([`NoiseScale`]).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use crate::seed::{SENSOR_NOISE_STREAM, stream_rng};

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

/// How a standard noise draw becomes a measurement error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseScale {
    /// The [`SensorNoise`] streams already carry σ.
    Fixed,
    /// σ from the sensing circuit's noise (2.32) at the sample's period, in output units:
    /// the streams give N(0, 1) and σ = sqrt(v_n²(T_s)) / sensitivity.
    Circuit {
        vn_op_v_per_rthz: f64,
        sensitivity_v_per_unit: f64,
    },
}

impl NoiseScale {
    /// σ multiplier for a sample taken at period `ts_s` (s).
    pub fn factor(&self, ts_s: f64) -> f64 {
        match *self {
            NoiseScale::Fixed => 1.0,
            NoiseScale::Circuit {
                vn_op_v_per_rthz,
                sensitivity_v_per_unit,
            } => {
                crate::power::sensing::eq2_32_noise_v2(vn_op_v_per_rthz, ts_s).sqrt()
                    / sensitivity_v_per_unit
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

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
