//! Staged output, the one type every command writes its results through: files go into a
//! hidden staging directory and are moved into the output directory only when all of them
//! were written, so an error leaves nothing half-written (and no directory this command
//! created).
//!
//! Two placements, one behaviour:
//! * [`Staging::beside`] (analyses): `PARENT/.NAME.partial-PID-N` next to `--out`; a commit
//!   renames the whole directory into place when `--out` does not exist, else moves the files
//!   one by one, replacing files of the same names and leaving others alone.
//! * [`Staging::inside`] (runs): `OUT/.partial-RUN_ID`, so the run's processes write on the
//!   output directory's file system; with [`Staging::replacing`] a commit first removes what
//!   an earlier run left there, and [`Staging::skipping`] keeps scratch files out.
//!
//! [`scratch_dir`] names the temporary directories batches of runs use.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A staging directory and the output directory it becomes. Dropped uncommitted, it removes
/// the staging directory and every directory it created.
pub struct Staging {
    out: PathBuf,
    dir: PathBuf,
    /// Directories this staging created, deepest first (removed again unless committed).
    created: Vec<PathBuf>,
    /// Files already in the output directory that a commit removes first.
    replaces: fn(&str) -> bool,
    /// Staged files that are never moved into the output directory.
    scratch: fn(&str) -> bool,
    done: bool,
}

/// `p` and those of its ancestors that do not exist yet, deepest first.
fn missing_dirs(p: &Path) -> Vec<PathBuf> {
    let mut created = Vec::new();
    let mut p = p;
    while !p.exists() {
        created.push(p.to_owned());
        match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => p = q,
            _ => break,
        }
    }
    created
}

fn nothing(_: &str) -> bool {
    false
}

impl Staging {
    /// Staging next to `out` (an analysis's `--out`), which must be a directory path.
    pub fn beside(out: &Path) -> Result<Self> {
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
        let created = missing_dirs(&parent);
        std::fs::create_dir_all(&parent).with_context(|| format!("creating {parent:?}"))?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = parent.join(format!(".{name}.partial-{}-{n}", std::process::id()));
        let staged = Self::new(out, dir, created);
        std::fs::create_dir(&staged.dir).with_context(|| format!("creating {:?}", staged.dir))?;
        Ok(staged)
    }

    /// Staging inside `out` (a run's output directory, created here), named after the run.
    pub fn inside(out: &Path, run_id: &str) -> Result<Self> {
        let created = missing_dirs(out);
        std::fs::create_dir_all(out).with_context(|| format!("creating {out:?}"))?;
        let staged = Self::new(out, out.join(format!(".partial-{run_id}")), created);
        std::fs::create_dir_all(&staged.dir)
            .with_context(|| format!("creating {:?}", staged.dir))?;
        Ok(staged)
    }

    fn new(out: &Path, dir: PathBuf, created: Vec<PathBuf>) -> Self {
        Self {
            out: out.to_owned(),
            dir,
            created,
            replaces: nothing,
            scratch: nothing,
            done: false,
        }
    }

    /// On commit, first remove the output directory's files that `earlier` matches (by file
    /// name): what an earlier command left there that would otherwise mix with these results.
    pub fn replacing(mut self, earlier: fn(&str) -> bool) -> Self {
        self.replaces = earlier;
        self
    }

    /// Never move staged files that `scratch` matches (by file name) into the output.
    pub fn skipping(mut self, scratch: fn(&str) -> bool) -> Self {
        self.scratch = scratch;
        self
    }

    /// The staging directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where to write the staged file `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes the staged file `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let p = self.path(name);
        std::fs::write(&p, bytes).with_context(|| format!("writing {p:?}"))
    }

    /// Moves the staged files into the output directory (see the module doc); returns it.
    pub fn commit(mut self) -> Result<PathBuf> {
        if !self.out.exists() {
            self.remove_scratch()?;
            std::fs::rename(&self.dir, &self.out)
                .with_context(|| format!("moving results into {:?}", self.out))?;
        } else {
            for entry in std::fs::read_dir(&self.out)? {
                let entry = entry?;
                let name = entry.file_name().to_string_lossy().into_owned();
                if (self.replaces)(&name) && entry.path().is_file() {
                    std::fs::remove_file(entry.path())?;
                }
            }
            for entry in std::fs::read_dir(&self.dir)? {
                let entry = entry?;
                let name = entry.file_name();
                let n = name.to_string_lossy();
                if !(self.scratch)(&n) {
                    std::fs::rename(entry.path(), self.out.join(&name))
                        .with_context(|| format!("moving {n} into {:?}", self.out))?;
                }
            }
            std::fs::remove_dir_all(&self.dir)?;
        }
        self.done = true;
        Ok(self.out.clone())
    }

    fn remove_scratch(&self) -> Result<()> {
        for entry in std::fs::read_dir(&self.dir)? {
            let entry = entry?;
            if (self.scratch)(&entry.file_name().to_string_lossy()) {
                std::fs::remove_file(entry.path())?;
            }
        }
        Ok(())
    }
}

/// A fresh scratch directory path (not created) under the system temp dir, unique within
/// this process: batches of runs (sweeps, comparisons, planning grids, benchmarks) run there
/// and remove it, so two batches never share one.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("piezogait-{tag}-{}-{n}", std::process::id()))
}

impl Drop for Staging {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("piezogait-staging-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn dropped_uncommitted_leaves_nothing_it_created() {
        for inside in [false, true] {
            let root = scratch(&format!("drop-{inside}"));
            let out = root.join("a/b/out");
            {
                let s = if inside {
                    Staging::inside(&out, "r1").unwrap()
                } else {
                    Staging::beside(&out).unwrap()
                };
                s.write("x.json", b"{}").unwrap();
            }
            assert!(!root.exists(), "inside {inside}: {root:?} left");
        }
    }

    #[test]
    fn a_run_replaces_an_earlier_run_and_skips_scratch() {
        let out = scratch("run");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("old.csv"), "old").unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let s = Staging::inside(&out, "r2")
            .unwrap()
            .replacing(|n| n.ends_with(".csv"))
            .skipping(|n| n.ends_with(".host.json"));
        s.write("new.csv", b"new").unwrap();
        s.write("plant.host.json", b"{}").unwrap();
        s.commit().unwrap();
        assert_eq!(names(&out), ["new.csv", "notes.txt"]);
        std::fs::remove_dir_all(out).unwrap();
    }
}
