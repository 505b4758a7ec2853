//! `[run]`: how a run's processes run (never what they compute, except `seed`).

use ipc_types::transport::WaitMode;
use serde::Deserialize;

/// `[run]`: how the processes run (never what they compute, except `seed`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Root seed of every random stream (plant draws, noise, SPSA perturbations),
    /// 0..=[`MAX_SEED`].
    #[serde(deserialize_with = "seed_from_toml")]
    pub seed: u64,
    /// `"blocking"` (sleep on iceoryx2 events; default) or `"spin"` (lowest latency, one busy
    /// core per process). Both give identical results.
    pub wait: WaitMode,
    /// A peer silent for longer than this (wall clock, s) fails the run. Default 10 s.
    pub timeout_s: f64,
    /// Legs hosted by one controller process (default 1: one process per leg).
    pub legs_per_process: usize,
    /// Whether `piezogait inject` may send disturbances into this run while it runs (multi-
    /// process runs only). Default `false`: the plant then opens no injection service, so no
    /// other process can change the run.
    pub allow_inject: bool,
    /// Robot runs: frames for viewers (`frames.csv`: body, links, joint angles and inputs,
    /// foot contacts) per second of simulation time, 0..=100000; 0 = off (no frames, no
    /// preview). Default 1000. Never part of the trajectory hash.
    pub frames_hz: f64,
    /// `[run.cpu_affinity]`: CPUs per role (`plant`, `controllers`, `monitor`; default any).
    pub cpu_affinity: ipc_types::placement::CpuAffinity,
    /// 0 (default) or 1..=99: SCHED_FIFO at that priority and mlockall, where permitted.
    pub realtime_priority: u32,
    /// The most of each process's stderr its `<role>.stderr` keeps (the first and the last
    /// half, the bytes between counted), 4096..=2^30; default 1 MiB.
    pub stderr_limit_bytes: u64,
}

/// The largest `run.seed`: TOML integers are 64-bit signed, so a scenario cannot spell a
/// larger one (and `--set` takes values in TOML syntax).
pub const MAX_SEED: u64 = i64::MAX as u64;

fn seed_from_toml<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    use serde::de::{Error, Visitor};
    struct Seed;
    impl Visitor<'_> for Seed {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "an integer in 0..={MAX_SEED}")
        }
        fn visit_i64<E: Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::custom(format!("is {v}; allowed: 0..={MAX_SEED}")))
        }
        fn visit_u64<E: Error>(self, v: u64) -> Result<u64, E> {
            if v <= MAX_SEED {
                Ok(v)
            } else {
                Err(E::custom(format!("is {v}; allowed: 0..={MAX_SEED}")))
            }
        }
        fn visit_str<E: Error>(self, v: &str) -> Result<u64, E> {
            let shown: String = v.chars().take(40).collect();
            if !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()) {
                Err(E::custom(format!(
                    "is {shown}; allowed: 0..={MAX_SEED} (TOML integers are 64-bit signed)"
                )))
            } else {
                Err(E::custom(format!(
                    "is the string {shown:?}; allowed: an integer in 0..={MAX_SEED}"
                )))
            }
        }
    }
    d.deserialize_any(Seed)
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            seed: 1,
            wait: WaitMode::Blocking,
            timeout_s: 10.0,
            legs_per_process: 1,
            allow_inject: false,
            frames_hz: 1000.0,
            cpu_affinity: Default::default(),
            realtime_priority: 0,
            stderr_limit_bytes: 1 << 20,
        }
    }
}
