//! The rough ground's height field: a sum of [`COMPONENTS`] plane sinusoids with seeded
//! directions (uniform), wavelengths (log-uniform in [λ/√2, λ·√2]) and phases (uniform),
//! scaled to the requested RMS height. A sum of sinusoids rather than value noise: it is smooth
//! everywhere (no grid-aligned kinks for a 0.1 mm foot to catch on), its RMS is exact and
//! independent of the sampled area, and any point can be evaluated on its own (tests, probes).
//!
//! Draws come from the plant's named ChaCha8 stream `"terrain"` of the run seed, as raw
//! `next_u64` words mapped to [0, 1) here, so the ground does not change with `rand`'s sampling
//! code.

use rand::Rng;
use rapier3d_f64::prelude::Array2;

use super::TerrainParams;

/// Sinusoids in the sum: enough that the field looks irregular over a few wavelengths.
pub const COMPONENTS: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Wave {
    /// Wave vector (rad/m) in x and z.
    kx: f64,
    kz: f64,
    phase: f64,
}

/// The seeded smooth random field h(x, z) (m), RMS `roughness_amplitude_m` about 0.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughField {
    waves: [Wave; COMPONENTS],
    /// Amplitude of each sinusoid: A·√(2/N) makes the sum's RMS A.
    wave_amplitude_m: f64,
    /// The field fades to 0 over this distance inside the rough square's edge.
    fade_m: f64,
    half_extent_m: f64,
}

fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl RoughField {
    /// The field of run `seed` for these (validated) parameters.
    pub fn new(t: &TerrainParams, seed: u64) -> Self {
        let mut rng = models::seed::stream_rng(seed, models::seed::TERRAIN_STREAM, 0, 0);
        let tau = std::f64::consts::TAU;
        let waves = std::array::from_fn(|_| {
            let dir = tau * unit(rng.next_u64());
            let lambda = t.roughness_wavelength_m * 2f64.powf(unit(rng.next_u64()) - 0.5);
            let k = tau / lambda;
            Wave {
                kx: k * dir.cos(),
                kz: k * dir.sin(),
                phase: tau * unit(rng.next_u64()),
            }
        });
        RoughField {
            waves,
            wave_amplitude_m: t.roughness_amplitude_m * (2.0 / COMPONENTS as f64).sqrt(),
            fade_m: t
                .roughness_wavelength_m
                .min(t.roughness_half_extent_m / 2.0),
            half_extent_m: t.roughness_half_extent_m,
        }
    }

    /// Height (m) at ground-frame (x, z): the sum, faded to 0 towards the square's edge and
    /// 0 outside it.
    pub fn height(&self, x: f64, z: f64) -> f64 {
        let margin = self.half_extent_m - x.abs().max(z.abs());
        if margin <= 0.0 {
            return 0.0;
        }
        let sum: f64 = self
            .waves
            .iter()
            .map(|w| (w.kx * x + w.kz * z + w.phase).sin())
            .sum();
        self.wave_amplitude_m * sum * smoothstep(margin / self.fade_m)
    }

    /// The heights at the nodes of a square grid of `cell_m` over the rough square, laid out
    /// as parry's `HeightField` wants them (row i along z, column j along x, from −half to
    /// +half).
    pub fn grid(&self, cell_m: f64) -> Array2<f64> {
        let cells = (2.0 * self.half_extent_m / cell_m).round().max(1.0) as usize;
        let n = cells + 1;
        let at =
            |k: usize| -self.half_extent_m + 2.0 * self.half_extent_m * k as f64 / cells as f64;
        let mut heights = Array2::zeros(n, n);
        for j in 0..n {
            let x = at(j);
            for i in 0..n {
                heights[(i, j)] = self.height(x, at(i));
            }
        }
        heights
    }
}

/// 0 at 0, 1 from 1 on, with zero slope at both ends (no kink where the fade starts).
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> TerrainParams {
        TerrainParams {
            kind: super::super::TerrainKind::Rough,
            roughness_amplitude_m: 0.1e-3,
            roughness_half_extent_m: 0.02,
            ..TerrainParams::default()
        }
    }

    #[test]
    fn same_seed_same_heights_other_seed_other_heights() {
        let p = params();
        let a = RoughField::new(&p, 1).grid(p.roughness_cell_m);
        let b = RoughField::new(&p, 1).grid(p.roughness_cell_m);
        let c = RoughField::new(&p, 2).grid(p.roughness_cell_m);
        let bits = |h: &Array2<f64>| h.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        let differ = a
            .data()
            .iter()
            .zip(c.data())
            .filter(|(x, y)| x != y)
            .count();
        assert!(
            differ > a.data().len() / 2,
            "{differ} of {}",
            a.data().len()
        );
    }

    #[test]
    fn rms_and_extent_are_as_asked() {
        let p = params();
        let f = RoughField::new(&p, 3);
        let h = f.grid(p.roughness_cell_m);
        // 201 × 201 nodes over 40 mm.
        assert_eq!((h.nrows(), h.ncols()), (201, 201));
        // RMS over the inner square (outside the fade), where the field is the plain sum.
        let inner = 0.015;
        let vals: Vec<f64> = (0..=150)
            .flat_map(|i| (0..=150).map(move |j| (i, j)))
            .map(|(i, j)| f.height(-inner + 0.2e-3 * j as f64, -inner + 0.2e-3 * i as f64))
            .collect();
        let rms = (vals.iter().map(|v| v * v).sum::<f64>() / vals.len() as f64).sqrt();
        assert!((rms / 0.1e-3 - 1.0).abs() < 0.25, "rms {rms:e}");
        let peak = vals.iter().fold(0f64, |m, v| m.max(v.abs()));
        println!("rms {rms:e}, peak {peak:e}");
        assert!(peak < 4.0 * 0.1e-3, "peak {peak:e}");
        // The edge meets the flat ground.
        for k in 0..h.nrows() {
            for v in [h[(0, k)], h[(k, 0)], h[(200, k)], h[(k, 200)]] {
                assert_eq!(v, 0.0);
            }
        }
        assert_eq!(f.height(0.03, 0.0), 0.0);
    }
}
