//! Seeing a run (issue 13). The launcher never links rerun (its crate alone takes ~12 minutes
//! to build on 2 cores): `piezogait view` and `run --view` call the `piezogait-view` binary of
//! the `viewer` crate, built on request (`cargo build --release -p viewer`), found next to this
//! executable. The preview animation needs no viewer ([`preview`]).

pub mod live;
pub mod preview;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::say::sayln;
use crate::staging;

/// The viewer binary's name.
pub const VIEWER_BIN: &str = "piezogait-view";

/// What to do when the viewer binary is missing.
pub const HOW_TO_GET_IT: &str = "the rerun viewer support is not built by default (the rerun \
crate takes about 12 minutes to build on 2 cores): build it with `cargo build --release -p \
viewer`, which puts piezogait-view next to piezogait";

/// `piezogait view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A finished run's directory (e.g. out/hexapod-rough/latest).
    pub run_dir: PathBuf,
    /// Where to write the rerun recording. Default: RUN_DIR.rrd beside the run directory.
    #[arg(long, value_name = "FILE.rrd")]
    pub out: Option<PathBuf>,
    /// Also render a PNG with the real viewer (`rerun` 0.36.3 on PATH, headless).
    #[arg(long, value_name = "PNG")]
    pub screenshot: Option<PathBuf>,
}

/// The viewer binary next to this executable, or the error saying how to build it.
pub fn viewer_binary() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the piezogait executable")?;
    let bin = exe.with_file_name(VIEWER_BIN);
    if bin.is_file() {
        Ok(bin)
    } else {
        bail!("{} not found: {HOW_TO_GET_IT}", bin.display())
    }
}

/// The default recording path of `run_dir`: `<run_dir>.rrd` beside it (never inside: the
/// run directory holds only what the run wrote).
pub fn default_out(run_dir: &Path) -> PathBuf {
    let trimmed = run_dir.components().as_path().to_path_buf();
    let mut name = trimmed
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "run".into());
    name.push(".rrd");
    trimmed.with_file_name(name)
}

/// `piezogait view RUN_DIR [--out FILE.rrd] [--screenshot PNG]`.
pub fn command(a: &ViewArgs) -> Result<()> {
    if !a.run_dir.join("scenario.toml").is_file() {
        bail!(
            "RUN_DIR {}: not a finished run directory (no scenario.toml); allowed: a directory \
             `piezogait run` wrote, e.g. out/hexapod-rough/latest",
            a.run_dir.display()
        );
    }
    let bin = viewer_binary()?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.run_dir));
    // The viewer writes into stagings: a user's own file of that name is refused before the
    // work, and a failed viewer leaves nothing (issue 25, defect 2).
    let (rrd, rrd_name) = staging::file_staging(&out)?;
    let png = a
        .screenshot
        .as_ref()
        .map(|p| screenshot_staging(p, &out, &rrd));
    let png = png.transpose()?;
    let mut cmd = Command::new(bin);
    cmd.arg("rrd").arg(&a.run_dir);
    cmd.arg("--out").arg(rrd.path(&rrd_name));
    if let Some((own, name)) = &png {
        cmd.arg("--screenshot")
            .arg(own.as_ref().unwrap_or(&rrd).path(name));
    }
    let status = cmd
        .stdin(Stdio::null())
        .status()
        .context("starting piezogait-view")?;
    if !status.success() {
        bail!("piezogait-view failed ({status})");
    }
    rrd.commit()?;
    if let Some((Some(own), _)) = png {
        own.commit()?;
    }
    sayln!(
        "recording: {} (open it with `rerun {}`)",
        out.display(),
        out.display()
    );
    if let Some(png) = &a.screenshot {
        sayln!("screenshot: {}", png.display());
    }
    Ok(())
}

/// Where the screenshot `png` is staged: in the recording's staging `rrd` when it goes into
/// the same directory (one staging per directory: a second would wait for the first's lock),
/// else in its own (the `Some`).
fn screenshot_staging(
    png: &Path,
    rrd_out: &Path,
    rrd: &staging::Staging,
) -> Result<(Option<staging::Staging>, String)> {
    let dir = |p: &Path| {
        let d = p.parent().filter(|d| !d.as_os_str().is_empty());
        std::fs::canonicalize(d.unwrap_or(Path::new("."))).ok()
    };
    if dir(png).is_some() && dir(png) == dir(rrd_out) {
        let name = png.file_name().and_then(|n| n.to_str()).with_context(|| {
            format!("--screenshot {}: allowed a UTF-8 file path", png.display())
        })?;
        rrd.refuse_foreign(&[name])?;
        return Ok((None, name.to_owned()));
    }
    let (own, name) = staging::file_staging(png)?;
    Ok((Some(own), name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recording_goes_beside_the_run_directory() {
        assert_eq!(
            default_out(Path::new("out/hexapod-rough/latest/")),
            PathBuf::from("out/hexapod-rough/latest.rrd")
        );
        assert_eq!(default_out(Path::new("r1")), PathBuf::from("r1.rrd"));
    }
}
