//! The plant's CSVs, written row by row as the run goes ([`CsvRecords`]): `edges.csv`,
//! `analog.csv` and `samples.csv` (the truth the monitor was sent), `events.csv`
//! (disturbances as applied, see [`crate::disturbance::csv`]), `body.csv` (robot runs) and
//! `truth.csv` (ground-truth probes). `analog.csv` (LQG, PWM: on-off controllers have no
//! analog updates) and the last three exist only when there is a row to write.
//! `frames.csv` (robot frames for viewers, [`crate::robot::frames`]) exists when frames are on.

use std::io::Write;
use std::path::Path;

use ipc_types::columns::{JointName, OutputUnit};
use ipc_types::record::{CsvFile, LazyCsv, WriteError};

use crate::disturbance::Disturbance;
use crate::disturbance::csv as events;
use crate::robot::frames::FrameTap;
use crate::truth::{AnalogRecord, EdgeRecord, ProbeRecord, SampleRecord, TruthRecords};

/// The plant's CSV files in the output directory; the first failed write is kept and
/// reported by [`TruthRecords::finish`] (the lockstep stops at the next rendezvous).
pub struct CsvRecords {
    edges: CsvFile,
    analog: LazyCsv,
    samples: CsvFile,
    events: LazyCsv,
    body: LazyCsv,
    truth: LazyCsv,
    frames: Option<CsvFile>,
    tap: Option<Box<dyn FrameTap>>,
    /// Whether `joint` cells take the robot's names.
    robot: bool,
    /// The last `body.csv` row, so a rendezvous at the same instant with the same pose adds
    /// none (the first instant has several rendezvous).
    last_body: Option<(u64, [f64; 10])>,
    error: Option<WriteError>,
}

/// The header of `edges.csv` (`level`: 1 on, 0 off).
pub const EDGES_HEADER: &str = "time_s,leg,joint,joint_index,level";
/// The header of `analog.csv`.
pub const ANALOG_HEADER: &str = "time_s,leg,joint,joint_index,voltage_v";

impl CsvRecords {
    /// Creates the files in `dir` (the lazy ones at their first row), their `joint` cells
    /// named and output columns in `unit` ([`ipc_types::columns`]).
    pub fn create(dir: &Path, robot: bool, unit: OutputUnit) -> Result<CsvRecords, WriteError> {
        let u = unit.suffix();
        Ok(CsvRecords {
            edges: CsvFile::create(dir.join("edges.csv"), EDGES_HEADER)?,
            analog: LazyCsv::new(dir.join("analog.csv"), ANALOG_HEADER),
            samples: CsvFile::create(
                dir.join("samples.csv"),
                &format!("time_s,leg,joint,joint_index,period_s,truth_{u},measured_{u}"),
            )?,
            events: LazyCsv::new(dir.join("events.csv"), events::HEADER),
            body: LazyCsv::new(
                dir.join("body.csv"),
                "time_s,x_m,y_m,z_m,qx,qy,qz,qw,vx_m_s,vy_m_s,vz_m_s",
            ),
            truth: LazyCsv::new(
                dir.join("truth.csv"),
                format!("time_s,leg,iteration,joint,joint_index,truth_{u}"),
            ),
            frames: None,
            tap: None,
            robot,
            last_body: None,
            error: None,
        })
    }

    fn joint(&self, index: usize) -> JointName {
        JointName {
            robot: self.robot,
            index,
        }
    }

    /// Also writes `frames.csv` in `dir`, under `header` (the body's frame layout).
    pub fn with_frames(mut self, dir: &Path, header: Option<String>) -> Result<Self, WriteError> {
        if let Some(h) = header {
            self.frames = Some(CsvFile::create(dir.join("frames.csv"), &h)?);
        }
        Ok(self)
    }

    /// Also offers every frame to `tap` (the live view).
    pub fn with_tap(mut self, tap: Option<Box<dyn FrameTap>>) -> Self {
        self.tap = tap;
        self
    }

    /// Keeps the first failure; later rows after a failure are not attempted.
    fn keep(&mut self, r: Result<(), WriteError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }
}

impl TruthRecords for CsvRecords {
    fn edge(&mut self, e: &EdgeRecord) {
        if self.error.is_none() {
            let level = u8::from(e.on);
            let (t, leg, j) = (e.time_s, e.leg, e.joint);
            let name = self.joint(j as usize);
            let r = (self.edges).row(|f| writeln!(f, "{t:.12e},{leg},{name},{j},{level}"));
            self.keep(r);
        }
    }

    fn analog(&mut self, a: &AnalogRecord) {
        if self.error.is_none() {
            let name = self.joint(a.joint as usize);
            let r = self.analog.row(|f| {
                writeln!(
                    f,
                    "{:.12e},{},{name},{},{:.12e}",
                    a.time_s, a.leg, a.joint, a.volts
                )
            });
            self.keep(r);
        }
    }

    fn sample(&mut self, s: &SampleRecord) {
        if self.error.is_none() {
            let t_s = s.t_ns as f64 * 1e-9;
            let name = self.joint(s.joint as usize);
            let r = self.samples.row(|f| {
                writeln!(
                    f,
                    "{t_s:.12e},{},{name},{},{:.12e},{:.12e},{:.12e}",
                    s.leg, s.joint, s.period_s, s.truth, s.measured
                )
            });
            self.keep(r);
        }
    }

    fn probe(&mut self, p: &ProbeRecord) {
        if self.error.is_none() {
            let t_s = p.t_ns as f64 * 1e-9;
            let robot = self.robot;
            let r = self.truth.row(|f| {
                for (j, y) in p.outputs().iter().enumerate() {
                    let name = JointName { robot, index: j };
                    let (leg, k) = (p.leg, p.iteration);
                    writeln!(f, "{t_s:.12e},{leg},{k},{name},{j},{y:.12e}")?;
                }
                Ok(())
            });
            self.keep(r);
        }
    }

    fn body(&mut self, t_ns: u64, state: &[f64; 10]) {
        if self.last_body.replace((t_ns, *state)) == Some((t_ns, *state)) {
            return;
        }
        if self.error.is_none() {
            let r = self.body.row(|f| {
                write!(f, "{:.9}", t_ns as f64 * 1e-9)?;
                for v in state {
                    write!(f, ",{v:.9e}")?;
                }
                writeln!(f)
            });
            self.keep(r);
        }
    }

    fn disturbance(&mut self, t_ns: u64, d: &Disturbance) {
        // The event log: what was applied at which rendezvous (replayable as a schedule).
        // Flushed at once: `piezogait inject` reads the row back to say when it landed.
        if self.error.is_none() {
            let r = self
                .events
                .row(|f| events::write_row(f, t_ns, d))
                .and_then(|()| self.events.finish());
            self.keep(r);
        }
    }

    fn frame(&mut self, row: &[f64]) {
        if let Some(t) = &mut self.tap {
            t.frame(row);
        }
        if let (None, Some(f)) = (&self.error, &mut self.frames) {
            let r = f.row(|f| {
                // Time to the ns; 7 significant digits elsewhere (nm, µrad, mN·1e-4).
                write!(f, "{:.9}", row[0])?;
                for v in &row[1..] {
                    write!(f, ",{v:.6e}")?;
                }
                writeln!(f)
            });
            self.keep(r);
        }
    }

    fn failed(&self) -> bool {
        self.error.is_some()
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        if let Some(t) = &mut self.tap {
            t.end();
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        for f in [&mut self.edges, &mut self.samples] {
            f.finish()?;
        }
        if let Some(f) = &mut self.frames {
            f.finish()?;
        }
        for f in [
            &mut self.analog,
            &mut self.events,
            &mut self.body,
            &mut self.truth,
        ] {
            f.finish()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25: several rendezvous at one instant (the first has one per leg group) wrote
    /// the same `body.csv` row again; a pose that changed at the same instant still gets one.
    #[test]
    fn body_csv_writes_an_instant_once_per_pose() {
        let dir = std::env::temp_dir().join(format!("body-rows-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut r = CsvRecords::create(&dir, true, OutputUnit::Rad).unwrap();
        let rest = [0.0, 1e-3, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let pushed = [0.0, 1e-3, 0.0, 0.0, 0.0, 0.0, 1.0, 0.01, 0.0, 0.0];
        r.body(0, &rest);
        r.body(0, &rest);
        r.body(0, &pushed);
        r.body(20_000, &pushed);
        r.body(20_000, &pushed);
        r.finish().unwrap();
        let text = std::fs::read_to_string(dir.join("body.csv")).unwrap();
        let times: Vec<&str> = (text.lines().skip(1))
            .map(|l| l.split(',').next().unwrap())
            .collect();
        assert_eq!(
            times,
            ["0.000000000", "0.000000000", "0.000020000"],
            "{text}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
