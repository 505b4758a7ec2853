//! Benchmarks.

pub mod analyze;
pub mod ipc;
pub mod robot;

pub use ipc::{BenchCmd, run};
