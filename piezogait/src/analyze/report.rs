//! What every offline analysis (bounds, ha-region, saa-minima) does with its result: print it
//! and write its files through a staging directory next to `--out`, naming them at the end.

use std::path::Path;

use anyhow::Result;

use crate::analyze::args::say;
use crate::staging::Staging;

/// An offline analysis's result, as the command prints and writes it.
pub trait Report {
    /// What the command prints: the model's figures next to the dissertation's.
    fn text(&self) -> String;
    /// Writes the JSON and the plots into `staging`; returns the files' names.
    fn write(&self, staging: &Staging) -> Result<Vec<&'static str>>;
}

/// Stages `out` (failing before the work if it cannot), runs `analysis`, prints its report,
/// writes its files, moves them into place and names them.
pub fn print_and_write<R: Report>(out: &Path, analysis: impl FnOnce() -> Result<R>) -> Result<R> {
    let staging = Staging::beside(out)?;
    let r = analysis()?;
    say(&r.text());
    let files = r.write(&staging)?;
    let dir = staging.commit()?;
    say(&format!(
        "wrote {}/{{{}}}\n",
        dir.display(),
        files.join(",")
    ));
    Ok(r)
}
