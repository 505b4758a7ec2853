//! The plan of `piezogait compare`, its three co-simulations and the table's files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use ipc_types::columns::OutputUnit;

pub use crate::analyze::compare::row::Row;
use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;
use crate::run::scenario::overrides::refuse_owned;
use crate::staging::Staging;

/// Which table.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Case {
    /// Table 5.1: macro-testbed (3.31), LQG vs PWM (5 kHz) vs HA, energy through 20 motions.
    MacroTestbed,
    /// Table 5.2: mems-leg (3.58), LQG vs PWM (37 kHz) vs SAA, energy through 100 motions.
    MemsLeg,
}

/// The flags of `piezogait compare`.
#[derive(Debug, Args)]
#[command(
    after_help = "Writes compare-<case>.json, .csv, .md, and a bar chart (.png, .svg) \
into --out. Sensing power counts only while a controller samples: LQG and PWM replay their \
first iteration open-loop afterwards, HA and SAA stop sampling once converged (§5.1).\n\n\
With --shard K/M only the Kth of the three co-simulations (LQG, PWM, then HA or SAA) runs, \
into OUT/shard-K-of-M/; `piezogait merge OUT` writes the same files.\n\n\
Examples:\n  piezogait compare mems-leg\n  piezogait compare macro-testbed --set run.seed=3 --out out/compare-seed3\n  \
The same in 3 shards, then merged:\n  for k in 0 1 2; do piezogait compare mems-leg --shard $k/3 \
--out out/c; done; piezogait merge out/c"
)]
pub struct CompareArgs {
    /// Which table to reproduce: macro-testbed (Table 5.1) or mems-leg (Table 5.2).
    #[arg(value_enum)]
    pub case: Case,
    /// Output directory (default out/compare).
    #[arg(long, value_name = "DIR", default_value = "out/compare")]
    pub out: PathBuf,
    /// Scenario overrides applied to all three runs (e.g. run.seed=3).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Co-simulations at once (default: the number of cores).
    #[arg(long, value_parser = crate::analyze::args::jobs)]
    pub jobs: Option<usize>,
    /// Run only shard K of M (0 <= K < M): the co-simulations K, K+M, … of LQG (0), PWM (1)
    /// and the on-off controller (2), into OUT/shard-K-of-M/ (merge with `piezogait merge OUT`).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<crate::cluster::shard::ShardSpec>,
}

impl CompareArgs {
    /// `case` with the command line's defaults.
    pub fn new(case: Case) -> Self {
        Self {
            case,
            out: PathBuf::from("out/compare"),
            sets: Vec::new(),
            jobs: None,
            shard: None,
        }
    }
}

/// The table: one row per controller, from one co-simulation each.
#[derive(Debug, Clone)]
pub struct CompareReport {
    /// The preset: `macro-testbed` or `mems-leg`.
    pub name: &'static str,
    /// The dissertation's table this is the analogue of (`5.1`, `5.2`).
    pub table: &'static str,
    /// Motions per run; energies are through the last.
    pub iterations: u64,
    /// LQG, PWM, then the on-off controller.
    pub rows: Vec<Row>,
}

/// The first sample's period (ms) from `samples.csv`, NaN if the run took no sample.
fn first_sample_period_ms(dir: &Path) -> Result<f64> {
    let text = std::fs::read_to_string(dir.join("samples.csv")).context("reading samples.csv")?;
    let col = crate::csv_columns::Header::of(&text).require("samples.csv", "period_s")?;
    Ok((text.lines().nth(1))
        .and_then(|l| l.split(',').nth(col).and_then(|v| v.parse::<f64>().ok()))
        .map_or(f64::NAN, |s| s * 1e3))
}

fn one(scenario: &str, iterations: u64, sets: &[String], scratch: &Path) -> Result<Row> {
    let mut sets = sets.to_vec();
    sets.push(format!("plant.iterations={iterations}"));
    let s = crate::run::scenario::load(scenario, &sets)?;
    let dir = scratch.join(scenario);
    let r = run(&s, &RunOptions::into_dir(dir.clone()))?;
    let sum = &r.summary;
    let leg = &sum["legs"][0];
    let p = &sum["power"]["components"];
    let through = crate::run::output::summary::energy_series(&dir)?;
    let energy = (through.get(&0))
        .and_then(|a| a.get(iterations as usize - 1))
        .map(|e| e.1)
        .context("energy through the last iteration (power.csv)")?;
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let ts_ms = first_sample_period_ms(&dir)?;
    Ok(Row {
        sensing_while_on_uw: s.monitor.sensing_model().power_w(ts_ms * 1e-3) * 1e6,
        controller: s.controller_kind().to_owned(),
        scenario: scenario.to_owned(),
        sample_period_ms: ts_ms,
        switches_per_iteration: f(&leg["switches_per_iteration"]),
        position_error: leg["final_error_true"]
            .as_f64()
            .or_else(|| leg["final_error"].as_f64())
            .unwrap_or(f64::NAN),
        sensing_uw: f(&p["sensing"]["average_uW"]),
        driving_uw: f(&p["driving"]["average_uW"]),
        actuator_uw: f(&p["actuator"]["average_uW"]),
        total_uw: f(&sum["power"]["total_uW"]),
        energy_uj: energy,
        iterations,
        trajectory_hash: r.trajectory_hash().to_owned(),
    })
}

/// What a case runs: its three scenarios and their horizon (what its shards carry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComparePlan {
    /// The preset: `macro-testbed` or `mems-leg`.
    pub name: &'static str,
    /// The dissertation's table (`5.1`, `5.2`).
    pub table: &'static str,
    /// LQG, PWM, then the on-off controller: the plan's items 0, 1, 2.
    pub scenarios: [&'static str; 3],
    /// Motions per run.
    pub iterations: u64,
}

/// The plan of `a.case`, its overrides checked (nothing runs).
pub fn plan(a: &CompareArgs) -> Result<ComparePlan> {
    refuse_owned(
        "compare",
        &a.sets,
        &[(
            "plant.iterations",
            "20 motions for macro-testbed, 100 for mems-leg: the tables' horizons",
        )],
    )?;
    Ok(match a.case {
        Case::MacroTestbed => ComparePlan {
            name: "macro-testbed",
            table: "5.1",
            scenarios: ["lqg-macro", "pwm-macro", "ha-macro"],
            iterations: 20,
        },
        Case::MemsLeg => ComparePlan {
            name: "mems-leg",
            table: "5.2",
            scenarios: ["lqg-mems", "pwm-mems", "saa-mems"],
            iterations: 100,
        },
    })
}

/// Runs the plan's co-simulations `items` (indices into [`ComparePlan::scenarios`]) on
/// `--jobs` workers: their rows, in `items` order.
pub fn run_items(a: &CompareArgs, p: &ComparePlan, items: &[u64]) -> Result<Vec<Row>> {
    let scratch = crate::staging::scratch_dir("compare");
    let bar = crate::progress::bar(items.len() as u64, "runs");
    let jobs = crate::pool::jobs(a.jobs).min(items.len().max(1));
    let rows = crate::pool::map(items, jobs, &bar, |&i| {
        let s = p.scenarios[i as usize];
        one(s, p.iterations, &a.sets, &scratch).with_context(|| format!("running {s}"))
    });
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&scratch);
    rows.into_iter().collect()
}

impl ComparePlan {
    /// The table from the rows of all three items, in item order.
    pub fn report(&self, rows: Vec<Row>) -> CompareReport {
        CompareReport {
            name: self.name,
            table: self.table,
            iterations: self.iterations,
            rows,
        }
    }
}

/// Runs the three co-simulations of `a.case` (no file written).
pub fn compare(a: &CompareArgs) -> Result<CompareReport> {
    let p = plan(a)?;
    let rows = run_items(a, &p, &[0, 1, 2])?;
    Ok(p.report(rows))
}

impl CompareReport {
    /// The table as Markdown (what the command prints).
    pub fn markdown(&self) -> String {
        markdown(
            self.name,
            self.table,
            self.iterations,
            &self.rows,
            self.output_unit(),
        )
    }

    /// Writes `compare-<name>.{md,csv,json,svg,png}` into `out` (through a staging
    /// directory: all or nothing); returns the path stem.
    pub fn write(&self, out: &Path) -> Result<PathBuf> {
        let staging = Staging::beside(out)?;
        let stem = self.write_staged(&staging)?;
        Ok(staging.commit()?.join(stem))
    }

    /// The unit of `position_error`: the preset's output unit (each case is one plant).
    pub fn output_unit(&self) -> OutputUnit {
        (models::joint::preset(self.name))
            .and_then(|p| OutputUnit::from_preset(p.output_unit))
            .unwrap_or_default()
    }

    pub(crate) fn write_staged(&self, staging: &Staging) -> Result<String> {
        let stem = format!("compare-{}", self.name);
        staging.write(&format!("{stem}.md"), self.markdown().as_bytes())?;
        let table = csv(&self.rows, self.output_unit());
        staging.write(&format!("{stem}.csv"), table.as_bytes())?;
        staging.write(
            &format!("{stem}.json"),
            &serde_json::to_vec_pretty(&self.rows)?,
        )?;
        let bars = crate::analyze::compare::bars::Bars {
            name: self.name,
            table: self.table,
            iterations: self.iterations,
            rows: &self.rows,
        };
        crate::plot::write(&bars, staging.dir(), &stem)?;
        Ok(stem)
    }
}

fn markdown(name: &str, table: &str, n: u64, rows: &[Row], unit: OutputUnit) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "### {name}: analogue of Table {table} (from co-simulation)\n"
    );
    let head: Vec<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
    let _ = writeln!(s, "| | {} |", head.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(rows.len()));
    let line = |s: &mut String, label: &str, f: &dyn Fn(&Row) -> String| {
        let cells: Vec<String> = rows.iter().map(f).collect();
        let _ = writeln!(s, "| {label} | {} |", cells.join(" | "));
    };
    line(&mut s, "sampling period (ms)", &|r| {
        format!("{:.1}", r.sample_period_ms)
    });
    line(&mut s, "switches per iteration", &|r| {
        format!("{:.1}", r.switches_per_iteration)
    });
    let error_label = match unit {
        OutputUnit::Rad => "final position error (rad)",
        OutputUnit::Normalised => "final position error (normalised output)",
    };
    line(&mut s, error_label, &|r| format!("{:.4}", r.position_error));
    line(&mut s, "sensing circuit while on (µW), (2.31)", &|r| {
        format!("{:.0}", r.sensing_while_on_uw)
    });
    line(&mut s, "sensing, run average (µW)", &|r| {
        format!("{:.1}", r.sensing_uw)
    });
    line(&mut s, "driving (µW)", &|r| format!("{:.2}", r.driving_uw));
    line(&mut s, "actuator (µW)", &|r| {
        format!("{:.2}", r.actuator_uw)
    });
    line(&mut s, "total, run average (µW)", &|r| {
        format!("{:.1}", r.total_uw)
    });
    line(&mut s, &format!("energy through motion {n} (µJ)"), &|r| {
        format!("{:.1}", r.energy_uj)
    });
    s
}

/// `compare-<case>.csv`: the JSON rows' fields by the same names, `position_error` with its
/// unit `u` (`position_error_rad`, `position_error_1`).
fn csv(rows: &[Row], u: OutputUnit) -> String {
    let mut s = format!(
        "controller,scenario,sample_period_ms,switches_per_iteration,position_error_{},\
         sensing_uw,sensing_while_on_uw,driving_uw,actuator_uw,total_uw,energy_uj,iterations,\
         trajectory_hash\n",
        u.suffix()
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.controller,
            r.scenario,
            r.sample_period_ms,
            r.switches_per_iteration,
            r.position_error,
            r.sensing_uw,
            r.sensing_while_on_uw,
            r.driving_uw,
            r.actuator_uw,
            r.total_uw,
            r.energy_uj,
            r.iterations,
            r.trajectory_hash
        );
    }
    s
}
