//! The plant's CSVs: `edges.csv`, `analog.csv` and `samples.csv` (the truth the monitor was
//! sent), `events.csv` (disturbances as applied, see [`crate::disturbance::csv`]), `body.csv`
//! (robot runs) and `truth.csv` (ground-truth probes), from the run's [`Truth`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::disturbance::csv as events;
use crate::truth::Truth;

/// Creates `dir/name` with the line `header` and the rows `rows` writes.
fn csv_file(
    dir: &Path,
    name: &str,
    header: &str,
    rows: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut f = BufWriter::new(File::create(dir.join(name))?);
    writeln!(f, "{header}")?;
    rows(&mut f)?;
    f.flush()
}

/// Writes the plant's CSVs into `dir`; `events.csv`, `body.csv` and `truth.csv` only when
/// there is something to write.
pub fn write_truth(dir: &Path, t: &Truth) -> std::io::Result<()> {
    csv_file(dir, "edges.csv", "time_s,leg,joint,level", |f| {
        for e in &t.edges {
            let level = u8::from(e.on);
            writeln!(f, "{:.12e},{},{},{level}", e.time_s, e.leg, e.joint)?;
        }
        Ok(())
    })?;
    csv_file(dir, "analog.csv", "time_s,leg,joint,volts", |f| {
        for a in &t.analog {
            writeln!(
                f,
                "{:.12e},{},{},{:.12e}",
                a.time_s, a.leg, a.joint, a.volts
            )?;
        }
        Ok(())
    })?;
    let header = "time_s,leg,joint,period_s,truth,measured";
    csv_file(dir, "samples.csv", header, |f| {
        for s in &t.samples {
            let t_s = s.t_ns as f64 * 1e-9;
            writeln!(
                f,
                "{t_s:.12e},{},{},{:.12e},{:.12e},{:.12e}",
                s.leg, s.joint, s.period_s, s.truth, s.measured
            )?;
        }
        Ok(())
    })?;
    if !t.disturbances.is_empty() {
        // The event log: what was applied at which rendezvous (replayable as a schedule).
        csv_file(dir, "events.csv", events::HEADER, |f| {
            for (t_ns, d) in &t.disturbances {
                events::write_row(f, *t_ns, d)?;
            }
            Ok(())
        })?;
    }
    if !t.body.is_empty() {
        let header = "time_s,x_m,y_m,z_m,qx,qy,qz,qw,vx_m_s,vy_m_s,vz_m_s";
        csv_file(dir, "body.csv", header, |f| {
            for (t_ns, s) in &t.body {
                let cells: Vec<String> = s.iter().map(|v| format!("{v:.9e}")).collect();
                writeln!(f, "{:.9},{}", *t_ns as f64 * 1e-9, cells.join(","))?;
            }
            Ok(())
        })?;
    }
    if !t.probes.is_empty() {
        csv_file(dir, "truth.csv", "time_s,leg,iteration,joint,truth", |f| {
            for p in &t.probes {
                let t_s = p.t_ns as f64 * 1e-9;
                for (j, y) in p.outputs().iter().enumerate() {
                    writeln!(f, "{t_s:.12e},{},{},{j},{y:.12e}", p.leg, p.iteration)?;
                }
            }
            Ok(())
        })?;
    }
    Ok(())
}
