//! `piezogait analyze energy`: energy planning (Figs 4.4–4.7, 4.11–4.15). Real
//! co-simulations over a grid of sample rates (HA) or switching-instant counts (SAA) measure
//! iterations and energy to convergence and the energy evolution after sensing turns off;
//! Chapter 4's estimators ([`analysis::rate_ha`], [`analysis::rate_saa`]) predict the
//! iterations for the same grid. The recommended setting is the measured minimum of energy
//! to convergence (the prediction's pick is reported next to it, never substituted).
//!
//! Energy comes from the monitor's ledger (`power.csv`, the energy at each iteration end, read
//! by `run::summary::energy_series`): actuator ½CV² per switch, switching drive, and sensing
//! P(T_s)·T_s per sample actually taken. "Energy to convergence" is the total through the iteration at which the controller
//! turned sensing off; "horizon energy" adds the open-loop replay up to `--iterations`.
//!
//! ```no_run
//! use piezogait::analyze::args::Planned;
//! use piezogait::analyze::energy::{EnergyArgs, analyze};
//!
//! let plan = analyze(&EnergyArgs {
//!     switches: vec![1, 2, 3],
//!     ..EnergyArgs::new(Planned::Saa)
//! })?;
//! if let Some(best) = plan.recommended() {
//!     println!("{}: {:?} µJ to converge", best.label, best.mean_energy_to_converge_uj);
//! }
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod grid;
pub mod output;
pub mod settings;
pub mod shard;

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use serde_json::json;

use crate::analyze::args::{Planned, sayln};
use crate::analyze::energy::grid::GridPoint;
use crate::analyze::energy::settings::{Predictor, Setting, argmin};
use crate::run::scenario::Scenario;
use crate::staging::Staging;

/// The flags of `piezogait analyze energy`.
#[derive(Debug, Args)]
#[command(
    after_help = "Each grid point is a full co-simulation per seed (threads by \
default, --processes for iceoryx2 processes; both give the same results). Writes energy.json, \
energy.png/.svg (energy and iterations to convergence per setting, measured and predicted) and \
energy-evolution.png/.svg (cumulative energy per iteration: the slope drops when sensing turns \
off).\n\nExamples:\n  piezogait analyze energy --controller ha --rates-hz 70,100,120,150,200\n  \
piezogait analyze energy --controller saa --switches 1,2,3,4,5,6 --seeds 10"
)]
pub struct EnergyArgs {
    /// Which controller to plan for.
    #[arg(long, value_enum, default_value = "ha")]
    pub controller: Planned,
    /// Scenario (default: ha-macro for HA, saa-mems for SAA).
    #[arg(long)]
    pub scenario: Option<String>,
    /// HA sample rates (Hz); each must leave ≥ 3 samples in the step duration t_N.
    /// Default (empty) 70,80,100,120,150,200,300. HA only.
    #[arg(long, value_delimiter = ',')]
    pub rates_hz: Vec<f64>,
    /// HA: drive the duty square wave at the sample rate (f_d = 1/T_s) instead of the
    /// scenario's f_d.
    #[arg(long)]
    pub drive_at_sample_rate: bool,
    /// SAA switching-instant counts Q (1..=12). Default (empty) 1,2,3,4,5,6. SAA only.
    #[arg(long, value_delimiter = ',')]
    pub switches: Vec<usize>,
    /// Seeded runs per setting (plant draw and noise change with the seed).
    #[arg(long, default_value_t = 4)]
    pub seeds: u64,
    /// Iterations per run (the planning horizon).
    #[arg(long, default_value_t = 100)]
    pub iterations: u64,
    /// Run the co-simulations as processes over iceoryx2 instead of threads.
    #[arg(long)]
    pub processes: bool,
    /// Runs at once (default: the number of cores).
    #[arg(long, value_parser = crate::analyze::args::jobs)]
    pub jobs: Option<usize>,
    /// Output directory (default out/analyze-energy-<controller>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard K of M (0 <= K < M) of the (setting, seed) runs, into
    /// OUT/shard-K-of-M/ (merge with `piezogait merge OUT`).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<crate::cluster::shard::ShardSpec>,
}

impl EnergyArgs {
    /// Planning for `controller` with the command line's defaults (both grids empty: the
    /// controller's default grid, [`DEFAULT_RATES_HZ`] or [`DEFAULT_SWITCHES`]).
    pub fn new(controller: Planned) -> Self {
        Self {
            controller,
            scenario: None,
            rates_hz: Vec::new(),
            drive_at_sample_rate: false,
            switches: Vec::new(),
            seeds: 4,
            iterations: 100,
            processes: false,
            jobs: None,
            out: None,
            shard: None,
        }
    }
}

/// The HA grid when `--rates-hz` is not given.
pub const DEFAULT_RATES_HZ: [f64; 7] = [70.0, 80.0, 100.0, 120.0, 150.0, 200.0, 300.0];
/// The SAA grid when `--switches` is not given.
pub const DEFAULT_SWITCHES: [usize; 6] = [1, 2, 3, 4, 5, 6];

/// The most co-simulated iterations one planning runs (settings × seeds × iterations).
pub const MAX_RUN_ITERATIONS: u64 = 20_000_000;

/// The planning result: every setting, measured and predicted (`energy.json`).
#[derive(Debug, Clone)]
pub struct EnergyReport {
    pub controller: Planned,
    /// The scenario as given (a file or a shipped name).
    pub scenario: String,
    /// The controller's convergence tolerance the predictions aim at.
    pub tolerance: f64,
    pub seeds: u64,
    pub iterations: u64,
    pub in_process: bool,
    /// One per grid point, in grid order.
    pub settings: Vec<Setting>,
}

/// A checked planning before it runs: the scenario, its grid and the tolerance.
pub struct EnergyPlan {
    /// The scenario as given (a file or a shipped name).
    pub name: String,
    pub base: Scenario,
    pub grid: Vec<GridPoint>,
    pub tol: f64,
}

impl EnergyPlan {
    /// Work items: every (grid point, seed), see [`grid::item`].
    pub fn items(&self, seeds: u64) -> u64 {
        self.grid.len() as u64 * seeds
    }
}

/// Validates the flags and builds the grid (nothing runs).
pub fn plan(a: &EnergyArgs) -> Result<EnergyPlan> {
    validate(a)?;
    let name = a
        .scenario
        .clone()
        .unwrap_or_else(|| default_scenario(a.controller).to_owned());
    let base = crate::run::scenario::load(&name, &[])?;
    check_kind(&base, a.controller)?;
    let horizon = format!("plant.iterations={}", a.iterations);
    let grid: Vec<GridPoint> = match a.controller {
        Planned::Ha => {
            let rates = if a.rates_hz.is_empty() {
                &DEFAULT_RATES_HZ[..]
            } else {
                &a.rates_hz
            };
            grid::ha_points(&name, &horizon, rates, a.drive_at_sample_rate)?
        }
        Planned::Saa => {
            let q = if a.switches.is_empty() {
                &DEFAULT_SWITCHES[..]
            } else {
                &a.switches
            };
            grid::saa_points(&name, &base, &horizon, q)?
        }
    };
    let tol = base.tolerance().unwrap_or(0.01);
    Ok(EnergyPlan {
        name,
        base,
        grid,
        tol,
    })
}

/// Runs the plan's `items` (all of them: `0..p.items(seeds)`); results in item order.
pub fn run_items(a: &EnergyArgs, p: &EnergyPlan, items: &[u64]) -> Result<Vec<grid::SeedRun>> {
    let bar = crate::progress::bar(items.len() as u64, "co-simulations");
    let scratch = crate::staging::scratch_dir("energy");
    let jobs = crate::pool::jobs(a.jobs);
    let runs = grid::run_items(&p.grid, a.seeds, items, jobs, !a.processes, &scratch, &bar);
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    runs
}

/// The report from every item's run, in item order (from one machine or merged shards).
pub fn report(a: &EnergyArgs, p: &EnergyPlan, runs: Vec<grid::SeedRun>) -> Result<EnergyReport> {
    let mut per: Vec<Vec<grid::SeedRun>> = vec![Vec::new(); p.grid.len()];
    for (i, r) in runs.into_iter().enumerate() {
        per[grid::item(i as u64, a.seeds).0].push(r);
    }
    let preset = p.base.plant.preset()?;
    let predictor = Predictor {
        controller: a.controller,
        preset: &preset,
        drive_at_sample_rate: a.drive_at_sample_rate,
        tol: p.tol,
    };
    Ok(EnergyReport {
        controller: a.controller,
        scenario: p.name.clone(),
        tolerance: p.tol,
        seeds: a.seeds,
        iterations: a.iterations,
        in_process: !a.processes,
        settings: predictor.settings(&p.grid, per),
    })
}

/// Validates the flags, runs the grid's co-simulations and predicts beside them.
pub fn analyze(a: &EnergyArgs) -> Result<EnergyReport> {
    let p = plan(a)?;
    let items: Vec<u64> = (0..p.items(a.seeds)).collect();
    let runs = run_items(a, &p, &items)?;
    report(a, &p, runs)
}

/// `piezogait analyze energy`: the plan printed and written into `--out`.
pub fn command(a: &EnergyArgs) -> Result<()> {
    validate(a)?;
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("analyze-energy-{}", a.controller.name()))
    });
    if let Some(spec) = a.shard {
        return shard::command(a, spec, &out);
    }
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&out)?;
    staging.refuse_foreign(&output::FILES)?;
    let report = analyze(a)?.json();
    output::write(&staging, &report)?;
    staging.commit()?;
    output::print_table(&report);
    sayln!("wrote {}/: {}", out.display(), output::FILES.join(", "));
    Ok(())
}

fn default_scenario(k: Planned) -> &'static str {
    match k {
        Planned::Ha => "ha-macro",
        Planned::Saa => "saa-mems",
    }
}

impl EnergyReport {
    /// The recommendation: the measured minimum of energy to convergence.
    pub fn recommended(&self) -> Option<&Setting> {
        argmin(&self.settings, |s| s.mean_energy_to_converge_uj)
    }

    /// `energy.json`: the settings, the recommendations and Chapter 4's pick.
    pub fn json(&self) -> serde_json::Value {
        let settings = &self.settings;
        let best = self.recommended();
        let best_horizon = argmin(settings, |s| Some(s.mean_horizon_energy_uj));
        let predicted = argmin(settings, |s| s.predicted_energy_to_converge_uj);
        let within = |s: Option<&Setting>| {
            let (p, b) = (
                s?.mean_energy_to_converge_uj?,
                best?.mean_energy_to_converge_uj?,
            );
            Some(p <= 1.05 * b)
        };
        json!({
            "controller": self.controller,
            "scenario": self.scenario,
            "tolerance": self.tolerance,
            "seeds": self.seeds,
            "iterations": self.iterations,
            "mode": if self.in_process { "in-process" } else { "multi-process" },
            "recommended": best.map(|s| json!({
                "value": s.value, "label": s.label,
                "energy_to_converge_uj": s.mean_energy_to_converge_uj,
                "iterations_to_converge": s.mean_iterations_to_converge,
            })),
            "recommended_for_horizon": best_horizon.map(|s| json!({
                "value": s.value, "label": s.label, "horizon_energy_uj": s.mean_horizon_energy_uj,
            })),
            "predicted_pick": predicted.map(|s| json!({
                "value": s.value, "label": s.label,
                "predicted_energy_to_converge_uj": s.predicted_energy_to_converge_uj,
                "measured_energy_to_converge_uj": s.mean_energy_to_converge_uj,
                "within_5_percent_of_measured_minimum": within(Some(s)),
            })),
            "dissertation": match self.controller {
                Planned::Ha => "≈ 150 Hz sampling minimises total energy (Figs 4.4–4.7)",
                Planned::Saa => "2 switching instants minimise total energy (Figs 4.11–4.15)",
            },
            "settings": settings,
        })
    }
}

fn validate(a: &EnergyArgs) -> Result<()> {
    if a.seeds == 0 || a.seeds > 1000 {
        bail!("--seeds {}: allowed 1..=1000", a.seeds);
    }
    if a.iterations < 2 || a.iterations > 100_000 {
        bail!("--iterations {}: allowed 2..=100000", a.iterations);
    }
    // Every run's energy per iteration is kept for the plots: bound runs × iterations
    // (160 MB of them at the bound, hours of co-simulation before that).
    let settings = match a.controller {
        Planned::Ha => a.rates_hz.len().max(DEFAULT_RATES_HZ.len()),
        Planned::Saa => a.switches.len().max(DEFAULT_SWITCHES.len()),
    } as u64;
    if settings * a.seeds * a.iterations > MAX_RUN_ITERATIONS {
        bail!(
            "--seeds {} × {settings} settings × --iterations {}: allowed at most \
             {MAX_RUN_ITERATIONS} iterations in all",
            a.seeds,
            a.iterations
        );
    }
    match a.controller {
        Planned::Ha if !a.switches.is_empty() => {
            bail!("--switches: for --controller saa only; HA plans over --rates-hz")
        }
        Planned::Saa if !a.rates_hz.is_empty() => {
            bail!("--rates-hz: for --controller ha only; SAA plans over --switches")
        }
        Planned::Saa if a.drive_at_sample_rate => {
            bail!("--drive-at-sample-rate: for --controller ha only")
        }
        Planned::Ha => {
            if let Some(r) = a
                .rates_hz
                .iter()
                .find(|r| !(r.is_finite() && (1.0..=100_000.0).contains(*r)))
            {
                bail!("--rates-hz {r}: allowed finite rates in [1, 100000] Hz");
            }
        }
        Planned::Saa => {
            if let Some(q) = a.switches.iter().find(|q| !(1..=12).contains(*q)) {
                bail!("--switches {q}: allowed 1..=12 switching instants");
            }
        }
    }
    Ok(())
}

fn check_kind(s: &Scenario, k: Planned) -> Result<()> {
    let want = k.name();
    if s.controller_kind() != want || s.plant.is_robot() {
        bail!(
            "--scenario {}: a single-joint {want} scenario is needed (its controller is {})",
            s.name,
            s.controller_kind()
        );
    }
    Ok(())
}
