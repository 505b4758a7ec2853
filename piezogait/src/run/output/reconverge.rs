//! Convergence of every leg joint's controller from the start of a run and after each
//! disturbance, from the controllers' per-iteration records (`iterations-<p>.csv`).
//!
//! A joint counts as converged at the first iteration that took a measurement whose error
//! the controller judged converged (its own criterion: `hold_iterations` in a row within
//! tolerance, or a passed re-check; see `controller-proc/src/sensing_off.rs`). A replayed
//! iteration that measures nothing never counts, so a disturbance is only judged by a
//! measurement taken after it.
//!
//! After a disturbance applied at `t_d`, the count starts at the joint's first iteration
//! that starts at or after `t_d` (the first step made entirely under the disturbance) and
//! includes the iteration that re-converged: iterations `k_r − k_d + 1` and the
//! measurements taken in `[k_d, k_r]`. A joint whose controller never flags convergence
//! (open loop, or a run that ends first) reports null.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::csv_columns::{Header, cells};

/// One row of `iterations.csv`, the fields this needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRow {
    pub iteration: u64,
    pub error: f64,
    pub converged: bool,
    pub measurements: u64,
}

/// Rows per (leg, joint), in iteration order.
pub type Records = BTreeMap<(usize, usize), Vec<IterationRow>>;

/// Reads `iterations-<p>.csv` of every controller process (before the launcher merges
/// them), or else the merged `iterations.csv` of a finished run.
pub fn read_records(dir: &Path, procs: usize) -> Result<Records> {
    let mut out = Records::new();
    let parts: Vec<_> = (0..procs)
        .map(|p| dir.join(format!("iterations-{p}.csv")))
        .collect();
    let merged = dir.join("iterations.csv");
    let files = if parts.iter().all(|p| p.exists()) || !merged.exists() {
        parts
    } else {
        vec![merged]
    };
    // Only the first process's file has the header (the others continue it).
    let mut cols: Option<Columns> = None;
    for path in files {
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path:?}"))?;
        let name = path.display().to_string();
        for (n, line) in text.lines().enumerate() {
            if line.starts_with("leg,") {
                cols = Some(Columns::of(line, &name)?);
                continue;
            }
            if line.is_empty() {
                continue;
            }
            let c = cols
                .as_ref()
                .with_context(|| format!("{name}: rows before a header"))?;
            let (key, row) =
                parse_row(line, c).with_context(|| format!("{name} line {}", n + 1))?;
            out.entry(key).or_default().push(row);
        }
    }
    for rows in out.values_mut() {
        rows.sort_by_key(|r| r.iteration);
    }
    Ok(out)
}

/// Where the fields this needs are in `iterations.csv`
/// (`controller_proc::records::iterations_header`), found by name.
pub struct Columns([usize; 6]);

impl Columns {
    /// The columns of `header` (the first line of `file`).
    pub fn of(header: &str, file: &str) -> Result<Self> {
        let h = Header::of(header);
        let [leg, joint, it, conv, meas] = h.require_all(
            file,
            [
                "leg",
                "joint_index",
                "iteration",
                "converged",
                "measurements",
            ],
        )?;
        Ok(Columns([
            leg,
            joint,
            it,
            h.require_output(file, "error_")?,
            conv,
            meas,
        ]))
    }
}

fn parse_row(line: &str, c: &Columns) -> Result<((usize, usize), IterationRow)> {
    let f = cells(line);
    let [leg, joint, it, error, conv, meas] = c.0.map(|i| f.get(i).copied().unwrap_or(""));
    let num = |what: &str, v: &str| format!("{what} {v:?} is not a number");
    Ok((
        (
            leg.parse().with_context(|| num("leg", leg))?,
            joint.parse().with_context(|| num("joint_index", joint))?,
        ),
        IterationRow {
            iteration: it.parse().with_context(|| num("iteration", it))?,
            error: error.parse().with_context(|| num("error", error))?,
            converged: conv == "1",
            measurements: meas.parse().with_context(|| num("measurements", meas))?,
        },
    ))
}

/// Iterations and measurements one joint took to (re-)converge.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct JointConvergence {
    pub leg: usize,
    pub joint: usize,
    /// First iteration counted (1 from the start; the first after the disturbance).
    pub from_iteration: u64,
    /// Iterations up to and including the converged one; null if it never converged.
    pub iterations: Option<u64>,
    /// Measurements taken in those iterations; null if it never converged.
    pub measurements: Option<u64>,
}

fn converged_at(rows: &[IterationRow]) -> Option<usize> {
    rows.iter()
        .position(|r| r.converged && r.measurements > 0 && r.error.is_finite())
}

/// Convergence of one joint counted from iteration `from` (1-based).
pub fn joint_from(leg: usize, joint: usize, rows: &[IterationRow], from: u64) -> JointConvergence {
    let start = rows.partition_point(|r| r.iteration < from);
    let tail = &rows[start..];
    let hit = converged_at(tail);
    JointConvergence {
        leg,
        joint,
        from_iteration: from,
        iterations: hit.map(|i| tail[i].iteration - from + 1),
        measurements: hit.map(|i| tail[..=i].iter().map(|r| r.measurements).sum()),
    }
}

/// When each leg's iterations start: `first_start_s[leg] + (k − 1)·period_s`.
#[derive(Debug, Clone)]
pub struct IterationClock {
    pub period_s: f64,
    pub first_start_s: Vec<f64>,
}

impl IterationClock {
    /// First iteration of `leg` starting at or after `t_s` (1-based; the start times are
    /// whole nanoseconds, hence the half-ns slack).
    pub fn first_at_or_after(&self, leg: usize, t_s: f64) -> u64 {
        let s0 = self.first_start_s.get(leg).copied().unwrap_or(0.0);
        let k = ((t_s - s0 - 0.5e-9) / self.period_s).ceil().max(0.0);
        k as u64 + 1
    }
}

/// Every joint from the start of the run.
pub fn from_start(records: &Records) -> Vec<JointConvergence> {
    records
        .iter()
        .map(|(&(leg, joint), rows)| joint_from(leg, joint, rows, 1))
        .collect()
}

/// Every joint after a disturbance at `t_s`.
pub fn after(records: &Records, clock: &IterationClock, t_s: f64) -> Vec<JointConvergence> {
    records
        .iter()
        .map(|(&(leg, joint), rows)| {
            joint_from(leg, joint, rows, clock.first_at_or_after(leg, t_s))
        })
        .collect()
}

/// The joints that never (re-)converged, named as a reader finds them: "leg 2 swing"
/// (robot joint names, [`ipc_types::columns::JointName`]), comma-separated.
pub fn unconverged(joints: &[JointConvergence]) -> String {
    let names: Vec<String> = (joints.iter())
        .filter(|j| j.iterations.is_none())
        .map(|j| {
            let name = ipc_types::columns::JointName {
                robot: true,
                index: j.joint,
            };
            format!("leg {} {name}", j.leg)
        })
        .collect();
    names.join(", ")
}

/// The slowest joint's count: null if any joint did not converge (or there are none).
pub fn slowest(
    joints: &[JointConvergence],
    f: impl Fn(&JointConvergence) -> Option<u64>,
) -> Option<u64> {
    joints
        .iter()
        .map(f)
        .try_fold(None::<u64>, |m, x| {
            x.map(|x| Some(m.map_or(x, |m| m.max(x))))
        })
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::columns::OutputUnit;

    fn rows(spec: &[(f64, bool, u64)]) -> Vec<IterationRow> {
        spec.iter()
            .enumerate()
            .map(|(i, &(error, converged, measurements))| IterationRow {
                iteration: i as u64 + 1,
                error,
                converged,
                measurements,
            })
            .collect()
    }

    /// Issue 25: "not every joint re-converged" named no joint.
    #[test]
    fn the_joints_that_never_converged_are_named() {
        let r = rows(&[(0.05, false, 1), (0.003, true, 1)]);
        let joints = [
            joint_from(0, 0, &r, 1),
            joint_from(2, 1, &r[..1], 1),
            joint_from(3, 0, &r, 1),
            joint_from(4, 0, &r[..1], 1),
        ];
        assert_eq!(unconverged(&joints), "leg 2 swing, leg 4 lift");
        assert_eq!(unconverged(&joints[..1]), "");
    }

    #[test]
    fn counts_to_the_first_measured_converged_iteration() {
        let nan = f64::NAN;
        let r = rows(&[
            (0.05, false, 1),
            (0.004, false, 1),
            (0.003, true, 1),
            (nan, true, 0),
            (nan, true, 0),
            (0.04, false, 1),
            (0.002, false, 1),
            (0.001, true, 1),
        ]);
        let start = joint_from(0, 1, &r, 1);
        assert_eq!((start.iterations, start.measurements), (Some(3), Some(3)));
        // From iteration 4: replays do not count, the failed re-check does.
        let after = joint_from(0, 1, &r, 4);
        assert_eq!((after.iterations, after.measurements), (Some(5), Some(3)));
        let never = joint_from(0, 1, &r[..7], 4);
        assert_eq!((never.iterations, never.measurements), (None, None));
    }

    #[test]
    fn disturbance_maps_to_the_next_iteration_start() {
        let c = IterationClock {
            period_s: 0.02,
            first_start_s: vec![0.0, 0.01],
        };
        assert_eq!(c.first_at_or_after(0, 1.0), 51);
        assert_eq!(c.first_at_or_after(0, 1.0 + 1e-6), 52);
        assert_eq!(c.first_at_or_after(1, 1.0), 51);
        assert_eq!(c.first_at_or_after(1, 0.0), 1);
    }

    #[test]
    fn slowest_is_null_if_any_joint_never_converged() {
        let j = |it| JointConvergence {
            leg: 0,
            joint: 0,
            from_iteration: 1,
            iterations: it,
            measurements: it,
        };
        assert_eq!(
            slowest(&[j(Some(3)), j(Some(7))], |c| c.iterations),
            Some(7)
        );
        assert_eq!(slowest(&[j(Some(3)), j(None)], |c| c.iterations), None);
        assert_eq!(slowest(&[], |c| c.iterations), None);
    }

    #[test]
    fn parses_the_csv_row_format() {
        let header = controller_proc::records::iterations_header(OutputUnit::Rad);
        let c = Columns::of(&header, "iterations.csv").unwrap();
        let line = "2,swing,1,saa,14,,1.0e-5,4.4e-3,1,1,1";
        let ((leg, joint), r) = parse_row(line, &c).unwrap();
        assert_eq!(
            (leg, joint, r.iteration, r.converged, r.measurements),
            (2, 1, 14, true, 1)
        );
        assert!((r.error - 4.4e-3).abs() < 1e-15);
        assert!(parse_row("1,2,3", &c).is_err());
        // The layout before issue 17 (`error` without a unit, `;`-lists) is refused, not
        // misread.
        let old = "leg,joint,controller,iteration,cost,error,sensing_on,converged,measurements,\
                   switching_instants_s";
        let e = Columns::of(old, "iterations.csv")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("no column joint_index"), "{e}");
        let old = old.replace("joint,", "joint,joint_index,");
        let e = Columns::of(&old, "iterations.csv")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("error_rad or error_1"), "{e}");
    }
}
