//! The trajectory hash: xxh3-128 over every rendezvous, observation and applied program, in
//! order, as little-endian bytes. Two runs agree on it only if they agree bit for bit.

use xxhash_rust::xxh3::Xxh3;

#[derive(Clone)]
pub struct TrajectoryHasher {
    h: Xxh3,
}

impl Default for TrajectoryHasher {
    fn default() -> Self {
        TrajectoryHasher { h: Xxh3::new() }
    }
}

impl TrajectoryHasher {
    pub fn u32(&mut self, v: u32) {
        self.h.update(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.h.update(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.h.update(&v.to_bits().to_le_bytes());
    }
    pub fn f64s(&mut self, vs: &[f64]) {
        for v in vs {
            self.f64(*v);
        }
    }
    /// The digest as (low, high) halves.
    pub fn digest(&self) -> (u64, u64) {
        let d = self.h.digest128();
        (d as u64, (d >> 64) as u64)
    }
}

/// The digest as the 32-digit hex string `summary.json` reports.
pub fn hex(lo: u64, hi: u64) -> String {
    format!("{hi:016x}{lo:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_sees_every_bit() {
        let mut a = TrajectoryHasher::default();
        let mut b = TrajectoryHasher::default();
        a.f64(0.1);
        b.f64(f64::from_bits(0.1f64.to_bits() + 1));
        assert_ne!(a.digest(), b.digest());
        let mut c = TrajectoryHasher::default();
        c.f64(0.1);
        assert_eq!(a.digest(), c.digest());
        assert_eq!(hex(1, 2).len(), 32);
    }
}
