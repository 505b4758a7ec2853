//! What a controller process writes per iteration, row by row as iterations close (issue 16,
//! defect 6), one value per cell (issue 17):
//!
//! - `iterations-<p>.csv`: one row per leg, joint and iteration (report, no lists);
//! - `instants-<p>.csv`: one row per switching instant (`kind` = `applied`, what the joint
//!   got; `estimate`, the controller's estimate at the iteration's start), `k` from 1;
//! - `measured-<p>.csv`: one row per measurement the controller used, `k` from 1.
//!
//! Long format rather than columns `instant_1_s … instant_Q_s`: Q differs between joints and
//! controllers of one run (and analog controllers have none), and a long table is what
//! `groupby`/`pivot` start from. Rows are grouped by leg in leg order, each leg's in
//! iteration order (a process hosting several legs writes one part file per leg and joins
//! them at the end); the header is only in process 0's files, so the launcher's
//! concatenation of every process's files is the file of one process hosting every leg.

use std::io::Write;
use std::path::{Path, PathBuf};

use controllers::api::CostMeasure;
use ipc_types::columns::{JointName, OutputUnit};
use ipc_types::record::{CsvFile, WriteError};

use crate::shell::IterationRecord;

/// The stems of a controller process's files (`<stem>-<p>.csv`, merged into `<stem>.csv`).
pub const STEMS: [&str; 3] = ["iterations", "instants", "measured"];

/// The header of `iterations.csv` for outputs in `u`.
pub fn iterations_header(u: OutputUnit) -> String {
    format!(
        "leg,joint,joint_index,controller,iteration,cost_abs_{},cost_sq_{},error_{},sensing_on,\
         converged,measurements",
        u.suffix(),
        u.squared(),
        u.suffix()
    )
}

/// The header of `instants.csv`.
pub const INSTANTS_HEADER: &str = "leg,joint,joint_index,iteration,kind,k,instant_s";

/// The header of `measured.csv` for outputs in `u`.
pub fn measured_header(u: OutputUnit) -> String {
    format!("leg,joint,joint_index,iteration,k,measured_{}", u.suffix())
}

/// One `<stem>-<p>.csv`, one part file per hosted leg.
struct PartedCsv {
    path: PathBuf,
    /// Per hosted leg (in leg order): the leg and its part file (the final file itself for a
    /// single leg).
    parts: Vec<(usize, PathBuf, CsvFile)>,
}

impl PartedCsv {
    fn create(
        dir: &Path,
        stem: &str,
        p: usize,
        legs: &[usize],
        header: &str,
    ) -> Result<Self, WriteError> {
        let path = dir.join(format!("{stem}-{p}.csv"));
        let mut parts = Vec::with_capacity(legs.len());
        for (i, &leg) in legs.iter().enumerate() {
            let part = if legs.len() == 1 {
                path.clone()
            } else {
                dir.join(format!("{stem}-{p}.leg-{leg}.part"))
            };
            let header = if p == 0 && i == 0 { header } else { "" };
            let f = CsvFile::create(part.clone(), header)?;
            parts.push((leg, part, f));
        }
        Ok(PartedCsv { path, parts })
    }

    fn file(&mut self, leg: usize) -> Option<&mut CsvFile> {
        (self.parts.iter_mut().find(|(l, _, _)| *l == leg)).map(|(_, _, f)| f)
    }

    fn finish(mut self) -> Result<(), WriteError> {
        for (_, _, f) in &mut self.parts {
            f.finish()?;
        }
        if self.parts.len() <= 1 {
            return Ok(());
        }
        let fail = |path: &Path| {
            let path = path.to_owned();
            move |cause| WriteError { path, cause }
        };
        let mut out = std::fs::File::create(&self.path).map_err(fail(&self.path))?;
        for (_, part, _) in &self.parts {
            let mut inp = std::fs::File::open(part).map_err(fail(part))?;
            std::io::copy(&mut inp, &mut out).map_err(fail(&self.path))?;
            std::fs::remove_file(part).map_err(fail(part))?;
        }
        out.flush().map_err(fail(&self.path))
    }
}

/// The three per-iteration files of controller process `p`.
pub struct IterationsCsv {
    iterations: PartedCsv,
    instants: PartedCsv,
    measured: PartedCsv,
    robot: bool,
}

impl IterationsCsv {
    /// For controller process `p` of `dir` hosting `legs` (in leg order), on a robot or not
    /// (the `joint` names), its joints' outputs in `unit`.
    pub fn create(
        dir: &Path,
        p: usize,
        legs: &[usize],
        robot: bool,
        unit: OutputUnit,
    ) -> Result<Self, WriteError> {
        let [it, inst, meas] = STEMS;
        Ok(IterationsCsv {
            iterations: PartedCsv::create(dir, it, p, legs, &iterations_header(unit))?,
            instants: PartedCsv::create(dir, inst, p, legs, INSTANTS_HEADER)?,
            measured: PartedCsv::create(dir, meas, p, legs, &measured_header(unit))?,
            robot,
        })
    }

    /// Writes one record's rows.
    pub fn row(&mut self, r: &IterationRecord) -> Result<(), WriteError> {
        let name = JointName {
            robot: self.robot,
            index: r.joint,
        };
        if let Some(f) = self.iterations.file(r.leg) {
            f.row(|w| write_iteration(w, name, r))?;
        }
        if let Some(f) = self.instants.file(r.leg) {
            f.row(|w| write_instants(w, name, r))?;
        }
        if let Some(f) = self.measured.file(r.leg) {
            f.row(|w| write_measured(w, name, r))?;
        }
        Ok(())
    }

    /// Flushes, and joins the part files into `<stem>-<p>.csv`.
    pub fn finish(self) -> Result<(), WriteError> {
        self.iterations.finish()?;
        self.instants.finish()?;
        self.measured.finish()
    }
}

/// One `iterations.csv` row: the cost goes to the column of its unit, the other stays empty.
pub fn write_iteration(
    f: &mut impl Write,
    joint: JointName,
    r: &IterationRecord,
) -> std::io::Result<()> {
    let p = &r.report;
    let (leg, j, c, k) = (r.leg, r.joint, r.controller, p.iteration);
    write!(f, "{leg},{joint},{j},{c},{k},")?;
    match r.cost_measure {
        CostMeasure::Absolute => write!(f, "{:.9e},", p.cost)?,
        CostMeasure::Squared => write!(f, ",{:.9e}", p.cost)?,
    }
    writeln!(
        f,
        ",{:.9e},{},{},{}",
        p.error,
        u8::from(p.sensing_on),
        u8::from(p.converged),
        p.measurements,
    )
}

/// The `instants.csv` rows of one record: applied, then the estimate.
pub fn write_instants(
    f: &mut impl Write,
    joint: JointName,
    r: &IterationRecord,
) -> std::io::Result<()> {
    let (leg, j, it) = (r.leg, r.joint, r.report.iteration);
    for (kind, v) in [("applied", &r.schedule_s), ("estimate", &r.estimate_s)] {
        for (i, t) in v.iter().enumerate() {
            writeln!(f, "{leg},{joint},{j},{it},{kind},{},{t:.9e}", i + 1)?;
        }
    }
    Ok(())
}

/// The `measured.csv` rows of one record.
pub fn write_measured(
    f: &mut impl Write,
    joint: JointName,
    r: &IterationRecord,
) -> std::io::Result<()> {
    let (leg, j, it) = (r.leg, r.joint, r.report.iteration);
    for (i, y) in r.measurements.iter().enumerate() {
        writeln!(f, "{leg},{joint},{j},{it},{},{y:.9e}", i + 1)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use controllers::api::IterationReport;

    fn text(w: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> String {
        let mut v = Vec::new();
        w(&mut v).unwrap();
        String::from_utf8(v).unwrap()
    }

    /// One value per cell: the cost in the column of its unit, every instant and measurement
    /// on a row of its own, `joint` named beside its index.
    #[test]
    fn rows_hold_one_value_each() {
        let r = IterationRecord {
            leg: 3,
            joint: 1,
            controller: "ha",
            cost_measure: CostMeasure::Absolute,
            report: IterationReport {
                iteration: 7,
                cost: 0.5,
                error: 0.25,
                sensing_on: true,
                converged: false,
                measurements: 2,
            },
            schedule_s: vec![1e-3, 2e-3],
            measurements: vec![0.1, 0.2],
            estimate_s: vec![1.5e-3],
        };
        let robot = JointName {
            robot: true,
            index: 1,
        };
        let header = iterations_header(OutputUnit::Rad);
        assert!(
            header.contains(",cost_abs_rad,cost_sq_rad2,error_rad,"),
            "{header}"
        );
        let row = text(|w| write_iteration(w, robot, &r));
        assert_eq!(row, "3,swing,1,ha,7,5.000000000e-1,,2.500000000e-1,1,0,2\n");
        assert_eq!(row.split(',').count(), header.split(',').count());
        let sq = IterationRecord {
            cost_measure: CostMeasure::Squared,
            ..r.clone()
        };
        let row = text(|w| write_iteration(w, robot, &sq));
        assert!(row.starts_with("3,swing,1,ha,7,,5.000000000e-1,"), "{row}");
        assert_eq!(
            text(|w| write_instants(w, robot, &r)),
            "3,swing,1,7,applied,1,1.000000000e-3\n\
             3,swing,1,7,applied,2,2.000000000e-3\n\
             3,swing,1,7,estimate,1,1.500000000e-3\n"
        );
        let single = JointName {
            robot: false,
            index: 1,
        };
        assert_eq!(
            text(|w| write_measured(w, single, &r)),
            "3,joint1,1,7,1,1.000000000e-1\n3,joint1,1,7,2,2.000000000e-1\n"
        );
        assert_eq!(
            measured_header(OutputUnit::Normalised),
            "leg,joint,joint_index,iteration,k,measured_1"
        );
    }
}
