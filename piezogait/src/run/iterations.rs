//! Merges the controller processes' `iterations-<p>.csv` into one `iterations.csv`.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// Concatenates `iterations-0.csv` … of `procs` controller processes into `iterations.csv`
/// (each part removed).
pub fn merge_csv(dir: &Path, procs: usize) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(dir.join("iterations.csv"))?);
    for p in 0..procs {
        let part = dir.join(format!("iterations-{p}.csv"));
        let text = std::fs::read_to_string(&part).with_context(|| format!("reading {part:?}"))?;
        out.write_all(text.as_bytes())?;
        std::fs::remove_file(&part)?;
    }
    out.flush()?;
    Ok(())
}
