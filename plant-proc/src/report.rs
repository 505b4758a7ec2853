//! What the plant's lockstep reports at the end of a run (the raw material of `plant.json`,
//! see [`crate::summary`]; the CSVs were written as the run went, see [`crate::output`]).

use std::collections::BTreeMap;

use hdrhistogram::Histogram;

use crate::truth::TruthTally;

/// What the plant reports at the end.
#[derive(Debug, Clone)]
pub struct PlantReport {
    pub sim_time_ns: u64,
    pub rendezvous: u64,
    pub trajectory_hash: (u64, u64),
    /// Messages sent or received per stream name.
    pub messages: BTreeMap<String, u64>,
    /// Publish-to-answer wall time per rendezvous, ns.
    pub round_trip_ns: Histogram<u64>,
    /// What the records add up to (the records themselves went to their files).
    pub tally: TruthTally,
    /// Mass the robot moved (kg), for the cost of transport.
    pub mass_kg: Option<f64>,
    /// Iteration period and each leg's first iteration start (ns): iteration k of leg l
    /// starts at `leg_offset_ns[l] + (k − 1)·period_ns`, which places events (disturbances)
    /// in iterations.
    pub period_ns: u64,
    pub leg_offset_ns: Vec<u64>,
    /// Wall time of the rendezvous loop (ns) and the physics steps it took: performance
    /// reporting only, never part of the results.
    pub loop_wall_ns: u64,
    pub physics_steps: Option<u64>,
    /// Paced mode's report (None when not paced).
    pub pacing: Option<crate::pacer::PacingReport>,
}
