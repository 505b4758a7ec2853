//! `piezogait-view`: the binary behind `piezogait view` (it links rerun, which the default
//! build leaves out).
//!
//! - `piezogait-view rrd RUN_DIR --out FILE.rrd [--screenshot PNG]`: a finished run's recording.
//! - `piezogait-view live --run-id ID --dir DIR [--addr HOST:PORT]`: the live forwarder that
//!   `piezogait run --view` starts (see [`viewer::live`]).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Duration;

use anyhow::{Context, bail};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // iceoryx2's own warnings (no config file) are noise on the run's stderr.
    ipc_types::transport::iox::quiet_logs();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed stderr has nowhere to report to: ignore the failed write.
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "piezogait-view: {e:#}");
            ExitCode::FAILURE
        }
    }
}

const USAGE: &str = "usage: piezogait-view rrd RUN_DIR --out FILE.rrd [--screenshot PNG] | \
                     piezogait-view live --run-id ID --dir DIR [--addr HOST:PORT]";

fn flag(args: &[String], name: &str) -> anyhow::Result<Option<PathBuf>> {
    match args.iter().position(|a| a == name) {
        None => Ok(None),
        Some(i) => match args.get(i + 1) {
            Some(v) => Ok(Some(PathBuf::from(v))),
            None => bail!("{name} needs a value; {USAGE}"),
        },
    }
}

fn run(args: &[String]) -> anyhow::Result<()> {
    match args.first().map(String::as_str) {
        Some("rrd") => {
            let dir = args.get(1).map(PathBuf::from).context(USAGE)?;
            let out = flag(args, "--out")?.context(USAGE)?;
            viewer::write_rrd(&dir, &out)?;
            if let Some(png) = flag(args, "--screenshot")? {
                screenshot(&out, &png)?;
            }
            Ok(())
        }
        Some("live") => {
            let id = flag(args, "--run-id")?.context(USAGE)?;
            let dir = flag(args, "--dir")?.context(USAGE)?;
            let addr = flag(args, "--addr")?.map(|a| a.display().to_string());
            let addr = addr.as_deref().unwrap_or(viewer::live::VIEWER_ADDR);
            let id = id.to_string_lossy();
            // A missing viewer is not the run's failure: say why and leave.
            match viewer::live::forward(&id, &dir, addr, Duration::from_secs(3)) {
                Ok((sent, lost)) => viewer::live::tracing_free_note(&format!(
                    "live view: {sent} frames forwarded to {addr}, {lost} lost on the way"
                )),
                Err(e) => viewer::live::tracing_free_note(&format!("no live view: {e:#}")),
            }
            Ok(())
        }
        _ => bail!("{USAGE}"),
    }
}

/// Renders `png` from `rrd` with the real viewer, headless (`rerun` 0.36.3 on PATH; on a
/// machine without a GPU it needs a software Vulkan driver such as mesa-vulkan-drivers).
fn screenshot(rrd: &Path, png: &Path) -> anyhow::Result<()> {
    let status = Command::new("rerun")
        .args([
            "--headless",
            // Its own port: with the default one, a viewer already running there (a `run --view`
            // in another shell) is handed the file instead and no PNG is written.
            "--port",
            "auto",
            "--window-size",
            "1600x1000",
            "--screenshot-to",
        ])
        .arg(png)
        .arg(rrd)
        .stdin(std::process::Stdio::null())
        .status();
    match status {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "--screenshot needs the rerun viewer on PATH: `pip install rerun-sdk==0.36.3` (in a \
             venv), and without a GPU `apt-get install -y mesa-vulkan-drivers`; {} was written",
            rrd.display()
        ),
        Err(e) => bail!("starting rerun: {e}"),
        Ok(s) if !s.success() => bail!("rerun --screenshot-to {} failed ({s})", png.display()),
        Ok(_) => Ok(()),
    }
}
