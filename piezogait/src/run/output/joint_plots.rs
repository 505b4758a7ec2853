//! The response plot of a joint run (`response.png/.svg`, next to `summary.json`): leg 0's
//! first iteration and its last measured one, each as the true joint's y(t) under the
//! switching instants the plant applied in that iteration (the run's own member of the
//! uncertainty family, drawn again from the run seed exactly as the plant drew it, custom
//! models included), with the plant's noise-free output and the noisy measurement at every
//! sample it took, the switching instants of the last one, the target and the tolerance band.

use std::io::BufRead;
use std::path::Path;

use anyhow::{Context, Result};
use models::joint::{TruePlant, simulate_on_off};

use crate::csv_columns::{Header, numbers};
use crate::plot::lines::{LineChart, Series};
use crate::run::launch::hosts::{RunOptions, hosts};
use crate::run::scenario::Scenario;

/// One iteration of leg 0, joint 0: its index, switching instants (s from its start, with
/// the level each switches to) and samples (s from its start, truth, measured).
#[derive(Default)]
struct Iteration {
    k: u64,
    edges: Vec<(f64, bool)>,
    samples: Vec<(f64, f64, f64)>,
}

/// Writes `response.png/.svg` into `dir` for an on-off joint run; nothing for a run
/// without switching edges (LQG's analog drive) or whose preset `probe` cannot model.
pub fn write(dir: &Path, s: &Scenario) -> Result<()> {
    let period = s.plant.step_period_s;
    let iteration_of = |t: f64| (t / period).floor().max(0.0) as u64;
    // (time s, truth, measured) of leg 0, joint 0 at every sample.
    let text = std::fs::read_to_string(dir.join("samples.csv")).context("reading samples.csv")?;
    let h = Header::of(&text);
    let file = "samples.csv";
    let [c_t, c_leg, c_joint] = h.require_all(file, ["time_s", "leg", "joint_index"])?;
    let (c_truth, c_meas) = (
        h.require_output(file, "truth_")?,
        h.require_output(file, "measured_")?,
    );
    let mut measured = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let r = numbers(line, [c_t, c_leg, c_joint, c_truth, c_meas])
            .with_context(|| format!("{file} line {}", n + 1))?;
        if r[1] == 0.0 && r[2] == 0.0 {
            measured.push((r[0], r[3], r[4]));
        }
    }
    let Some(last) = measured.last().map(|r| iteration_of(r.0)) else {
        return Ok(());
    };
    let mut its = vec![Iteration::default()];
    if last > 0 {
        its.push(Iteration {
            k: last,
            ..Default::default()
        });
    }
    for &(t, truth, meas) in &measured {
        let k = iteration_of(t);
        if let Some(it) = its.iter_mut().find(|it| it.k == k) {
            it.samples.push((t - k as f64 * period, truth, meas));
        }
    }
    // edges.csv can be long (PWM): streamed, keeping only the two iterations.
    let file = "edges.csv";
    let f = std::fs::File::open(dir.join(file)).context("edges.csv")?;
    let mut lines = std::io::BufReader::new(f).lines();
    let first = lines.next().transpose()?.unwrap_or_default();
    let cols = Header::of(&first).require_all(file, ["time_s", "leg", "joint_index", "level"])?;
    for (n, line) in lines.enumerate() {
        let r = numbers(&line?, cols).with_context(|| format!("{file} line {}", n + 2))?;
        if r[1] != 0.0 || r[2] != 0.0 {
            continue;
        }
        let k = iteration_of(r[0]);
        if let Some(it) = its.iter_mut().find(|it| it.k == k) {
            it.edges.push((r[0] - k as f64 * period, r[3] != 0.0));
        }
    }
    if its.iter().all(|it| it.edges.is_empty()) {
        return Ok(());
    }
    let horizon = its
        .iter()
        .flat_map(|it| {
            it.samples
                .iter()
                .map(|p| p.0)
                .chain(it.edges.iter().map(|e| e.0))
        })
        .fold(0.0_f64, f64::max)
        * 1.15;
    let (unit, axis) = match s.output_unit() {
        ipc_types::columns::OutputUnit::Rad => (" rad", "y (rad)"),
        ipc_types::columns::OutputUnit::Normalised => ("", "y (normalised output)"),
    };
    let h = hosts(
        s,
        "response",
        &RunOptions::into_dir(std::path::PathBuf::new()),
    );
    let plants = plant_proc::host::build_plants(&s.plant, &h.plant.run)
        .context("drawing the run's true plants")?;
    let Some(plant) = plants.first() else {
        return Ok(());
    };
    let mut series = Vec::new();
    for it in &its {
        series.extend(iteration_series(plant, it, horizon));
    }
    let mut hlines = Vec::new();
    if let Some(r) = s.reference() {
        hlines.push((format!("target r = {r}{unit}"), r));
        if let Some(tol) = s.tolerance() {
            hlines.push((format!("r ± {tol} (tolerance)"), r + tol));
            hlines.push((String::new(), r - tol));
        }
    }
    let vlines = (its.iter().last().into_iter())
        .flat_map(|it| &it.edges)
        .map(|e| (format!("switching, iteration {}", last + 1), e.0 * 1e3))
        .collect();
    let chart = LineChart::new(
        format!("{}: joint response, leg 0", s.name),
        "time from the iteration's start (ms)",
        axis,
        series,
    )
    .with_hlines(hlines)
    .with_vlines(vlines);
    crate::plot::write(&chart, dir, "response")
}

/// The true joint's y(t) under one iteration's schedule, and its samples (truth and
/// measured).
fn iteration_series(plant: &TruePlant, it: &Iteration, horizon: f64) -> Vec<Series> {
    let n = 400;
    let grid: Vec<f64> = (1..=n).map(|i| horizon * i as f64 / n as f64).collect();
    let instants: Vec<f64> = it.edges.iter().map(|e| e.0).collect();
    // Before its first switch the input holds the level that switch leaves.
    let initial_on = it.edges.first().is_some_and(|e| !e.1);
    let y = simulate_on_off(plant, initial_on, &instants, &grid);
    let label = if it.k == 0 {
        "iteration 1".to_owned()
    } else {
        format!("iteration {} (last measured)", it.k + 1)
    };
    let ms = |t: f64| t * 1e3;
    vec![
        Series::line(
            format!("{label}: y(t)"),
            grid.iter().zip(&y).map(|(&t, &v)| (ms(t), v)).collect(),
        ),
        Series::markers(
            format!("{label}: true y at samples"),
            it.samples.iter().map(|p| (ms(p.0), p.1)).collect(),
        ),
        Series::markers(
            format!("{label}: measured"),
            it.samples.iter().map(|p| (ms(p.0), p.2)).collect(),
        ),
    ]
}
