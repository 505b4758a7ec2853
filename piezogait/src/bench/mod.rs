//! Benchmarks (reported, never asserted in tests): the lockstep round trip against bare
//! iceoryx2 ([`ipc`]), the robot co-simulation against bare rapier ([`robot`]), and the HA
//! region map's wall time ([`analyze`]).

pub mod analyze;
pub mod ipc;
pub mod robot;

use std::path::Path;

use anyhow::{Context, Result, bail};
use clap::Subcommand;

/// The `bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCmd {
    /// Lockstep round trip vs bare iceoryx2 ping-pong, spin and blocking, default placement,
    /// pinned, and pinned + SCHED_FIFO.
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
        /// CPU to pin to.
        #[arg(long)]
        cpu: Option<usize>,
        /// SCHED_FIFO priority (0: normal).
        #[arg(long, default_value_t = 0)]
        rt_priority: u32,
    },
}

/// `piezogait bench SUB`.
pub fn command(cmd: &BenchCmd) -> Result<()> {
    match cmd {
        BenchCmd::Ipc(a) => writable("--out", &a.out)?,
        BenchCmd::Robot(a) => writable("--out", &a.out)?,
        BenchCmd::Analyze(a) => writable("--out", &a.out)?,
        BenchCmd::Pong { .. } => {}
    }
    match cmd {
        BenchCmd::Ipc(a) => ipc::command(a),
        BenchCmd::Robot(a) => robot::command(a),
        BenchCmd::Analyze(a) => analyze::command(a),
        BenchCmd::Pong {
            prefix,
            spin,
            count,
            cpu,
            rt_priority,
        } => {
            ipc::Layout::place(*cpu, *rt_priority)?;
            ipc::pong(prefix, *spin, *count)
        }
    }
}

/// Fails now, naming `flag` and the path, if the report file `out` could not be written
/// later (a benchmark takes minutes): its directory must exist or be creatable, and take a
/// file. Creates nothing that stays.
pub fn writable(flag: &str, out: &Path) -> Result<()> {
    if out.is_dir() {
        bail!(
            "{flag} {}: allowed a file path (this is a directory)",
            out.display()
        );
    }
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // The nearest directory that exists is where the first file or directory would go.
    let mut existing = dir;
    while !existing.exists() {
        existing = match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !existing.is_dir() {
        bail!(
            "{flag} {}: {} is not a directory",
            out.display(),
            existing.display()
        );
    }
    let probe = existing.join(format!(".piezogait-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").with_context(|| {
        format!(
            "{flag} {}: cannot write in {}",
            out.display(),
            existing.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
