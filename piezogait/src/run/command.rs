//! The `run`, `validate` and `scenarios` subcommands: their flags, and what they print.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::say::{sayln, tellln};

use crate::run::hosts::{OutDir, RunOptions};
use crate::run::launch::{RunResult, run, safe_component};
use crate::run::scenario::Scenario;
use crate::run::shipped;

/// `piezogait run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A scenario file, or the name of a shipped scenario (see `piezogait scenarios`).
    pub scenario: String,
    /// Output directory: the results go directly into DIR (created if missing; an existing
    /// DIR may hold an earlier run, which this run replaces, but never a result file that
    /// piezogait did not write). Default: a new directory out/<scenario>/<run-id>/ per run,
    /// with out/<scenario>/latest pointing at the newest.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a scenario key, e.g. --set plant.iterations=50 (TOML value syntax).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Run the plant, controllers and monitor as threads joined by channels instead of
    /// processes over iceoryx2 (gives the same trajectory hash).
    #[arg(long)]
    pub in_process: bool,
    /// Debug: every controller sleeps a random 0..=N µs before answering (results must
    /// not change).
    #[arg(long, value_name = "N", default_value_t = 0,
          value_parser = clap::value_parser!(u64).range(0..=MAX_JITTER_US))]
    pub debug_jitter_us: u64,
    /// Pace simulation time to the wall clock: FACTOR simulated seconds per second
    /// (1 = real time, 0.1 = ten times slower; bare --realtime means 1). Lets you watch
    /// and `piezogait inject` by hand; results are unchanged (same trajectory hash), and
    /// rendezvous that fall behind are counted in summary.json's `realtime.overruns`.
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1.0",
          value_parser = parse_realtime)]
    pub realtime: Option<f64>,
    /// Robot runs: do not write the preview animation preview.png (run.frames_hz = 0 turns
    /// it off too, with the frames).
    #[arg(long)]
    pub no_preview: bool,
    /// Robot runs: stream the robot to a rerun viewer while the run goes (one is started if
    /// none listens on 127.0.0.1:9876 and `rerun` is on PATH). Multi-process only; needs
    /// `cargo build --release -p viewer`. The view may drop frames, the run never waits.
    #[arg(long)]
    pub view: bool,
    /// Print only the path of summary.json.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The largest `--debug-jitter-us`: 10 ms, a hundred times the jitter the determinism tests
/// use and far below the smallest `run.timeout_s` (0.1 s), which a longer sleep would trip.
pub const MAX_JITTER_US: u64 = 10_000;

/// `piezogait validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    pub scenario: String,
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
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

/// Prints what the scenario sets but the run will not use (see [`Scenario::warnings`]).
fn warn(s: &Scenario) {
    for w in s.warnings() {
        tellln!("warning: {w}");
    }
}

/// `piezogait run`: one co-simulation, its result printed.
pub fn run_command(a: &RunArgs) -> Result<()> {
    let s = shipped::load(&a.scenario, &a.sets)?;
    warn(&s);
    let out = match &a.out {
        Some(dir) => OutDir::Exactly(dir.clone()),
        None => OutDir::NewRunIn {
            parent: PathBuf::from("out").join(safe_component(&s.name)),
            latest: true,
        },
    };
    let opts = RunOptions {
        out,
        in_process: a.in_process,
        jitter_us: a.debug_jitter_us,
        realtime: a.realtime,
        preview: !a.no_preview,
        view: a.view,
    };
    let r = run(&s, &opts)?;
    print_result(&r, a.quiet);
    Ok(())
}

/// `piezogait validate`: checks a scenario and says what it would run.
pub fn validate(a: &ValidateArgs) -> Result<()> {
    let s = shipped::load(&a.scenario, &a.sets)?;
    warn(&s);
    sayln!(
        "{}: ok ({} controller on {}, {} leg(s), {} iterations)",
        s.name,
        s.controller_kind(),
        s.plant.preset,
        s.plant.legs,
        s.plant.iterations
    );
    Ok(())
}

/// `piezogait scenarios`: the shipped scenarios with their descriptions.
pub fn scenarios() -> Result<()> {
    for (name, text) in shipped::ALL {
        let s = Scenario::from_str(text, name, name, &[])?;
        sayln!("{name:<22} {}", s.description);
    }
    Ok(())
}

fn print_result(r: &RunResult, quiet: bool) {
    let path = r.dir.join("summary.json");
    if quiet {
        sayln!("{}", path.display());
        return;
    }
    let s = &r.summary;
    sayln!(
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
            sayln!(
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
    let p = &s["power"];
    let avg = |c: &str| p["components"][c]["average_uW"].as_f64().unwrap_or(0.0);
    sayln!(
        "  power (µW): sensing {:.1}  driving {:.1}  actuator {:.2}  total {:.1}",
        avg("sensing"),
        avg("driving"),
        avg("actuator"),
        p["total_uW"].as_f64().unwrap_or(0.0)
    );
    sayln!(
        "  lockstep round trip p50 {:.1} µs, p99 {:.1} µs; {} rendezvous; lost messages {}; hash {}",
        s["ipc_round_trip_us"]["p50"].as_f64().unwrap_or(0.0),
        s["ipc_round_trip_us"]["p99"].as_f64().unwrap_or(0.0),
        s["rendezvous_count"],
        s["lost_messages"],
        r.trajectory_hash()
    );
    sayln!("  results: {}", path.display());
}
