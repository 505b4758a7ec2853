//! Benchmarks (reported, never asserted in tests): the lockstep round trip against bare
//! iceoryx2 ([`ipc`]), the robot co-simulation against bare rapier ([`robot`]), and the HA
//! region map's wall time ([`analyze`]).

pub mod analyze;
pub mod ipc;
pub mod robot;

use std::path::Path;

use anyhow::{Context, Result, bail};
use clap::Subcommand;

/// What `bench --help` says after the subcommands.
pub const AFTER_HELP: &str = "Timings depend on the machine and its load: each report gives \
ratios measured in the same run (ours against the bare baseline), which carry over between \
machines better than absolute times.\n\n\
Examples:\n  piezogait bench ipc\n  piezogait bench robot --legs 6,12\n  \
piezogait bench analyze --grid 6,6,5";

/// The `bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCmd {
    /// Lockstep round trip vs bare iceoryx2 ping-pong, spin and blocking, default placement,
    /// pinned, and pinned + SCHED_FIFO.
    #[command(
        after_help = "Prints and writes (--out) the round-trip quantiles of the \
co-simulation's lockstep and of a bare iceoryx2 ping-pong, spin and blocking, and their ratio \
from the same run.\n\nExamples:\n  piezogait bench ipc\n  \
piezogait bench ipc --rounds 100000 --out out/bench/ipc-long.json"
    )]
    Ipc(ipc::IpcArgs),
    /// Robot co-simulation µs per physics step and real-time factor vs bare rapier, for
    /// 6, 12, 24 and 32 legs.
    #[command(
        after_help = "Per leg count: the co-simulation's µs per physics step and \
real-time factor, the same robot stepped by rapier alone (the ratio is from the same run), and \
one joint's fidelity against (3.58) at the step used. Prints no inject hint: its runs end \
before anyone could inject.\n\nExamples:\n  piezogait bench robot\n  \
piezogait bench robot --legs 6 --sim-s 1 --in-process"
    )]
    Robot(robot::RobotArgs),
    /// Time of the macro-testbed HA region map at Figure 3.6's resolution, on 2 threads.
    #[command(after_help = "Examples:\n  piezogait bench analyze\n  \
piezogait bench analyze --grid 9,9,7 --threads 1")]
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
/// file, and a file of that name there must be one piezogait wrote. Creates nothing that
/// stays.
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
    crate::staging::refuse_foreign_file(out)
}
