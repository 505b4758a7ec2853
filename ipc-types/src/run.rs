//! Run-level parameters every process of a run is started with.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::transport::WaitMode;

/// What the launcher tells every child (and every in-process thread) about the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    pub run_id: String,
    /// Root seed; every random stream derives from it by name.
    pub seed: u64,
    /// `"spin"` or `"blocking"`.
    pub wait: String,
    /// Liveness timeout (wall clock) for any wait on a peer, s.
    pub timeout_s: f64,
    pub legs: usize,
    pub joints_per_leg: usize,
    /// `leg_host[leg]` = index of the controller process hosting that leg.
    pub leg_host: Vec<usize>,
    /// Debug: every controller sleeps a random 0..=N µs before answering (0 = off).
    #[serde(default)]
    pub jitter_us: u64,
    /// Paced mode: simulated seconds per wall second (None = as fast as possible).
    #[serde(default)]
    pub realtime: Option<f64>,
}

impl RunParams {
    pub fn wait_mode(&self) -> WaitMode {
        WaitMode::parse(&self.wait).unwrap_or(WaitMode::Blocking)
    }

    pub fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.timeout_s)
    }

    /// Number of controller processes.
    pub fn controller_procs(&self) -> usize {
        self.leg_host.iter().copied().max().map_or(0, |m| m + 1)
    }

    /// Legs hosted by controller process `p`, in leg order.
    pub fn legs_of(&self, p: usize) -> Vec<usize> {
        (0..self.legs).filter(|&l| self.leg_host[l] == p).collect()
    }

    /// Groups legs `legs_per_process` at a time: leg `l` goes to process `l / legs_per_process`.
    pub fn hosts(legs: usize, legs_per_process: usize) -> Vec<usize> {
        (0..legs).map(|l| l / legs_per_process.max(1)).collect()
    }
}
