//! Files a role writes row by row while the run goes (issue 16, defect 6): memory stays
//! bounded whatever the run length. A failed write (ENOSPC on a full disk) is an error naming
//! the file ([`WriteError`]), never a panic.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A write into `path` failed.
#[derive(Debug, thiserror::Error)]
#[error("writing {path:?}: {source}")]
pub struct WriteError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

/// A buffered CSV file: a header line, then rows as they come.
pub struct CsvFile {
    path: PathBuf,
    out: BufWriter<File>,
}

impl CsvFile {
    /// Creates (or truncates) `path` and writes the line `header` (none if it is empty).
    pub fn create(path: PathBuf, header: &str) -> Result<CsvFile, WriteError> {
        let file = File::create(&path);
        let mut f = match file {
            Ok(f) => CsvFile {
                out: BufWriter::with_capacity(64 * 1024, f),
                path,
            },
            Err(source) => return Err(WriteError { path, source }),
        };
        if !header.is_empty() {
            f.row(|w| writeln!(w, "{header}"))?;
        }
        Ok(f)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one row (`write` writes it, newline included).
    pub fn row(
        &mut self,
        write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
    ) -> Result<(), WriteError> {
        write(&mut self.out).map_err(|source| WriteError {
            path: self.path.clone(),
            source,
        })
    }

    /// Flushes what is buffered.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        self.out.flush().map_err(|source| WriteError {
            path: self.path.clone(),
            source,
        })
    }
}

/// A CSV file created at its first row: runs without such rows leave no file.
pub struct LazyCsv {
    path: PathBuf,
    header: String,
    file: Option<CsvFile>,
}

impl LazyCsv {
    pub fn new(path: PathBuf, header: impl Into<String>) -> Self {
        LazyCsv {
            path,
            header: header.into(),
            file: None,
        }
    }

    pub fn row(
        &mut self,
        write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
    ) -> Result<(), WriteError> {
        let file = match &mut self.file {
            Some(f) => f,
            None => self
                .file
                .insert(CsvFile::create(self.path.clone(), &self.header)?),
        };
        file.row(write)
    }

    pub fn finish(&mut self) -> Result<(), WriteError> {
        self.file.as_mut().map_or(Ok(()), CsvFile::finish)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// /dev/full fails every write with ENOSPC: the error names the file, nothing panics.
    #[test]
    fn a_full_disk_is_an_error_naming_the_file() {
        let mut f = CsvFile::create("/dev/full".into(), "a,b").unwrap();
        let big = "x".repeat(100_000);
        let e = f.row(|w| writeln!(w, "{big}")).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("/dev/full") && e.source.raw_os_error() == Some(28),
            "{text}"
        );
        let mut lazy = LazyCsv::new("/dev/full".into(), "h");
        lazy.row(|w| writeln!(w, "1")).unwrap();
        let e = lazy.finish().unwrap_err();
        assert_eq!(e.source.raw_os_error(), Some(libc::ENOSPC), "{e}");
    }
}
