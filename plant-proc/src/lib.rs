//! The plant role: the physics of a run (independent piezo joints or the rapier robot body),
//! sensing, and the lockstep barrier that advances every leg between rendezvous. [`serve`] is
//! the whole role over already-built ports; the binary in `src/bin/` only creates the iceoryx2
//! ports for it, and `piezogait --in-process` the crossbeam ones.
//!
//! - [`config`]: `[plant]` of a scenario ([`config::PlantConfig`]) and its validation;
//!   [`config::joint`]: which joint model each leg runs against.
//! - [`fields`]: scenario field errors and range checks.
//! - [`disturbance`]: [`disturbance::Disturbance`] and its schedule, each kind described once
//!   (`disturbance/kinds/`), with the one codec each for the wire `Inject` message and the
//!   `events.csv` row.
//! - [`host`]: what the plant process is started with ([`host::PlantHost`]) and how the plant
//!   of a run is built from it.
//! - [`bank`]: the [`bank::PlantBody`] trait the lockstep advances, and the joint bank (one
//!   true plant (3.2) per leg and joint slot).
//! - [`robot`]: the rapier3d robot body (`plant.model = "robot"`).
//! - [`drive`]: the input actually applied to one joint, cut exactly at switching instants.
//! - [`barrier`]: the lockstep contract and its loop ([`barrier::Lockstep`]); `barrier/leg.rs`:
//!   what a rendezvous does to one leg (its observation, the application of its answer).
//! - [`timeline`]: when iterations, samples and probes fall, per leg.
//! - [`ports`]: the plant's ends of every stream ([`ports::PlantPorts`]).
//! - [`inject`]: runtime injection (`piezogait inject`) at a rendezvous.
//! - [`live`]: the plant's end of the live view's lossy frame stream.
//! - [`pacer`]: paced mode (`--realtime`).
//! - [`truth`]: what the plant applied and sampled, batched for the monitor, handed to the
//!   records as it happens, and tallied.
//! - [`report`]: what the lockstep reports at the end ([`report::PlantReport`]).
//! - [`summary`]: the plant's part of `summary.json` (`plant.json`).
//! - [`output`]: the plant's CSVs, written row by row.
//! - [`probe`]: a one-shot noise-free probe of a preset's response (`piezogait probe`).

pub mod bank;
pub mod barrier;
pub mod config;
pub mod disturbance;
pub mod drive;
pub mod fields;
pub mod host;
pub mod inject;
pub mod live;
pub mod output;
pub mod pacer;
pub mod ports;
pub mod probe;
pub mod report;
pub mod robot;
pub mod summary;
pub mod timeline;
pub mod truth;

use std::path::Path;

use ipc_types::record::WriteError;

use barrier::LockstepError;
use fields::FieldError;
use host::PlantHost;
use ports::PlantPorts;
use summary::PlantSummary;

/// Why [`serve`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Config(#[from] FieldError),
    #[error(transparent)]
    Lockstep(#[from] LockstepError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The plant role over already-built `ports` (transport-agnostic): builds the plant of `host`,
/// runs the lockstep to the end of the run, and writes the plant's CSVs and `plant.json` into
/// `out_dir`.
pub fn serve(
    host: &PlantHost,
    ports: &mut PlantPorts,
    out_dir: &Path,
) -> Result<PlantSummary, ServeError> {
    serve_with_tap(host, ports, out_dir, None)
}

/// [`serve`], also offering every robot frame to `tap` (the live view's stream; never
/// waited on, never hashed).
pub fn serve_with_tap(
    host: &PlantHost,
    ports: &mut PlantPorts,
    out_dir: &Path,
    tap: Option<Box<dyn robot::frames::FrameTap>>,
) -> Result<PlantSummary, ServeError> {
    let lockstep =
        host::build_lockstep(&host.plant, &host.run)?.with_latency(host.run.seed, &host.latency);
    let records = output::CsvRecords::create(out_dir, host.run.robot, host.run.output_unit)?
        .with_frames(out_dir, lockstep.frame_header())?
        .with_tap(tap);
    let lockstep = lockstep.with_records(Box::new(records));
    let report = lockstep.run(ports)?;
    let mut summary = summary::summarize(&report, host.run.legs);
    summary.peak_rss_kib = ipc_types::run::peak_rss_kib();
    let path = out_dir.join("plant.json");
    let json = serde_json::to_vec_pretty(&summary).map_err(std::io::Error::other);
    json.and_then(|j| std::fs::write(&path, j))
        .map_err(|cause| WriteError { path, cause })?;
    Ok(summary)
}
