//! `run --view`: the live forwarder, an independent process (`piezogait-view live`) that reads
//! the plant's frames from the run's lossy iceoryx2 service and streams them to a rerun viewer
//! (see `viewer::live`). The launcher only starts it before the run's processes and, after the
//! run, gives it a bounded time to hand over what it has; it is never supervised as part of
//! the lockstep, and its failure (no viewer, a viewer that never reads) never fails the run.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

/// How long the forwarder gets after the run to pass on what it still holds.
pub const FINISH_WITHIN: Duration = Duration::from_secs(10);

/// The running forwarder.
pub struct Forwarder {
    child: Child,
}

/// Starts the forwarder for run `run_id` staged in `dir` (`scenario.toml` already there).
pub fn start(run_id: &str, dir: &Path) -> Result<Forwarder> {
    let bin = super::viewer_binary()?;
    let child = Command::new(bin)
        .arg("live")
        .args(["--run-id", run_id])
        .arg("--dir")
        .arg(dir)
        .env(
            ipc_types::run::LAUNCHER_PID_ENV,
            std::process::id().to_string(),
        )
        .stdin(Stdio::null())
        // Its one line (frames forwarded and lost, or why there is no view) is for the user.
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting piezogait-view live")?;
    Ok(Forwarder { child })
}

impl Forwarder {
    /// Waits up to `within` for the forwarder to finish (it ends at the plant's end-of-run
    /// marker), then stops it: never longer.
    pub fn finish(mut self, within: Duration) {
        let started = Instant::now();
        while started.elapsed() < within {
            if matches!(self.child.try_wait(), Ok(Some(_)) | Err(_)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        // A forwarder stopped mid-flush (a viewer that never reads) leaves its node and the
        // run's `frames` service behind: remove them, as for any dead process.
        ipc_types::transport::iox::cleanup_dead_nodes::<iceoryx2::prelude::ipc::Service>();
    }
}
