//! The planning grid and its co-simulations: one validated scenario per setting (an HA sample
//! rate or an SAA switching-instant count), every setting run for every seed on the worker
//! pool, and what each run's energy ledger says.

use std::path::Path;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;
use crate::run::scenario::Scenario;

/// One setting of the grid.
#[derive(Debug, Clone)]
pub struct GridPoint {
    /// Sample rate (Hz) for HA, switching-instant count for SAA.
    pub value: f64,
    pub label: String,
    /// The scenario with the setting applied, validated.
    pub scenario: Scenario,
}

/// One seeded co-simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    pub seed: u64,
    pub iterations_to_converge: Option<u64>,
    pub energy_to_converge_uj: Option<f64>,
    pub horizon_energy_uj: f64,
    /// Cumulative total energy through each iteration (µJ).
    pub energy_through_iteration_uj: Vec<f64>,
}

/// SAA's initial instants for Q switches: spread evenly over [0.15, 0.85]·t_f, so every Q
/// starts from the same span of the motion (a choice; the dissertation gives only Q = 3).
pub fn saa_initial(q: usize, t_f: f64) -> Vec<f64> {
    if q == 1 {
        return vec![0.5 * t_f];
    }
    (0..q)
        .map(|i| t_f * (0.15 + 0.7 * i as f64 / (q - 1) as f64))
        .collect()
}

/// The HA grid: scenario `name` (a file or a shipped name) at each sample rate, optionally
/// driven at it; each validated (≥ 3 samples within t_N) before anything runs.
pub fn ha_points(
    name: &str,
    horizon: &str,
    rates_hz: &[f64],
    drive_at_sample_rate: bool,
) -> Result<Vec<GridPoint>> {
    rates_hz
        .iter()
        .map(|&hz| {
            let ts_ns = (1e9 / hz).round() as u64;
            let mut sets = vec![
                horizon.to_owned(),
                format!("controller.ha.sample_period_ns={ts_ns}"),
            ];
            if drive_at_sample_rate {
                sets.push(format!("controller.ha.f_d_hz={hz}"));
            }
            let s = crate::run::scenario::load(name, &sets)
                .with_context(|| format!("--rates-hz {hz}"))?;
            Ok(GridPoint {
                value: hz,
                label: format!("{hz} Hz"),
                scenario: s,
            })
        })
        .collect()
}

/// The SAA grid: scenario `name` (its t_f from `base`) starting from [`saa_initial`] for
/// each count.
pub fn saa_points(
    name: &str,
    base: &Scenario,
    horizon: &str,
    switches: &[usize],
) -> Result<Vec<GridPoint>> {
    switches
        .iter()
        .map(|&q| {
            let tau = saa_initial(q, base.controller.saa.t_f_s);
            let list: Vec<String> = tau.iter().map(|t| format!("{t:e}")).collect();
            let sets = vec![
                horizon.to_owned(),
                format!("controller.saa.tau_init_s=[{}]", list.join(", ")),
            ];
            let s = crate::run::scenario::load(name, &sets)
                .with_context(|| format!("--switches {q}"))?;
            // An odd count leaves the input on at t_f, where SAA turns it off.
            let toggles = q + q % 2;
            Ok(GridPoint {
                value: q as f64,
                label: format!("Q = {q} ({toggles} switches)"),
                scenario: s,
            })
        })
        .collect()
}

/// The plan's work items: item `i` is grid point `i / seeds` at seed `i % seeds + 1`, so
/// `0..grid.len() × seeds` is every (grid point, seed) in grid then seed order.
pub fn item(i: u64, seeds: u64) -> (usize, u64) {
    ((i / seeds) as usize, i % seeds + 1)
}

/// Runs the plan's `items` on `jobs` workers; their results in item order.
pub fn run_items(
    grid: &[GridPoint],
    seeds: u64,
    items: &[u64],
    jobs: usize,
    in_process: bool,
    scratch: &Path,
    bar: &ProgressBar,
) -> Result<Vec<SeedRun>> {
    let work: Vec<(usize, u64)> = items.iter().map(|&i| item(i, seeds)).collect();
    let outcomes = crate::pool::map(&work, jobs, bar, |&(g, seed)| {
        let dir = scratch.join(format!("{g}-{seed}"));
        one_run(&grid[g].scenario, seed, &dir, in_process)
            .map_err(|e| format!("{} seed {seed}: {e:#}", grid[g].label))
    });
    crate::pool::all_ok(outcomes, "co-simulations")
}

fn one_run(s: &Scenario, seed: u64, dir: &Path, in_process: bool) -> Result<SeedRun> {
    let opts = RunOptions::into_dir(dir.to_path_buf()).with_in_process(in_process);
    let r = run(&s.with_seed(seed)?, &opts)?;
    let series = crate::run::output::summary::energy_series(&r.dir);
    let _ = std::fs::remove_dir_all(dir);
    let leg = &r.summary["legs"][0];
    let curve: Vec<f64> = (series?.remove(&0))
        .context("power.csv has leg 0's energy")?
        .into_iter()
        .map(|(_, e)| e)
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
}
