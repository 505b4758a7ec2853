//! `piezogait`: run co-simulations of piezoelectric micro-robot joints under low-power on-off
//! control, as real processes over iceoryx2 in deterministic lockstep.

mod analyze;
mod bench;
mod plot;
mod probe;
mod progress;
mod run;
mod staging;

use analyze::{compare, sweep};
use run::{inject, launch, scenario, shipped};

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
piezogait scenarios                    # list the shipped scenarios"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one co-simulation and write DIR/summary.json (plus CSVs).
    #[command(
        after_help = "Writes into DIR: summary.json (the result), iterations.csv (per \
iteration: switching instants, measurements, cost), edges.csv and samples.csv (what the plant \
applied and measured), power.csv (energy per leg and component over time), scenario.toml \
(the resolved scenario) and one .stderr log per process. Nothing is left behind if the run \
fails."
    )]
    Run {
        /// A scenario file, or the name of a shipped scenario (see `piezogait scenarios`).
        scenario: String,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario key, e.g. --set plant.iterations=50 (TOML value syntax).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Run the plant, controllers and monitor as threads joined by channels instead of
        /// processes over iceoryx2 (gives the same trajectory hash).
        #[arg(long)]
        in_process: bool,
        /// Debug: every controller sleeps a random 0..=N µs before answering (results must
        /// not change).
        #[arg(long, value_name = "N", default_value_t = 0)]
        debug_jitter_us: u64,
        /// Pace simulation time to the wall clock: FACTOR simulated seconds per second
        /// (1 = real time, 0.1 = ten times slower; bare --realtime means 1). Lets you watch
        /// and `piezogait inject` by hand; results are unchanged (same trajectory hash), and
        /// rendezvous that fall behind are counted in summary.json's `realtime.overruns`.
        #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1.0",
              value_parser = parse_realtime)]
        realtime: Option<f64>,
        /// Print only the path of summary.json.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Table 5.1 / 5.2 from real co-simulations: LQG vs PWM vs on-off, power and energy.
    Compare(compare::CompareArgs),
    /// Send a disturbance to a running robot run (applied at its next rendezvous, logged).
    Inject(inject::InjectArgs),
    /// Re-run a finished run from its scenario and event log; checks the trajectory hash.
    Replay(inject::ReplayArgs),
    /// Monte Carlo: N seeded co-simulations of one scenario, summarised in sweep.json.
    Sweep(sweep::SweepArgs),
    /// Print the noise-free output of a joint preset under an on-off schedule, as JSON.
    Probe(probe::ProbeArgs),
    /// Offline analyses of the controllers: error bounds, HA region, SAA local minima,
    /// convergence rate (Chapter 4) and energy planning.
    #[command(subcommand)]
    Analyze(analyze::AnalyzeCmd),
    /// Benchmarks (reported, never asserted in tests).
    #[command(subcommand)]
    Bench(bench::BenchCmd),
    /// List the shipped scenarios.
    Scenarios,
    /// Check a scenario (and overrides) without running it.
    Validate {
        scenario: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

fn warn_late_disturbances(s: &scenario::Scenario) {
    for w in s.plant.late_disturbances() {
        eprintln!("warning: {w}");
    }
}

/// `--realtime` factor: finite, in [0.001, 1000].
fn parse_realtime(s: &str) -> Result<f64, String> {
    let f: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number; allowed: a factor in [0.001, 1000]"))?;
    if f.is_finite() && (0.001..=1000.0).contains(&f) {
        Ok(f)
    } else {
        Err(format!(
            "{f}: allowed a factor in [0.001, 1000] (1 = real time)"
        ))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cmd: Cmd) -> anyhow::Result<()> {
    match cmd {
        Cmd::Run {
            scenario,
            out,
            sets,
            in_process,
            debug_jitter_us,
            realtime,
            quiet,
        } => {
            let s = shipped::load(&scenario, &sets)?;
            warn_late_disturbances(&s);
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&s.name));
            let opts = launch::RunOptions {
                out,
                in_process,
                jitter_us: debug_jitter_us,
                realtime,
            };
            let r = launch::run(&s, &opts)?;
            print_result(&r, quiet);
            Ok(())
        }
        Cmd::Probe(args) => probe::run(&args),
        Cmd::Sweep(args) => sweep::sweep(&args),
        Cmd::Inject(args) => inject::inject(&args),
        Cmd::Replay(args) => inject::replay(&args),
        Cmd::Compare(args) => compare::compare(&args),
        Cmd::Analyze(a) => analyze::run(&a),
        Cmd::Bench(b) => bench::run(&b),
        Cmd::Scenarios => {
            for (name, text) in shipped::ALL {
                let s = scenario::Scenario::from_str(text, name, name, &[])?;
                println!("{name:<22} {}", s.description);
            }
            Ok(())
        }
        Cmd::Validate { scenario, sets } => {
            let s = shipped::load(&scenario, &sets)?;
            warn_late_disturbances(&s);
            println!(
                "{}: ok ({} controller on {}, {} leg(s), {} iterations)",
                s.name,
                s.controller_kind(),
                s.plant.preset,
                s.plant.legs,
                s.plant.iterations
            );
            Ok(())
        }
    }
}

fn print_result(r: &launch::RunResult, quiet: bool) {
    let path = r.dir.join("summary.json");
    if quiet {
        println!("{}", path.display());
        return;
    }
    let s = &r.summary;
    println!(
        "{} [{}, {}] sim {:.3} s in {:.3} s wall ({:.1}x real time)",
        s["scenario"].as_str().unwrap_or(""),
        s["mode"].as_str().unwrap_or(""),
        s["wait"].as_str().unwrap_or(""),
        s["sim_time_s"].as_f64().unwrap_or(0.0),
        s["wall_time_s"].as_f64().unwrap_or(0.0),
        s["realtime_factor"].as_f64().unwrap_or(0.0)
    );
    if let Some(legs) = s["legs"].as_array() {
        for l in legs {
            println!(
                "  leg {} {:<9} iterations {:>4}  final error {:>10.3e}  converged after {}",
                l["leg"],
                l["controller"].as_str().unwrap_or(""),
                l["iterations"],
                l["final_error"].as_f64().unwrap_or(f64::NAN),
                l["iterations_to_converge"]
                    .as_u64()
                    .map_or("-".to_owned(), |k| k.to_string())
            );
        }
    }
    let p = &s["power"]["components_uw"];
    println!(
        "  power (µW): sensing {:.1}  driving {:.1}  actuator {:.2}  total {:.1}",
        p["sensing"].as_f64().unwrap_or(0.0),
        p["driving"].as_f64().unwrap_or(0.0),
        p["actuator"].as_f64().unwrap_or(0.0),
        p["total"].as_f64().unwrap_or(0.0)
    );
    println!(
        "  lockstep round trip p50 {:.1} µs, p99 {:.1} µs; {} rendezvous; lost messages {}; hash {}",
        s["ipc_round_trip_us"]["p50"].as_f64().unwrap_or(0.0),
        s["ipc_round_trip_us"]["p99"].as_f64().unwrap_or(0.0),
        s["rendezvous_count"],
        s["lost_messages"],
        s["trajectory_hash"].as_str().unwrap_or("")
    );
    println!("  results: {}", path.display());
}
