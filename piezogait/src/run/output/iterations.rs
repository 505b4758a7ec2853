//! Merges the controller processes' `<stem>-<p>.csv` into one `<stem>.csv`, for each of
//! their files (`iterations`, `instants`, `measured`: [`controller_proc::records::STEMS`]).

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// Concatenates `<stem>-0.csv` … of `procs` controller processes into `<stem>.csv` (each
/// part removed), for every stem.
pub fn merge_csv(dir: &Path, procs: usize) -> Result<()> {
    for stem in controller_proc::records::STEMS {
        merge(dir, stem, procs)?;
    }
    Ok(())
}

fn merge(dir: &Path, stem: &str, procs: usize) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(dir.join(format!("{stem}.csv")))?);
    for p in 0..procs {
        let part = dir.join(format!("{stem}-{p}.csv"));
        let text = std::fs::read_to_string(&part).with_context(|| format!("reading {part:?}"))?;
        out.write_all(text.as_bytes())?;
        std::fs::remove_file(&part)?;
    }
    out.flush()?;
    Ok(())
}
