//! The `run`, `validate` and `scenarios` subcommands: their flags, and what they print.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::say::{sayln, tellln};

use crate::run::launch::hosts::{OutDir, RunOptions};
use crate::run::launch::{RunResult, run, safe_component};
use crate::run::output::reconverge;
use crate::run::scenario::Scenario;
use crate::run::scenario::reference;
use crate::run::scenario::shipped;
use controllers::config::ControllerConfig;
use controllers::kind::Reach;

/// `piezogait run`.
#[derive(Debug, Args)]
#[command(after_help = RUN_AFTER_HELP)]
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

/// What `run --help` says after the flags: what a run writes, and examples.
const RUN_AFTER_HELP: &str = "Prints what ran (controller, joint preset, legs, iterations), the \
target and tolerance, per joint the final error and the iteration the controller judged it \
converged (its own criterion, hold iterations included), the power per component, and the files \
it wrote. Robot runs also print the path speed, heading drift, cost of transport and the \
re-convergence after each disturbance.\n\n\
Writes into a new directory out/<scenario>/<run-id>/ (out/<scenario>/latest points at the \
newest), or into --out DIR: summary.json (the result; fields in schemas/summary.schema.json), \
iterations.csv (per iteration and joint: cost, error, measurements), instants.csv and \
measured.csv (its switching instants and measurements, one row each), \
edges.csv, analog.csv and samples.csv (what the plant applied and \
measured), power.csv (energy per leg and component at each iteration end), truth.csv (with \
plant.truth_probe_s), body.csv and events.csv (robot runs), scenario.toml (the resolved \
scenario), PNG/SVG plots, and a .stderr log per process that wrote to stderr. Nothing is left \
behind if the run fails.\n\n\
Examples:\n  \
piezogait run saa-mems                                  # the main job: SAA on the MEMS joint\n  \
piezogait run ha-macro --set plant.iterations=20 --set run.seed=7\n  \
piezogait run saa-mems --set controller.saa.r=0.25      # another target angle (rad)\n  \
piezogait run my-scenario.toml --out results/try1       # a scenario file, a fixed directory\n  \
piezogait run hexapod-tripod-flat --realtime 0.5        # watch; `piezogait inject` meanwhile\n  \
piezogait run ha-macro --in-process -q                  # threads; print only summary.json's path";

/// `piezogait validate`.
#[derive(Debug, Args)]
#[command(
    after_help = "Checks the scenario's keys, their ranges (targets the joint can \
reach, sample plans inside the step period) and the overrides, and prints what it would run; \
exits non-zero naming the key and the allowed range otherwise. Nothing is run or written.\n\n\
Examples:\n  piezogait validate saa-mems\n  \
piezogait validate my-scenario.toml --set controller.saa.r=0.25"
)]
pub struct ValidateArgs {
    /// A scenario file, or the name of a shipped scenario (see `piezogait scenarios`).
    pub scenario: String,
    /// Override a scenario key before checking, e.g. --set plant.iterations=50 (TOML value
    /// syntax; repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// `piezogait scenarios`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  piezogait scenarios\n  \
piezogait scenarios --show saa-mems > my-scenario.toml   # a copy to edit\n  \
piezogait run my-scenario.toml")]
pub struct ScenariosArgs {
    /// Print the shipped scenario NAME as TOML with every key commented (unit, default,
    /// allowed range, meaning), keys it leaves at their default commented out with the
    /// default: a valid scenario file to copy and edit (`piezogait run` reads it back as the
    /// same scenario).
    #[arg(long, value_name = "NAME", conflicts_with = "reference")]
    pub show: Option<String>,
    /// Print every scenario key of every table, commented out with its default (the
    /// README's "Scenario reference").
    #[arg(long)]
    pub reference: bool,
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
    let s = crate::run::scenario::load(&a.scenario, &a.sets)?;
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
        inject_hint: !a.quiet,
        response_plot: true,
    };
    let r = run(&s, &opts)?;
    print_result(&s, &r, a.quiet);
    Ok(())
}

/// `piezogait validate`: checks a scenario and says what it would run.
pub fn validate(a: &ValidateArgs) -> Result<()> {
    let s = crate::run::scenario::load(&a.scenario, &a.sets)?;
    // The program `run` would start must exist (run looks it up the same way).
    if let Some(e) = &s.external
        && let Some(program) = e.command.first()
    {
        let bin = crate::run::launch::procs::bin_dir()?;
        crate::run::scenario::external::resolve(program, s.base_dir.as_deref(), &bin)?;
    }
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

/// `piezogait scenarios`: the shipped scenarios with their descriptions, or one of them.
pub fn scenarios(a: &ScenariosArgs) -> Result<()> {
    if let Some(name) = &a.show {
        return show(name);
    }
    if a.reference {
        crate::say::say(&reference::reference());
        return Ok(());
    }
    for (name, text) in shipped::ALL {
        let s = Scenario::from_str(text, name, name, &[])?;
        sayln!("{name:<22} {}", s.description);
    }
    Ok(())
}

/// What `run` prints: what ran, the target and tolerance, the result per joint (robot:
/// the walk and the re-convergence after each disturbance), the power, and the files.
fn print_result(s: &Scenario, r: &RunResult, quiet: bool) {
    let path = r.dir.join("summary.json");
    if quiet {
        sayln!("{}", path.display());
        return;
    }
    let j = &r.summary;
    let unit = s.plant.preset().map_or("", |p| p.output_unit);
    let unit = if unit == "1" { "(normalised)" } else { unit };
    sayln!(
        "{}: {} on {}, {} leg(s), {} iterations of {} s, seed {} [{}, {} wait]",
        s.name,
        s.controller_kind(),
        s.plant.preset,
        s.plant.legs,
        s.plant.iterations,
        s.plant.step_period_s,
        s.run.seed,
        j["mode"].as_str().unwrap_or(""),
        j["wait"].as_str().unwrap_or("")
    );
    sayln!(
        "  simulated {:.3} s in {:.3} s wall ({}x real time){}",
        j["sim_time_s"].as_f64().unwrap_or(0.0),
        j["wall_time_s"].as_f64().unwrap_or(0.0),
        factor(j["realtime_factor"].as_f64().unwrap_or(0.0)),
        gait_note(s)
    );
    print_targets(s, unit);
    if j["robot"].is_object() {
        print_robot(&j["robot"]);
    } else {
        print_legs(j, unit);
    }
    let p = &j["power"];
    let avg = |c: &str| p["components"][c]["average_uW"].as_f64().unwrap_or(0.0);
    sayln!(
        "  power (µW): sensing {:.1}  driving {:.1}  actuator {:.2}  total {:.1}; energy {:.1} µJ",
        avg("sensing"),
        avg("driving"),
        avg("actuator"),
        p["total_uW"].as_f64().unwrap_or(0.0),
        p["energy_uJ"].as_f64().unwrap_or(0.0)
    );
    if let Some(line) = over_budget_line(p) {
        sayln!("{line}");
    }
    sayln!(
        "  lockstep round trip p50 {:.1} µs, p99 {:.1} µs; {} rendezvous; lost messages {}; hash {}",
        j["ipc_round_trip_us"]["p50"].as_f64().unwrap_or(0.0),
        j["ipc_round_trip_us"]["p99"].as_f64().unwrap_or(0.0),
        j["rendezvous_count"],
        j["lost_messages"],
        r.trajectory_hash()
    );
    sayln!(
        "  wrote {}/: {}",
        r.dir.display(),
        crate::run::output::written::listing(&r.dir).join(", ")
    );
}

/// Why a robot simulates more than iterations × period: its gait starts the legs' steps
/// up to a fraction of a period after leg 0's, and the run ends with the last leg's steps.
fn gait_note(s: &Scenario) -> String {
    if !s.plant.is_robot() {
        return String::new();
    }
    let offsets = plant_proc::robot::phase_offsets(s.plant.gait, s.plant.legs);
    let last = offsets.iter().copied().fold(0.0_f64, f64::max) * s.plant.step_period_s;
    if last <= 0.0 {
        return String::new();
    }
    let gait = format!("{:?}", s.plant.gait).to_lowercase();
    format!(
        "; the {gait} gait starts the last legs' steps {} s after leg 0's",
        seconds(last)
    )
}

/// A real-time factor to two significant digits below 1 (0.012, not 0.0), one decimal above.
fn factor(f: f64) -> String {
    if f > 0.0 && f < 1.0 {
        let digits = (1 - f.log10().floor() as i32).clamp(1, 6) as usize;
        format!("{f:.digits$}")
    } else {
        format!("{f:.1}")
    }
}

/// The target and what "converged" means: the scenario's controller, or for a robot each
/// joint's (`[[joint_controller]]`, joint 0 = lift, 1 = swing).
fn print_targets(s: &Scenario, unit: &str) {
    let joints = s.joint_controllers();
    for (j, (name, c)) in joints.iter().enumerate() {
        let Some(line) = target_line(c, unit) else {
            continue;
        };
        if joints.len() > 1 {
            sayln!("  joint {j} ({name}) {line}");
        } else {
            sayln!("  {line}");
        }
    }
}

/// "target r = … at …; converged = …" for a controller that has a target.
fn target_line(c: &ControllerConfig, unit: &str) -> Option<String> {
    let r = c.reference()?;
    let at = match c.target().map(|t| t.reach) {
        Some(Reach::Switching { t_f_s, .. }) => format!(" at t_f = {} ms", t_f_s * 1e3),
        _ => String::new(),
    };
    Some(match c.sensing_off() {
        Some(o) => format!(
            "target r = {r} {unit}{at}; converged = error within {} {unit} for {} consecutive \
             measured iterations (then sensing turns off)",
            o.tolerance, o.hold_iterations
        ),
        None => format!("target r = {r} {unit}{at}"),
    })
}

/// One line per leg of a joint run.
fn print_legs(j: &serde_json::Value, unit: &str) {
    for l in j["legs"].as_array().into_iter().flatten() {
        let num = |k: &str| l[k].as_f64();
        let truth =
            num("final_error_true").map_or(String::new(), |e| format!(" (noise-free {e:.3e})"));
        let converged = l["iterations_to_converge"]
            .as_u64()
            .map_or("not converged".to_owned(), |k| {
                format!("converged at iteration {k}")
            });
        sayln!(
            "  leg {} {}: final error {:.3e} {unit} measured{truth}; {converged}",
            l["leg"],
            l["controller"].as_str().unwrap_or(""),
            num("final_error").unwrap_or(f64::NAN),
        );
    }
}

/// The robot's walk: speed, heading drift, cost of transport, convergence from the start
/// and after each disturbance.
fn print_robot(b: &serde_json::Value) {
    let num = |k: &str| b[k].as_f64().unwrap_or(f64::NAN);
    sayln!(
        "  robot ({} legs, {:.1} mg): speed {:.2} mm/s ({:.2} mm forward of {:.2} mm walked), \
         heading drift {:.2}°, cost of transport {}",
        b["legs"],
        num("mass_mg"),
        num("speed_mm_s"),
        num("forward_mm"),
        num("distance_mm"),
        num("heading_drift_deg"),
        b["cost_of_transport"]
            .as_f64()
            .map_or("-".to_owned(), |c| format!("{c:.3e}"))
    );
    sayln!("  {}", from_start_line(b));
    for d in b["disturbances"].as_array().into_iter().flatten() {
        let again = match d["reconverge_iterations"].as_u64() {
            Some(k) => format!(
                "every joint re-converged within {k} iterations ({} measurements)",
                d["reconverge_measurements"]
            ),
            None => format!(
                "not every joint re-converged: never {}",
                reconverge::unconverged(&joints_of(&d["joints"]))
            ),
        };
        sayln!(
            "  after {} at {} s: {again}",
            d["kind"].as_str().unwrap_or("?"),
            seconds(d["t_s"].as_f64().unwrap_or(f64::NAN))
        );
    }
}

/// The joints of a summary's `convergence` (or a disturbance's `joints`).
fn joints_of(v: &serde_json::Value) -> Vec<reconverge::JointConvergence> {
    serde_json::from_value(v.clone()).unwrap_or_default()
}

/// "joints converged from the start: …": the slowest joint's count, or the joints that
/// never converged.
fn from_start_line(b: &serde_json::Value) -> String {
    let joints = joints_of(&b["convergence"]);
    let converged = joints.iter().filter(|j| j.iterations.is_some()).count();
    let head = format!(
        "joints converged from the start: {converged} of {}",
        joints.len()
    );
    match b["converge_iterations"].as_u64() {
        Some(k) => format!(
            "{head}; the slowest after {k} iterations, {} measurements",
            b["converge_measurements"]
        ),
        None if joints.is_empty() => head,
        None => format!(
            "{head}; never converged: {}",
            reconverge::unconverged(&joints)
        ),
    }
}

/// A line naming the budget and the measured power when the run was over its power budget
/// (`power.budget.within_budget` false).
fn over_budget_line(p: &serde_json::Value) -> Option<String> {
    let b = &p["budget"];
    if b["within_budget"].as_bool() != Some(false) {
        return None;
    }
    let uw = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    Some(format!(
        "  over the power budget: {:.1} µW measured > {:.1} µW budget (monitor.budget_w), by \
         {:.1} µW",
        uw(&p["total_uW"]),
        uw(&b["budget_uW"]),
        -uw(&b["margin_uW"])
    ))
}

/// A simulation time as a short decimal (rendezvous fall on whole µs: 0.87, not
/// 0.8700000000000001).
fn seconds(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

/// `piezogait scenarios --show NAME`: the shipped scenario's TOML.
fn show(name: &str) -> Result<()> {
    let Some((_, text)) = shipped::ALL.iter().find(|(n, _)| *n == name) else {
        let names: Vec<&str> = shipped::ALL.iter().map(|(n, _)| *n).collect();
        anyhow::bail!(
            "--show {name:?}: no shipped scenario of that name; allowed: {}",
            names.join(", ")
        );
    };
    crate::say::say(&annotated(text)?);
    Ok(())
}

/// A shipped scenario's text with every key commented ([`reference::annotated`]).
pub fn annotated(text: &str) -> Result<String> {
    let table: toml::Table = toml::from_str(text)?;
    Ok(format!(
        "# Every key with its unit, default and allowed range; keys left at their default are\n\
         # commented out. Edit and run: piezogait run FILE.toml\n\n{}",
        reference::annotated(&table)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn joint(leg: usize, joint: usize, iterations: Option<u64>) -> serde_json::Value {
        json!({"leg": leg, "joint": joint, "from_iteration": 1, "iterations": iterations,
               "measurements": iterations})
    }

    /// Issue 25: "the slowest after - iterations" for joints that never converged.
    #[test]
    fn joints_that_never_converged_are_named_not_dashed() {
        let b = json!({
            "convergence": [joint(0, 0, Some(4)), joint(1, 1, None), joint(2, 0, Some(9))],
            "converge_iterations": null,
            "converge_measurements": null,
        });
        let line = from_start_line(&b);
        assert_eq!(
            line,
            "joints converged from the start: 2 of 3; never converged: leg 1 swing"
        );
        let b = json!({
            "convergence": [joint(0, 0, Some(4)), joint(0, 1, Some(9))],
            "converge_iterations": 9,
            "converge_measurements": 9,
        });
        assert_eq!(
            from_start_line(&b),
            "joints converged from the start: 2 of 2; the slowest after 9 iterations, 9 \
             measurements"
        );
    }

    /// Issue 25: a run over its power budget said nothing.
    #[test]
    fn a_run_over_its_budget_says_so_naming_both_powers() {
        let over = json!({"total_uW": 2290.4, "budget": {"budget_uW": 1000.0,
            "margin_uW": -1290.4, "within_budget": false}});
        let line = over_budget_line(&over).expect("a line");
        assert!(
            line.contains("2290.4 µW measured > 1000.0 µW budget (monitor.budget_w), by 1290.4"),
            "{line}"
        );
        let within = json!({"total_uW": 2.0, "budget": {"budget_uW": 1000.0,
            "margin_uW": 998.0, "within_budget": true}});
        assert_eq!(over_budget_line(&within), None);
    }
}
