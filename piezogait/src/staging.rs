//! Staged output: files are written into a hidden directory next to `--out` and moved into
//! place only when all of them were written, so an error leaves nothing half-written (and no
//! directory this command created).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

pub struct Staged {
    out: PathBuf,
    dir: PathBuf,
    /// Ancestors of `out` this command created, deepest first (removed again on failure).
    created: Vec<PathBuf>,
    files: Vec<String>,
    done: bool,
}

impl Staged {
    pub fn new(out: &Path) -> Result<Self> {
        if out.exists() && !out.is_dir() {
            bail!(
                "--out {}: allowed a directory (this is a file)",
                out.display()
            );
        }
        let name = out
            .file_name()
            .with_context(|| format!("--out {}: allowed a directory path", out.display()))?
            .to_string_lossy()
            .into_owned();
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        let mut created = Vec::new();
        let mut p = parent.as_path();
        while !p.exists() {
            created.push(p.to_owned());
            match p.parent() {
                Some(q) if !q.as_os_str().is_empty() => p = q,
                _ => break,
            }
        }
        std::fs::create_dir_all(&parent).with_context(|| format!("creating {parent:?}"))?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = parent.join(format!(".{name}.partial-{}-{n}", std::process::id()));
        let staged = Self {
            out: out.to_owned(),
            dir,
            created,
            files: Vec::new(),
            done: false,
        };
        std::fs::create_dir(&staged.dir).with_context(|| format!("creating {:?}", staged.dir))?;
        Ok(staged)
    }

    /// Where to write the staged file `name` (recorded for the move).
    pub fn path(&mut self, name: &str) -> PathBuf {
        self.files.push(name.to_owned());
        self.dir.join(name)
    }

    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let p = self.path(name);
        std::fs::write(&p, bytes).with_context(|| format!("writing {p:?}"))
    }

    /// Moves the staged files into `--out`: the whole directory when `--out` does not exist,
    /// else file by file, replacing files of the same names and leaving others alone.
    pub fn commit(mut self) -> Result<PathBuf> {
        if !self.out.exists() {
            std::fs::rename(&self.dir, &self.out)
                .with_context(|| format!("moving results into {:?}", self.out))?;
        } else {
            for f in &self.files {
                std::fs::rename(self.dir.join(f), self.out.join(f))
                    .with_context(|| format!("moving {f} into {:?}", self.out))?;
            }
            std::fs::remove_dir_all(&self.dir)?;
        }
        self.done = true;
        Ok(self.out.clone())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.dir);
        for p in &self.created {
            let _ = std::fs::remove_dir(p);
        }
    }
}
