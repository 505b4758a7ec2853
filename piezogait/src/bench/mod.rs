//! Benchmarks (reported, never asserted in tests): the lockstep round trip against bare
//! iceoryx2 ([`ipc`]), the robot co-simulation against bare rapier ([`robot`]), and the HA
//! region map's wall time ([`analyze`]); and the physics law suite ([`laws`]), checks rather
//! than timings.

pub mod analyze;
pub mod ipc;
pub mod laws;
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
    /// The physics law suite: free fall, momentum after pushes, a push into the ground,
    /// Coulomb sliding, rest, normal forces and a leg's free oscillation, each error beside
    /// its tolerance.
    #[command(
        after_help = "Not a timing: each law's error is a number the physics fixes. \
The tests (plant-proc/tests/laws.rs) assert the laws that hold.\n\nExamples:\n  \
piezogait bench laws\n  piezogait bench laws --speed-cap\n  piezogait bench laws --dt-ns 20000 --substeps 4"
    )]
    Laws(laws::LawsArgs),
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
        BenchCmd::Laws(_) | BenchCmd::Pong { .. } => {}
    }
    match cmd {
        BenchCmd::Ipc(a) => ipc::command(a),
        BenchCmd::Robot(a) => robot::command(a),
        BenchCmd::Analyze(a) => analyze::command(a),
        BenchCmd::Laws(a) => laws::command(a),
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

/// The machine a benchmark ran on and how loaded it was (the JSON's `host`): ratios from a
/// host whose load exceeds its cores measure the scheduler, not the code.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Host {
    /// `/proc/cpuinfo`'s first `model name`; None where there is none.
    pub cpu_model: Option<String>,
    /// CPUs this process may run on.
    pub cores: usize,
    /// The kernel release (`/proc/sys/kernel/osrelease`).
    pub kernel: Option<String>,
    /// 1, 5 and 15 min load averages (`/proc/loadavg`) when the benchmark started and ended.
    pub load_average_start: Option<[f64; 3]>,
    pub load_average_end: Option<[f64; 3]>,
}

impl Host {
    /// The host now (the end's load is [`Host::finish`]'s).
    pub fn start() -> Host {
        let text = |p: &str| std::fs::read_to_string(p).ok();
        let cpu_model = text("/proc/cpuinfo").and_then(|t| {
            (t.lines())
                .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
                .map(|(_, m)| m.trim().to_owned())
        });
        Host {
            cpu_model,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            kernel: text("/proc/sys/kernel/osrelease").map(|k| k.trim().to_owned()),
            load_average_start: load_average(),
            load_average_end: None,
        }
    }

    /// The same host with the load at the end.
    pub fn finish(self) -> Host {
        Host {
            load_average_end: load_average(),
            ..self
        }
    }

    /// A warning when the 1-min load average at the start or the end exceeds the cores.
    pub fn load_warning(&self) -> Option<String> {
        let one = |l: Option<[f64; 3]>| l.map(|l| l[0]);
        let (start, end) = (one(self.load_average_start), one(self.load_average_end));
        let over = [start, end]
            .into_iter()
            .flatten()
            .any(|l| l > self.cores as f64);
        let shown = |l: Option<f64>| l.map_or("?".to_owned(), |l| format!("{l:.2}"));
        over.then(|| {
            format!(
                "warning: load average {} at the start, {} at the end, on {} cores: more                  runnable tasks than cores, so the timings and their ratios measure the host's                  scheduling more than the code (see `host` in the JSON)",
                shown(start),
                shown(end),
                self.cores
            )
        })
    }
}

/// `/proc/loadavg`'s three averages.
fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let mut v = text.split_whitespace().map(|w| w.parse::<f64>().ok());
    Some([v.next()??, v.next()??, v.next()??])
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_is_described_and_a_load_above_the_cores_is_warned_about() {
        let h = Host::start().finish();
        assert!(h.cores >= 1);
        assert!(
            h.load_average_start.is_some() && h.load_average_end.is_some(),
            "{h:?}"
        );
        assert!(h.kernel.as_deref().is_some_and(|k| !k.is_empty()), "{h:?}");
        let at = |start: f64, end: f64| Host {
            cores: 2,
            load_average_start: Some([start, 0.0, 0.0]),
            load_average_end: Some([end, 0.0, 0.0]),
            ..h.clone()
        };
        assert_eq!(at(1.5, 2.0).load_warning(), None);
        let w = at(1.5, 12.0).load_warning().expect("a warning");
        assert!(
            w.contains("1.50 at the start, 12.00 at the end, on 2 cores"),
            "{w}"
        );
        assert!(at(3.0, 0.5).load_warning().is_some());
    }
}
