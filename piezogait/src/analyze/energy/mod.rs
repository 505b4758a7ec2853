//! `piezogait analyze energy`: energy planning (Figs 4.4–4.7, 4.11–4.15). Real
//! co-simulations over a grid of sample rates (HA) or switching-instant counts (SAA) measure
//! iterations and energy to convergence and the energy evolution after sensing turns off;
//! Chapter 4's estimators ([`analysis::rate_ha`], [`analysis::rate_saa`]) predict the
//! iterations for the same grid. The recommended setting is the measured minimum of energy
//! to convergence (the prediction's pick is reported next to it, never substituted).
//!
//! Energy comes from the monitor's ledger (`power.legs[].energy_through_iteration_uj`):
//! actuator ½CV² per switch, switching drive, and sensing P(T_s)·T_s per sample actually
//! taken. "Energy to convergence" is the total through the iteration at which the controller
//! turned sensing off; "horizon energy" adds the open-loop replay up to `--iterations`.

/// Prints a line; a closed stdout (`| head`) is not an error worth a panic.
macro_rules! out {
    ($($t:tt)*) => {
        crate::analyze::args::say(&format!("{}\n", format_args!($($t)*)))
    };
}

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;

use crate::plot::lines::{Chart, Series, write_pair};
use crate::run::scenario::Scenario;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planned {
    /// HA (§3.3) over sample rates (`--rates-hz`).
    Ha,
    /// SAA (§3.4) over switching-instant counts (`--switches`).
    Saa,
}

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
    controller: Planned,
    /// Scenario (default: ha-macro for HA, saa-mems for SAA).
    #[arg(long)]
    scenario: Option<String>,
    /// HA sample rates (Hz); each must leave ≥ 3 samples in the step duration t_N.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "70,80,100,120,150,200,300"
    )]
    rates_hz: Vec<f64>,
    /// HA: drive the duty square wave at the sample rate (f_d = 1/T_s) instead of the
    /// scenario's f_d.
    #[arg(long)]
    drive_at_sample_rate: bool,
    /// SAA switching-instant counts Q (1..=12).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    switches: Vec<usize>,
    /// Seeded runs per setting (plant draw and noise change with the seed).
    #[arg(long, default_value_t = 4)]
    seeds: u64,
    /// Iterations per run (the planning horizon).
    #[arg(long, default_value_t = 100)]
    iterations: u64,
    /// Run the co-simulations as processes over iceoryx2 instead of threads.
    #[arg(long)]
    processes: bool,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory (default out/analyze-energy-<controller>).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One seeded co-simulation.
#[derive(Debug, Clone, Serialize)]
struct SeedRun {
    seed: u64,
    iterations_to_converge: Option<u64>,
    energy_to_converge_uj: Option<f64>,
    horizon_energy_uj: f64,
    /// Cumulative total energy through each iteration (µJ).
    energy_through_iteration_uj: Vec<f64>,
}

/// One grid point.
#[derive(Debug, Clone, Serialize)]
struct Setting {
    /// Sample rate (Hz) for HA, switching-instant count for SAA.
    value: f64,
    label: String,
    runs: Vec<SeedRun>,
    fraction_converged: f64,
    /// Means over the seeds that converged.
    mean_iterations_to_converge: Option<f64>,
    mean_energy_to_converge_uj: Option<f64>,
    mean_horizon_energy_uj: f64,
    /// Energy of one iteration before / after sensing turned off (µJ, first seed).
    energy_per_adapting_iteration_uj: Option<f64>,
    energy_per_replay_iteration_uj: Option<f64>,
    /// Chapter 4's predicted iterations to the tolerance (None: the estimate never gets there
    /// within 1000 iterations), with the estimator's default (dimensionally consistent)
    /// reading of (4.14).
    predicted_iterations: Option<u64>,
    /// HA: the same with (4.14) as printed (the t_n factor kept, exact first error); HA's
    /// energy prediction uses this one.
    predicted_iterations_as_printed: Option<u64>,
    predicted_energy_to_converge_uj: Option<f64>,
}

pub fn run(a: &EnergyArgs) -> Result<()> {
    validate(a)?;
    let name = a.scenario.clone().unwrap_or_else(|| {
        match a.controller {
            Planned::Ha => "ha-macro",
            Planned::Saa => "saa-mems",
        }
        .to_owned()
    });
    let base = crate::run::shipped::load(&name, &[])?;
    check_kind(&base, a.controller)?;
    let grid = grid(a, &name, &base)?;
    let tol = base.tolerance().unwrap_or(0.01);
    let jobs_total = grid.len() * a.seeds as usize;
    let bar = crate::progress::bar(jobs_total as u64, "co-simulations");
    let scratch = std::env::temp_dir().join(format!("piezogait-energy-{}", std::process::id()));
    let runs = run_grid(a, &grid, &scratch, &bar)?;
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    let preset = base.plant.preset()?;
    let mut settings = Vec::new();
    for ((value, label, s), seeds) in grid.iter().zip(runs) {
        let reading = analysis::rate::Reading::Consistent;
        let predicted = predict(
            a.controller,
            &preset,
            s,
            *value,
            a.drive_at_sample_rate,
            tol,
            reading,
        );
        let mut st = setting(*value, label.clone(), seeds, predicted);
        if a.controller == Planned::Ha {
            // The consistent reading of (4.14) never reaches a small error for HA (see
            // analysis::rate_ha), so the energy prediction uses the printed one.
            let printed = analysis::rate::Reading::AsPrinted;
            let k = predict(
                a.controller,
                &preset,
                s,
                *value,
                a.drive_at_sample_rate,
                tol,
                printed,
            );
            st.predicted_iterations_as_printed = k;
            st.predicted_energy_to_converge_uj = k
                .zip(st.energy_per_adapting_iteration_uj)
                .map(|(k, e)| k as f64 * e);
        }
        settings.push(st);
    }
    let report = report(a, &name, tol, settings);
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("analyze-energy-{}", kind_name(a.controller)))
    });
    write(&out, &report)?;
    print_table(&report);
    out!("wrote {}", out.join("energy.json").display());
    Ok(())
}

fn kind_name(k: Planned) -> &'static str {
    match k {
        Planned::Ha => "ha",
        Planned::Saa => "saa",
    }
}

fn validate(a: &EnergyArgs) -> Result<()> {
    if a.seeds == 0 || a.seeds > 1000 {
        bail!("--seeds {}: allowed 1..=1000", a.seeds);
    }
    if a.iterations < 2 || a.iterations > 100_000 {
        bail!("--iterations {}: allowed 2..=100000", a.iterations);
    }
    match a.controller {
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
    let want = kind_name(k);
    if s.controller_kind() != want || s.plant.is_robot() {
        bail!(
            "--scenario {}: a single-joint {want} scenario is needed (its controller is {})",
            s.name,
            s.controller_kind()
        );
    }
    Ok(())
}

/// SAA's initial instants for Q switches: spread evenly over [0.15, 0.85]·t_f, so every Q
/// starts from the same span of the motion (a choice; the dissertation gives only Q = 3).
fn saa_initial(q: usize, t_f: f64) -> Vec<f64> {
    if q == 1 {
        return vec![0.5 * t_f];
    }
    (0..q)
        .map(|i| t_f * (0.15 + 0.7 * i as f64 / (q - 1) as f64))
        .collect()
}

/// (value, label, scenario overrides) per grid point.
/// (value, label, validated scenario) per grid point. `name` is what the user gave (a file
/// or a shipped name), `base` its scenario.
fn grid(a: &EnergyArgs, name: &str, base: &Scenario) -> Result<Vec<(f64, String, Scenario)>> {
    let horizon = format!("plant.iterations={}", a.iterations);
    match a.controller {
        Planned::Ha => a
            .rates_hz
            .iter()
            .map(|&hz| {
                let ts_ns = (1e9 / hz).round() as u64;
                let mut sets = vec![
                    horizon.clone(),
                    format!("controller.ha.sample_period_ns={ts_ns}"),
                ];
                if a.drive_at_sample_rate {
                    sets.push(format!("controller.ha.f_d_hz={hz}"));
                }
                // Validates (≥ 3 samples within t_N) before anything runs.
                let s = crate::run::shipped::load(name, &sets)
                    .with_context(|| format!("--rates-hz {hz}"))?;
                Ok((hz, format!("{hz} Hz"), s))
            })
            .collect(),
        Planned::Saa => a
            .switches
            .iter()
            .map(|&q| {
                let tau = saa_initial(q, base.controller.saa.t_f_s);
                let list: Vec<String> = tau.iter().map(|t| format!("{t:e}")).collect();
                let sets = vec![
                    horizon.clone(),
                    format!("controller.saa.tau_init_s=[{}]", list.join(", ")),
                ];
                let s = crate::run::shipped::load(name, &sets)
                    .with_context(|| format!("--switches {q}"))?;
                // An odd count leaves the input on at t_f, where SAA turns it off.
                let toggles = q + q % 2;
                Ok((q as f64, format!("Q = {q} ({toggles} switches)"), s))
            })
            .collect(),
    }
}

/// Runs every (grid point, seed), `jobs` at a time; results per grid point in seed order.
fn run_grid(
    a: &EnergyArgs,
    grid: &[(f64, String, Scenario)],
    scratch: &Path,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<Vec<SeedRun>>> {
    let work: Vec<(usize, u64)> = (0..grid.len())
        .flat_map(|g| (0..a.seeds).map(move |s| (g, s + 1)))
        .collect();
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
        .max(1);
    let next = AtomicUsize::new(0);
    let done = Mutex::new(Vec::new());
    let failed = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                while let Some(&(g, seed)) = work.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let dir = scratch.join(format!("{g}-{seed}"));
                    match one_run(a, &grid[g].2, seed, &dir) {
                        Ok(r) => done.lock().unwrap().push((g, r)),
                        Err(e) => failed
                            .lock()
                            .unwrap()
                            .push(format!("{} seed {seed}: {e:#}", grid[g].1)),
                    }
                    bar.inc(1);
                }
            });
        }
    });
    let failed = failed.into_inner().unwrap();
    if !failed.is_empty() {
        bail!(
            "{} co-simulations failed:\n{}",
            failed.len(),
            failed.join("\n")
        );
    }
    let mut per: Vec<Vec<SeedRun>> = vec![Vec::new(); grid.len()];
    for (g, r) in done.into_inner().unwrap() {
        per[g].push(r);
    }
    for p in &mut per {
        p.sort_by_key(|r| r.seed);
    }
    Ok(per)
}

fn one_run(a: &EnergyArgs, s: &Scenario, seed: u64, dir: &Path) -> Result<SeedRun> {
    let r = crate::analyze::cosimulate(&s.with_seed(seed)?, dir, !a.processes)?;
    let _ = std::fs::remove_dir_all(dir);
    let leg = &r.summary["legs"][0];
    let curve: Vec<f64> = r.summary["power"]["legs"][0]["energy_through_iteration_uj"]
        .as_array()
        .context("summary has power.legs[0].energy_through_iteration_uj")?
        .iter()
        .map(|e| e["total"].as_f64().unwrap_or(f64::NAN))
        .collect();
    let k = leg["iterations_to_converge"].as_u64();
    Ok(SeedRun {
        seed,
        iterations_to_converge: k,
        energy_to_converge_uj: k.and_then(|k| curve.get(k as usize - 1).copied()),
        horizon_energy_uj: curve.last().copied().unwrap_or(f64::NAN),
        energy_through_iteration_uj: curve,
    })
}

/// Chapter 4's prediction of iterations to `tol` for one grid point.
fn predict(
    k: Planned,
    preset: &models::joint::JointPreset,
    s: &Scenario,
    value: f64,
    drive_at_sample_rate: bool,
    tol: f64,
    reading: analysis::rate::Reading,
) -> Option<u64> {
    match k {
        Planned::Ha => {
            let mut cfg = analysis::rate_ha::HaRateConfig::new(s.controller.ha.clone());
            cfg.iterations = 1000;
            cfg.reading = reading;
            if reading == analysis::rate::Reading::AsPrinted {
                cfg.initial = analysis::rate_ha::HaInitial::Exact;
            }
            let ts = 1.0 / value;
            analysis::rate_ha::ha_iterations_to_target(preset, &cfg, ts, drive_at_sample_rate, tol)
                .ok()
                .flatten()
        }
        Planned::Saa => {
            let cfg = analysis::rate_saa::SaaRateConfig::new(s.controller.saa.clone());
            analysis::rate_saa::saa_iterations_to_target(preset, &cfg, value as usize, tol)
                .ok()
                .flatten()
        }
    }
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| s / n as f64)
}

fn setting(value: f64, label: String, runs: Vec<SeedRun>, predicted: Option<u64>) -> Setting {
    let converged: Vec<&SeedRun> = runs
        .iter()
        .filter(|r| r.iterations_to_converge.is_some())
        .collect();
    let first = runs.first();
    let per_iter = |range: std::ops::Range<usize>| {
        let c = &first?.energy_through_iteration_uj;
        let (a, b) = (range.start, range.end.min(c.len()));
        (b > a + 1).then(|| (c[b - 1] - c[a]) / (b - a - 1) as f64)
    };
    let k0 = first
        .and_then(|r| r.iterations_to_converge)
        .map(|k| k as usize);
    let adapting = k0
        .and_then(|k| if k >= 2 { per_iter(0..k) } else { None })
        .or_else(|| first.and_then(|r| r.energy_through_iteration_uj.first().copied()));
    let replay = k0.and_then(|k| per_iter(k..usize::MAX));
    Setting {
        value,
        label,
        fraction_converged: converged.len() as f64 / runs.len().max(1) as f64,
        mean_iterations_to_converge: mean(
            converged
                .iter()
                .filter_map(|r| r.iterations_to_converge.map(|k| k as f64)),
        ),
        mean_energy_to_converge_uj: if converged.len() == runs.len() {
            mean(converged.iter().filter_map(|r| r.energy_to_converge_uj))
        } else {
            None
        },
        mean_horizon_energy_uj: mean(runs.iter().map(|r| r.horizon_energy_uj)).unwrap_or(f64::NAN),
        energy_per_adapting_iteration_uj: adapting,
        energy_per_replay_iteration_uj: replay,
        predicted_iterations: predicted,
        predicted_iterations_as_printed: None,
        predicted_energy_to_converge_uj: predicted.zip(adapting).map(|(k, e)| k as f64 * e),
        runs,
    }
}

fn argmin(settings: &[Setting], f: impl Fn(&Setting) -> Option<f64>) -> Option<&Setting> {
    settings
        .iter()
        .filter_map(|s| f(s).filter(|v| v.is_finite()).map(|v| (s, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, _)| s)
}

fn report(a: &EnergyArgs, name: &str, tol: f64, settings: Vec<Setting>) -> serde_json::Value {
    let best = argmin(&settings, |s| s.mean_energy_to_converge_uj);
    let best_horizon = argmin(&settings, |s| Some(s.mean_horizon_energy_uj));
    let predicted = argmin(&settings, |s| s.predicted_energy_to_converge_uj);
    let within = |s: Option<&Setting>| {
        let (p, b) = (
            s?.mean_energy_to_converge_uj?,
            best?.mean_energy_to_converge_uj?,
        );
        Some(p <= 1.05 * b)
    };
    serde_json::json!({
        "controller": a.controller,
        "scenario": name,
        "tolerance": tol,
        "seeds": a.seeds,
        "iterations": a.iterations,
        "mode": if a.processes { "multi-process" } else { "in-process" },
        "recommended": best.map(|s| serde_json::json!({
            "value": s.value, "label": s.label,
            "energy_to_converge_uj": s.mean_energy_to_converge_uj,
            "iterations_to_converge": s.mean_iterations_to_converge,
        })),
        "recommended_for_horizon": best_horizon.map(|s| serde_json::json!({
            "value": s.value, "label": s.label, "horizon_energy_uj": s.mean_horizon_energy_uj,
        })),
        "predicted_pick": predicted.map(|s| serde_json::json!({
            "value": s.value, "label": s.label,
            "predicted_energy_to_converge_uj": s.predicted_energy_to_converge_uj,
            "measured_energy_to_converge_uj": s.mean_energy_to_converge_uj,
            "within_5_percent_of_measured_minimum": within(Some(s)),
        })),
        "dissertation": match a.controller {
            Planned::Ha => "≈ 150 Hz sampling minimises total energy (Figs 4.4–4.7)",
            Planned::Saa => "2 switching instants minimise total energy (Figs 4.11–4.15)",
        },
        "settings": settings,
    })
}

fn write(out: &Path, report: &serde_json::Value) -> Result<()> {
    let mut staged = crate::staging::Staged::new(out)?;
    staged.write("energy.json", &serde_json::to_vec_pretty(report)?)?;
    plots(&mut staged, report)?;
    staged.commit()?;
    Ok(())
}

fn plots(staged: &mut crate::staging::Staged, r: &serde_json::Value) -> Result<()> {
    let settings = r["settings"].as_array().cloned().unwrap_or_default();
    let ha = r["controller"] == "ha";
    let x_desc = if ha {
        "sample rate (Hz)"
    } else {
        "switching instants Q"
    };
    let col = |key: &str| -> Vec<(f64, f64)> {
        settings
            .iter()
            .filter_map(|s| Some((s["value"].as_f64()?, s[key].as_f64()?)))
            .collect()
    };
    let series = vec![
        Series {
            label: "measured energy to converge (µJ)".into(),
            points: col("mean_energy_to_converge_uj"),
            markers: false,
        },
        Series {
            label: "predicted (Chapter 4 iterations × energy per iteration)".into(),
            points: col("predicted_energy_to_converge_uj"),
            markers: true,
        },
        Series {
            label: "measured energy over the horizon (µJ)".into(),
            points: col("mean_horizon_energy_uj"),
            markers: false,
        },
    ];
    let title = format!("energy to converge vs {x_desc}");
    let chart = Chart {
        title: &title,
        x_desc,
        y_desc: "µJ (log)",
        log_y: true,
    };
    let (png, svg) = (staged.path("energy.png"), staged.path("energy.svg"));
    write_pair(&png, &svg, &chart, &series)?;
    let evolution: Vec<Series> = settings
        .iter()
        .map(|s| Series {
            label: s["label"].as_str().unwrap_or("").to_owned(),
            points: s["runs"][0]["energy_through_iteration_uj"]
                .as_array()
                .map(|c| {
                    c.iter()
                        .enumerate()
                        .filter_map(|(i, e)| Some(((i + 1) as f64, e.as_f64()?)))
                        .collect()
                })
                .unwrap_or_default(),
            markers: false,
        })
        .collect();
    let chart = Chart {
        title: "cumulative energy per iteration (first seed): the slope drops when sensing turns off",
        x_desc: "iteration",
        y_desc: "µJ",
        log_y: false,
    };
    let png = staged.path("energy-evolution.png");
    let svg = staged.path("energy-evolution.svg");
    write_pair(&png, &svg, &chart, &evolution)
}

fn print_table(r: &serde_json::Value) {
    out!(
        "| setting | converged | iterations (measured) | iterations (predicted; as printed) | energy to converge µJ | predicted µJ | horizon µJ | µJ/iteration adapting → replay |"
    );
    out!("|---|---|---|---|---|---|---|---|");
    let f = |v: &serde_json::Value| v.as_f64().map_or("–".into(), |x| format!("{x:.1}"));
    for s in r["settings"].as_array().into_iter().flatten() {
        out!(
            "| {} | {:.0}% | {} | {} | {} | {} | {} | {} → {} |",
            s["label"].as_str().unwrap_or(""),
            s["fraction_converged"].as_f64().unwrap_or(0.0) * 100.0,
            f(&s["mean_iterations_to_converge"]),
            predicted_text(s),
            f(&s["mean_energy_to_converge_uj"]),
            f(&s["predicted_energy_to_converge_uj"]),
            f(&s["mean_horizon_energy_uj"]),
            f(&s["energy_per_adapting_iteration_uj"]),
            f(&s["energy_per_replay_iteration_uj"]),
        );
    }
    let pick = |k: &str| r[k]["label"].as_str().unwrap_or("none").to_owned();
    out!(
        "recommended (measured minimum of energy to convergence): {}; over the horizon: {}; Chapter 4's pick: {} (dissertation: {})",
        pick("recommended"),
        pick("recommended_for_horizon"),
        pick("predicted_pick"),
        r["dissertation"].as_str().unwrap_or("")
    );
}

fn predicted_text(s: &serde_json::Value) -> String {
    let k = |v: &serde_json::Value| v.as_u64().map_or("never".into(), |k| k.to_string());
    match &s["predicted_iterations_as_printed"] {
        serde_json::Value::Null => k(&s["predicted_iterations"]),
        p => format!("{}; {}", k(&s["predicted_iterations"]), k(p)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saa_initial_instants_span_the_motion() {
        let t = saa_initial(3, 2e-3);
        assert!(
            (t[0] - 0.3e-3).abs() < 1e-12 && (t[2] - 1.7e-3).abs() < 1e-12,
            "{t:?}"
        );
        assert_eq!(saa_initial(5, 2e-3).len(), 5);
        assert!(saa_initial(2, 2e-3).windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn the_recommendation_is_the_measured_minimum() {
        let run = |k: u64, e: f64| SeedRun {
            seed: 1,
            iterations_to_converge: Some(k),
            energy_to_converge_uj: Some(e),
            horizon_energy_uj: 2.0 * e,
            energy_through_iteration_uj: (1..=10).map(|i| i as f64 * e / k as f64).collect(),
        };
        let s = vec![
            setting(60.0, "60 Hz".into(), vec![run(5, 50.0)], Some(3)),
            setting(120.0, "120 Hz".into(), vec![run(4, 30.0)], Some(30)),
        ];
        let best = argmin(&s, |s| s.mean_energy_to_converge_uj).unwrap();
        assert_eq!(best.label, "120 Hz");
        let predicted = argmin(&s, |s| s.predicted_energy_to_converge_uj).unwrap();
        assert_eq!(predicted.label, "60 Hz");
    }
}
