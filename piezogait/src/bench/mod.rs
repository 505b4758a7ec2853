//! Benchmarks (reported, never asserted in tests): the lockstep round trip against bare
//! iceoryx2 ([`ipc`]), the robot co-simulation against bare rapier ([`robot`]), and the HA
//! region map's wall time ([`analyze`]).

pub mod analyze;
pub mod ipc;
pub mod robot;

use anyhow::Result;
use clap::Subcommand;

/// The `bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCmd {
    /// Lockstep round trip vs bare iceoryx2 ping-pong, spin and blocking.
    Ipc(ipc::IpcArgs),
    /// Robot co-simulation µs per physics step and real-time factor vs bare rapier, for
    /// 6, 12 and 24 legs.
    Robot(robot::RobotArgs),
    /// Time of the macro-testbed HA region map at Figure 3.6's resolution, on 2 threads.
    Analyze(analyze::AnalyzeBenchArgs),
    /// (internal) The echo side of the bare ping-pong.
    #[command(hide = true)]
    Pong {
        #[arg(long)]
        prefix: String,
        #[arg(long)]
        spin: bool,
        #[arg(long)]
        count: u64,
    },
}

/// `piezogait bench SUB`.
pub fn command(cmd: &BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Ipc(a) => ipc::command(a),
        BenchCmd::Robot(a) => robot::command(a),
        BenchCmd::Analyze(a) => analyze::command(a),
        BenchCmd::Pong {
            prefix,
            spin,
            count,
        } => ipc::pong(prefix, *spin, *count),
    }
}
