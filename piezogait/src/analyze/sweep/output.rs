//! What a sweep (or the merge of its shards) writes: `sweep.json`, `sweep.csv` (one row per
//! seed and leg, one value per cell, empty where a run never got there: `pandas.read_csv`
//! loads it as is) and `sweep-cdf.{png,svg}`, the fraction of runs that got there by each
//! iteration. Written from the report alone, so a merge writes the same bytes as one machine.

use std::fmt::Write as _;

use anyhow::Result;
use ipc_types::columns::OutputUnit;

use super::SweepReport;
use crate::plot::lines::{LineChart, Series};
use crate::staging::Staging;

/// The files written, in the order the command lists them.
pub const FILES: [&str; 4] = ["sweep.json", "sweep.csv", "sweep-cdf.png", "sweep-cdf.svg"];

/// The header of `sweep.csv` for errors in `u`: `sweep.json`'s `runs[]` fields by the same
/// names, the errors with their unit (`final_error_rad`, `final_error_1`).
pub fn csv_header(u: OutputUnit) -> String {
    let u = u.suffix();
    format!(
        "seed,leg,iterations_to_converge,first_within,first_within_applied,final_error_{u},\
         final_error_estimate_{u},end_within,measurements_used,trajectory_hash"
    )
}

fn cell<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

impl SweepReport {
    /// `sweep.csv`.
    pub fn csv(&self) -> String {
        let mut s = csv_header(self.output_unit) + "\n";
        for r in &self.runs {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{}",
                r.seed,
                r.leg,
                cell(r.iterations_to_converge),
                cell(r.first_within),
                cell(r.first_within_applied),
                cell(r.final_error),
                cell(r.final_error_estimate),
                r.end_within,
                r.measurements_used,
                r.trajectory_hash
            );
        }
        s
    }

    /// The CDF chart: per iteration k, the fraction of runs whose criterion held by k.
    pub fn cdf_chart(&self) -> LineChart {
        let n = self.runs.len().max(1) as f64;
        let cdf = |label: String, f: &dyn Fn(&super::SeedResult) -> Option<u64>| {
            let mut v: Vec<u64> = self.runs.iter().filter_map(f).collect();
            v.sort_unstable();
            // A step at every distinct value: (k, share before) then (k, share at).
            let mut pts = Vec::with_capacity(2 * v.len() + 1);
            pts.push((0.0, 0.0));
            for (i, &k) in v.iter().enumerate() {
                if i + 1 == v.len() || v[i + 1] != k {
                    let before = pts.last().map_or(0.0, |p: &(f64, f64)| p.1);
                    pts.push((k as f64, before));
                    pts.push((k as f64, (i + 1) as f64 / n));
                }
            }
            Series::line(label, pts)
        };
        let tol = self.tolerance;
        LineChart::new(
            format!(
                "{}: {} seeds, share of runs that got there by iteration k",
                self.scenario, self.seeds
            ),
            "iteration k",
            "share of runs",
            vec![
                cdf(
                    format!("first within {tol} ({})", self.first_within_on),
                    &|r| r.first_within,
                ),
                cdf(format!("applied motion within {tol}"), &|r| {
                    r.first_within_applied
                }),
                cdf("converged (controller's criterion)".to_owned(), &|r| {
                    r.iterations_to_converge
                }),
            ],
        )
    }

    /// Stages every file of [`FILES`].
    pub fn write_staged(&self, staging: &Staging) -> Result<()> {
        // Through a JSON value, so keys come out sorted as they always have.
        let doc = serde_json::to_value(self)?;
        staging.write("sweep.json", &serde_json::to_vec_pretty(&doc)?)?;
        staging.write("sweep.csv", self.csv().as_bytes())?;
        crate::plot::write(&self.cdf_chart(), staging.dir(), "sweep-cdf")
    }
}
