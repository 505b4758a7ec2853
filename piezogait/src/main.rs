//! `piezogait`: run co-simulations of piezoelectric micro-robot joints under low-power on-off
//! control, as real processes over iceoryx2 in deterministic lockstep. This binary only parses
//! the command line; everything it runs is the library (`piezogait::…`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use piezogait::analyze::{self, compare, sweep};
use piezogait::bench;
use piezogait::cluster::{merge, slurm, status};
use piezogait::probe;
use piezogait::run::{command, inject, replay};
use piezogait::view;

#[derive(Parser)]
#[command(
    name = "piezogait",
    version,
    about = "Co-simulation of piezoelectric micro-robot legs under iterative on-off control",
    long_about = "Co-simulation of piezoelectric micro-robot legs under iterative, model-free \
on-off control (HA and SAA, with LQG and PWM baselines), after the dissertation \"Energy \
Efficient Iterative Adaptive On-Off Control of Capacitively-Loaded Actuators for \
Micro-robots\".\n\nA run starts the plant, one controller process per leg and a power monitor \
as separate OS processes that exchange fixed-size messages over iceoryx2 shared memory in \
deterministic lockstep: the same scenario and seed give bit-identical results however the \
processes are scheduled.",
    after_help = "Examples:\n  piezogait run saa-mems                 # a shipped scenario\n  \
piezogait run my.toml --set plant.iterations=50 --set run.seed=7\n  \
piezogait run ha-macro --in-process     # same logic as threads: same trajectory hash\n  \
piezogait probe --preset mems-leg --instants 0.0005,0.00089,0.00127 --initial off --samples 0.002\n  \
piezogait scenarios                    # list the shipped scenarios\n  \
piezogait <command> --help             # every command explains its arguments, with examples"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one co-simulation and write DIR/summary.json (plus CSVs and plots).
    Run(command::RunArgs),
    /// Table 5.1 / 5.2 from real co-simulations: LQG vs PWM vs on-off, power and energy.
    Compare(compare::CompareArgs),
    /// Send a disturbance to a running robot run (applied at its next rendezvous, logged).
    Inject(inject::InjectArgs),
    /// Re-run a finished run from its scenario and event log; checks the trajectory hash.
    Replay(replay::ReplayArgs),
    /// Monte Carlo: N seeded co-simulations of one scenario, summarised in sweep.json.
    Sweep(sweep::SweepArgs),
    /// Merge the shards of a sharded sweep, energy plan, compare or latency grid into the
    /// files one machine would write.
    Merge(merge::MergeArgs),
    /// Run a sweep, energy plan, compare or latency grid on a Slurm cluster: a job array of
    /// shards and a merge job.
    #[command(
        subcommand,
        after_help = "Examples:\n  \
piezogait slurm sweep saa-mems --seeds 1000 --array 50 --time 00:30:00 --dry-run\n  \
piezogait slurm energy --controller saa --seeds 40 --array 8 --out /shared/e\n  \
piezogait slurm compare mems-leg --array 3 --out /shared/c\n  \
piezogait slurm latency --controller ha,lqg --seeds 3 --array 10 --out /shared/l"
    )]
    Slurm(slurm::SlurmCmd),
    /// Shards of a sharded run: done, running, failed, pending.
    Status(status::StatusArgs),
    /// Print the noise-free output of a joint preset under an on-off schedule, as JSON.
    Probe(probe::ProbeArgs),
    /// Offline analyses of the controllers: error bounds, HA region, SAA local minima,
    /// convergence rate (Chapter 4) and energy planning.
    #[command(subcommand, after_help = analyze::AFTER_HELP)]
    Analyze(analyze::AnalyzeCmd),
    /// Benchmarks (reported, never asserted in tests).
    #[command(subcommand, after_help = bench::AFTER_HELP)]
    Bench(bench::BenchCmd),
    /// List the shipped scenarios, or print one.
    Scenarios(command::ScenariosArgs),
    /// Check a scenario (and overrides) without running it.
    Validate(command::ValidateArgs),
    /// Write a rerun recording (.rrd) of a finished run: the robot in 3D, joints, power,
    /// errors and events over simulation time (needs `cargo build --release -p viewer`).
    #[command(after_help = "Examples:\n  \
piezogait view out/hexapod-rough/latest            # writes out/hexapod-rough/latest.rrd\n  \
piezogait view out/saa-mems/latest --out saa.rrd --screenshot saa.png\n  \
rerun out/hexapod-rough/latest.rrd                 # open it in the viewer (rerun-sdk 0.36.3)")]
    View(view::ViewArgs),
}

#[cfg(test)]
mod help_tests;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not eprintln!: a closed or full stderr must not turn an error into a panic.
            piezogait::say::tell(&format!("error: {e:#}\n"));
            ExitCode::FAILURE
        }
    }
}

/// Each subcommand is one call into the library.
fn dispatch(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run(a) => command::run_command(&a),
        Cmd::Probe(a) => probe::command(&a),
        Cmd::Sweep(a) => sweep::command(&a),
        Cmd::Merge(a) => merge::command(&a),
        Cmd::Slurm(a) => slurm::command(&a),
        Cmd::Status(a) => status::command(&a),
        Cmd::Inject(a) => inject::inject(&a),
        Cmd::Replay(a) => replay::replay(&a),
        Cmd::Compare(a) => compare::command(&a),
        Cmd::Analyze(a) => analyze::command(&a),
        Cmd::Bench(b) => bench::command(&b),
        Cmd::Scenarios(a) => command::scenarios(&a),
        Cmd::Validate(a) => command::validate(&a),
        Cmd::View(a) => view::command(&a),
    }
}
