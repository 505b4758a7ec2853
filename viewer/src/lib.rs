//! Everything of piezogait that links rerun (issue 13), kept out of the default build: the
//! rerun crate alone takes ~12 minutes to build on 2 cores. `cargo build --release -p viewer`
//! builds the `piezogait-view` binary that `piezogait view` and `piezogait run --view` call.
//!
//! - [`table`]: the run directory's CSVs, by column name.
//! - [`scene`]: the static scene of a robot run (body, legs, terrain mesh coloured by μ).
//! - [`frame`]: one robot frame as rerun entities (shared by recordings and the live view).
//! - [`record`]: a finished run directory as a recording.
//! - [`layout`]: the blueprint a recording opens on.
//! - [`live`]: the live forwarder (plant frames over iceoryx2 → a rerun viewer).

pub mod frame;
pub mod layout;
pub mod live;
pub mod record;
pub mod scene;
pub mod table;

use std::path::Path;

use anyhow::Context;

/// The rerun application id of piezogait recordings.
pub const APP_ID: &str = "piezogait";

/// Writes the recording of run directory `dir` to `out` (an `.rrd` file).
pub fn write_rrd(dir: &Path, out: &Path) -> anyhow::Result<()> {
    let robot = record::load_scenario(dir)?.plant.is_robot();
    let rec = rerun::RecordingStreamBuilder::new(APP_ID)
        .recording_id(recording_id(dir))
        .with_blueprint(layout::blueprint(robot))
        .save(out)
        .with_context(|| format!("creating {}", out.display()))?;
    record::log_run(&rec, dir)?;
    rec.flush_blocking()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}

/// The recording id of a run directory: its run id (the directory's name), so two
/// recordings of one run are one recording to the viewer.
fn recording_id(dir: &Path) -> String {
    let canonical = dir.canonicalize().unwrap_or_else(|_| dir.to_owned());
    canonical
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".to_owned())
}
