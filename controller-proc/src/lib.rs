//! The controller role: hosts the joint controllers of the `controllers` crate for one or more
//! legs and answers the plant's rendezvous for them. [`serve`] is the whole role over
//! already-built ports; the binary in `src/bin/` only creates the iceoryx2 ports for it, and
//! `piezogait --in-process` the crossbeam ones.
//!
//! - [`host`]: what a controller process is started with ([`host::ControllerHost`]), how it
//!   builds its joint controllers, and what it writes (`controller-<p>.json`,
//!   `iterations-<p>.csv`).
//! - [`shell`]: the lockstep answerer over the hosted legs' streams ([`shell::run`]).

pub mod host;
pub mod shell;

use std::path::{Path, PathBuf};
use std::time::Duration;

use host::{BuildError, ControllerHost, LegResult};
use shell::{HostPorts, Jitter, ShellError};

/// Why [`serve`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    Shell(#[from] ShellError),
    #[error("writing the controller's results into {dir:?}: {source}")]
    Write {
        dir: PathBuf,
        source: std::io::Error,
    },
}

/// The controller role over already-built `ports` (transport-agnostic): builds the joint
/// controllers of every hosted leg, answers the plant until it shuts every leg down, and
/// writes `controller-<p>.json` and `iterations-<p>.csv` into `out_dir`.
pub fn serve(
    host: &ControllerHost,
    ports: &mut HostPorts,
    out_dir: &Path,
) -> Result<Vec<LegResult>, ServeError> {
    let joints = ports
        .legs
        .iter()
        .map(|l| host::build_leg(host, l.leg))
        .collect::<Result<Vec<_>, _>>()?;
    let run = &host.run;
    let jitter = (run.jitter_us > 0).then(|| Jitter::new(Duration::from_micros(run.jitter_us)));
    let outcomes = shell::run(joints, ports, run.wait, run.timeout(), jitter)?;
    host::write_outcomes(out_dir, host.proc_index, &outcomes).map_err(|source| {
        ServeError::Write {
            dir: out_dir.to_owned(),
            source,
        }
    })?;
    Ok(outcomes.iter().map(host::leg_result).collect())
}
