//! The run directory's CSV files, read by column name (a column a file lacks is skipped by
//! the caller, so an older run or a renamed header costs that series, not the recording).

use std::path::Path;

use anyhow::Context;

/// A CSV file: its header and rows of fields.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads `dir/name`; `Ok(None)` if the file does not exist (a run without such rows).
    pub fn read(dir: &Path, name: &str) -> anyhow::Result<Option<Table>> {
        let path = dir.join(name);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path:?}"))?;
        let mut lines = text.lines();
        let header = lines
            .next()
            .map(|h| h.split(',').map(str::to_owned).collect())
            .unwrap_or_default();
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Ok(Some(Table { header, rows }))
    }

    /// Index of column `name`.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The joint's number: `joint_index` (`joint` holds its name since issue 17), or `joint`
    /// in runs written before.
    pub fn joint_col(&self) -> Option<usize> {
        self.col("joint_index").or_else(|| self.col("joint"))
    }

    /// The name of output column `<stem>_<unit>` (`measured_rad`, `measured_1`), or the bare
    /// `stem` of runs written before units were in the names.
    pub fn output_name(&self, stem: &str) -> String {
        (["rad", "1"].iter())
            .map(|u| format!("{stem}_{u}"))
            .find(|n| self.col(n).is_some())
            .unwrap_or_else(|| stem.to_owned())
    }

    /// Field `c` of `row` as a number (NaN if absent or not a number).
    pub fn num(row: &[String], c: usize) -> f64 {
        row.get(c).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
    }
}
