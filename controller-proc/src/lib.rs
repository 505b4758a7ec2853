//! The controller role: hosts the joint controllers of the `controllers` crate for one or more
//! legs and answers the plant's rendezvous for them. [`serve`] is the whole role over
//! already-built ports; the binary in `src/bin/` only creates the iceoryx2 ports for it, and
//! `piezogait --in-process` the crossbeam ones.
//!
//! - [`host`]: what a controller process is started with ([`host::ControllerHost`]), how it
//!   builds its joint controllers, and `controller-<p>.json`.
//! - [`records`]: the per-iteration CSVs (`iterations-<p>.csv`, `instants-<p>.csv`,
//!   `measured-<p>.csv`).
//! - [`shell`]: the lockstep answerer over the hosted legs' streams ([`shell::run`]).
//! - [`process`]: the iceoryx2 ports of a controller process and its readiness handshake.
//! - [`external`]: the public API for a controller written outside this workspace: implement
//!   [`controllers::api::JointController`], call [`external::serve`] from `main`.

pub mod external;
pub mod host;
pub mod process;
pub mod records;
pub mod shell;

use std::path::Path;
use std::time::Duration;

use host::{BuildError, ControllerHost, LegResult};
use ipc_types::record::WriteError;
use records::IterationsCsv;
use shell::{HostPorts, Jitter, ShellError};

/// Why [`serve`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    Shell(#[from] ShellError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Builds the joint controllers of one hosted leg (joint j = entry j).
pub type LegBuilder<'a> =
    &'a dyn Fn(
        &ControllerHost,
        usize,
    ) -> Result<Vec<Box<dyn controllers::api::JointController>>, BuildError>;

/// The controller role over already-built `ports` (transport-agnostic): builds the joint
/// controllers of every hosted leg, answers the plant until it shuts every leg down, writing
/// `iterations-<p>.csv` row by row as it goes, and `controller-<p>.json` at the end, into
/// `out_dir`.
pub fn serve(
    host: &ControllerHost,
    ports: &mut HostPorts,
    out_dir: &Path,
) -> Result<Vec<LegResult>, ServeError> {
    serve_with(host, ports, out_dir, &host::build_leg)
}

/// [`serve`] with the hosted legs' controllers built by `build` (an external controller's
/// factory, [`external::serve`]).
pub fn serve_with(
    host: &ControllerHost,
    ports: &mut HostPorts,
    out_dir: &Path,
    build: LegBuilder,
) -> Result<Vec<LegResult>, ServeError> {
    let joints = ports
        .legs
        .iter()
        .map(|l| build(host, l.leg))
        .collect::<Result<Vec<_>, _>>()?;
    let run = &host.run;
    let jitter = (run.jitter_us > 0).then(|| Jitter::new(Duration::from_micros(run.jitter_us)));
    let hosted: Vec<usize> = ports.legs.iter().map(|l| l.leg).collect();
    let mut csv = IterationsCsv::create(
        out_dir,
        host.proc_index,
        &hosted,
        run.robot,
        run.output_unit,
    )?;
    let mut rows = |r: &shell::IterationRecord| csv.row(r);
    let timeout = run.follower_timeout();
    let outcomes = shell::run(joints, ports, run.wait, timeout, jitter, &mut rows)?;
    csv.finish()?;
    host::write_results(out_dir, host.proc_index, &outcomes)?;
    Ok(outcomes.iter().map(host::leg_result).collect())
}
