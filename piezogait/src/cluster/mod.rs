//! Beyond one machine (issue 18): a batch of co-simulations (a sweep's seeds) split into
//! shards that run anywhere — Slurm array tasks on a shared file system — and are merged back
//! into exactly what one machine writes. piezogait schedules nothing itself.
//!
//! * [`shard`]: `--shard K/M` (items K, K+M, K+2M, … of the plan), the plan's fingerprint, the
//!   shard directory `OUT/shard-K-of-M/shard.json` and the running/failed markers beside it.
//! * [`merge`]: `piezogait merge DIR...`: fingerprints, every shard and item exactly once.
//! * [`slurm`]: `piezogait slurm sweep ...`: the sbatch scripts of a job array and its merge job.
//! * [`status`]: `piezogait status DIR`: shards done / running / failed / pending.

pub mod merge;
pub mod shard;
pub mod slurm;
pub mod status;

#[cfg(test)]
mod crafted_tests;
