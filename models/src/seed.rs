//! Named random streams: every random quantity of a run comes from its own ChaCha8 stream,
//! identified by (run seed, stream name, leg, joint), so adding a consumer or a leg never shifts
//! another stream.
//!
//! The hash behind every stream is written here (FNV-1a, then SplitMix64 mixing), not taken
//! from `std`'s `DefaultHasher` or a crate whose output may change between versions. Two entry
//! points share it, and both are pinned by tests below: a change to either changes every
//! seeded result of every run.
//!
//! - [`stream_rng`] / [`stream_seed`]: a full 256-bit ChaCha8 seed. Used by the plant's
//!   streams: [`SENSOR_NOISE_STREAM`], [`PLANT_DRAW_STREAM`], `"terrain"`,
//!   [`LATENCY_STREAM`].
//! - [`stream_u64`]: a 64-bit seed, for consumers that take a `u64` and expand it with
//!   `ChaCha8Rng::seed_from_u64` (the controllers' [`CONTROLLER_STREAM`]). Its FNV-1a runs
//!   over every field rather than over the name alone, so its values are not those of
//!   [`stream_seed`]; unifying the two would change every SAA result ever recorded.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Measurement noise d_v of (3.5), per (leg, joint).
pub const SENSOR_NOISE_STREAM: &str = "sensor-noise";
/// Draws of the true plant from the bounded family, per (leg, joint).
pub const PLANT_DRAW_STREAM: &str = "plant-draw";
/// A controller's own randomness (SAA perturbations), per (leg, joint).
pub const CONTROLLER_STREAM: &str = "controller";
/// The rough terrain's sinusoids (leg 0, joint 0).
pub const TERRAIN_STREAM: &str = "terrain";
/// The jitter of a controller's latency (`controller.latency_jitter_s`), per (leg, joint).
pub const LATENCY_STREAM: &str = "controller-latency";

/// The ChaCha8 generator of stream `stream` for `(leg, joint)` in run `run_seed`.
pub fn stream_rng(run_seed: u64, stream: &str, leg: u32, joint: u32) -> ChaCha8Rng {
    ChaCha8Rng::from_seed(stream_seed(run_seed, stream, leg, joint))
}

/// The 32-byte seed behind [`stream_rng`]; stable across platforms and versions.
pub fn stream_seed(run_seed: u64, stream: &str, leg: u32, joint: u32) -> [u8; 32] {
    let mut h = splitmix64(run_seed ^ fnv1a(FNV_OFFSET, stream.as_bytes()));
    h = splitmix64(h ^ u64::from(leg));
    h = splitmix64(h ^ (u64::from(joint) << 32 | 0x5eed));
    let mut seed = [0u8; 32];
    for chunk in seed.chunks_exact_mut(8) {
        h = splitmix64(h);
        chunk.copy_from_slice(&h.to_le_bytes());
    }
    seed
}

/// The 64-bit seed of stream `stream` for `(leg, joint)` in run `run_seed` (see the module
/// doc for how it differs from [`stream_seed`]).
pub fn stream_u64(run_seed: u64, stream: &str, leg: u32, joint: u32) -> u64 {
    let mut h = fnv1a(FNV_OFFSET, &run_seed.to_le_bytes());
    h = fnv1a(h, stream.as_bytes());
    h = fnv1a(h, &[0xff]);
    h = fnv1a(h, &leg.to_le_bytes());
    h = fnv1a(h, &joint.to_le_bytes());
    splitmix64(h)
}

/// The seed of joint `(leg, joint)`'s controller ([`CONTROLLER_STREAM`]), as the controllers
/// take it (`ChaCha8Rng::seed_from_u64`).
pub fn controller_seed(run_seed: u64, leg: u32, joint: u32) -> u64 {
    stream_u64(run_seed, CONTROLLER_STREAM, leg, joint)
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// 64-bit FNV-1a of `bytes`, continuing from state `h`.
fn fnv1a(h: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(h, |h, &b| {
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
    fn hash_primitives_are_pinned() {
        assert_eq!(fnv1a(FNV_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(FNV_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn stream_u64_is_pinned_and_differs_by_every_input() {
        // Pinned values: the seeds every SAA run since the first release has used.
        assert_eq!(stream_u64(1, CONTROLLER_STREAM, 0, 0), PINNED_U64[0]);
        assert_eq!(stream_u64(1, CONTROLLER_STREAM, 3, 1), PINNED_U64[1]);
        let a = stream_u64(1, "noise", 0, 0);
        assert_ne!(a, stream_u64(2, "noise", 0, 0));
        assert_ne!(a, stream_u64(1, "draw", 0, 0));
        assert_ne!(a, stream_u64(1, "noise", 1, 0));
        assert_ne!(a, stream_u64(1, "noise", 0, 1));
    }

    #[test]
    fn stream_seed_is_pinned() {
        let s = stream_seed(1, SENSOR_NOISE_STREAM, 0, 0);
        assert_eq!(
            u64::from_le_bytes(s[..8].try_into().unwrap()),
            PINNED_SEED_WORD0
        );
    }

    const PINNED_U64: [u64; 2] = [0x1a5c_546b_5f94_6a3b, 0xc161_fa71_0c07_b8a8];
    const PINNED_SEED_WORD0: u64 = 0x2db5_2f70_d2d6_7fc2;
}
