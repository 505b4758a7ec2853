//! Files a role writes row by row while the run goes (issue 16, defect 6): memory stays
//! bounded whatever the run length. A failed write (ENOSPC on a full disk) is an error naming
//! the file ([`WriteError`]), never a panic.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A write into `path` failed. The I/O error is part of the message and deliberately not a
/// `source()`: a chain printer (`{:#}` of anyhow) would print it a second time.
#[derive(Debug, thiserror::Error)]
#[error("writing {path:?}: {cause}")]
pub struct WriteError {
    pub path: PathBuf,
    pub cause: std::io::Error,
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
            Err(cause) => return Err(WriteError { path, cause }),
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
        write(&mut self.out).map_err(|cause| WriteError {
            path: self.path.clone(),
            cause,
        })
    }

    /// Flushes what is buffered.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        self.out.flush().map_err(|cause| WriteError {
            path: self.path.clone(),
            cause,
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
            text.contains("/dev/full") && e.cause.raw_os_error() == Some(28),
            "{text}"
        );
        let mut lazy = LazyCsv::new("/dev/full".into(), "h");
        lazy.row(|w| writeln!(w, "1")).unwrap();
        let e = lazy.finish().unwrap_err();
        assert_eq!(e.cause.raw_os_error(), Some(libc::ENOSPC), "{e}");
    }

    /// The message with its `source()` chain, as `{:#}` of anyhow prints it: the cause of a
    /// full disk must appear once (it appeared twice: in the message and as the source).
    #[test]
    fn a_write_error_with_its_chain_names_the_cause_once() {
        let mut f = CsvFile::create("/dev/full".into(), "").unwrap();
        let e = f
            .row(|w| writeln!(w, "{}", "x".repeat(100_000)))
            .unwrap_err();
        let mut text = e.to_string();
        let mut s = std::error::Error::source(&e);
        while let Some(c) = s {
            text += &format!(": {c}");
            s = c.source();
        }
        assert_eq!(text.matches("No space left on device").count(), 1, "{text}");
    }
}
