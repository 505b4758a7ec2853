//! Committing staged files into an existing directory as one transaction: the files an
//! earlier command of the same owner wrote there (and those the new files replace) move into
//! a hidden backup directory, the new files move in, the manifest is rewritten; if any step
//! fails, every move is undone, so the directory holds either the old results or the new
//! ones, never a mix. Every error names the path it failed on.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::manifest::{self, Manifest};

/// One staged commit into `out`.
pub struct Swap<'a> {
    pub out: &'a Path,
    pub staged: &'a Path,
    /// The manifest owner of the new files.
    pub owner: &'a str,
    /// Unique within `out` (names the backup directory and the manifest's temporary file).
    pub tag: &'a str,
    /// Staged files never moved into `out`.
    pub scratch: fn(&str) -> bool,
    /// A run: retire every file `owner` wrote into `out` earlier (the whole earlier run,
    /// stale plots included). Otherwise (an analysis, whose files have fixed names such as
    /// `bounds.json`): replace the files of the same names that piezogait wrote, and nothing
    /// else.
    pub replace_owned: bool,
}

/// The first of `names` that exists in `out` but piezogait did not write there.
pub fn foreign(
    out: &Path,
    m: &Manifest,
    names: impl IntoIterator<Item = String>,
) -> Option<PathBuf> {
    names
        .into_iter()
        .filter(|n| !m.lists(n))
        .map(|n| out.join(n))
        .find(|p| std::fs::symlink_metadata(p).is_ok())
}

/// The error for a file in the way that piezogait did not write.
pub fn refuse_foreign(p: &Path) -> anyhow::Error {
    anyhow::anyhow!(
        "{} exists and was not written by piezogait (it is not in the directory's {}); move \
         it or choose another --out (nothing was changed)",
        p.display(),
        manifest::NAME
    )
}

fn rename(from: &Path, to: &Path) -> Result<()> {
    std::fs::rename(from, to)
        .with_context(|| format!("moving {} to {}", from.display(), to.display()))
}

impl Swap<'_> {
    /// The staged file names to move in, sorted.
    fn new_names(&self) -> Result<Vec<String>> {
        let mut names = Vec::new();
        let read = std::fs::read_dir(self.staged)
            .with_context(|| format!("reading {}", self.staged.display()))?;
        for entry in read {
            let entry = entry.with_context(|| format!("reading {}", self.staged.display()))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if !(self.scratch)(&name) && name != manifest::NAME {
                names.push(name);
            }
        }
        names.sort();
        Ok(names)
    }

    /// Runs the transaction (see the module doc).
    pub fn commit(&self) -> Result<()> {
        let old = Manifest::read(self.out)?;
        let new = self.new_names()?;
        if let Some(p) = foreign(self.out, &old, new.iter().cloned()) {
            return Err(refuse_foreign(&p));
        }
        let mut retire: Vec<String> = if self.replace_owned {
            old.owned_by(self.owner).map(str::to_owned).collect()
        } else {
            Vec::new()
        };
        retire.extend(
            new.iter()
                .filter(|n| std::fs::symlink_metadata(self.out.join(n)).is_ok())
                .cloned(),
        );
        retire.sort();
        retire.dedup();
        let backup = self.out.join(format!(".previous-{}", self.tag));
        std::fs::create_dir(&backup).with_context(|| format!("creating {}", backup.display()))?;
        let (mut retired, mut placed) = (Vec::new(), Vec::new());
        let done = self.apply(&old, &retire, &new, &backup, &mut retired, &mut placed);
        match done {
            Ok(()) => {
                // The old results are no longer referenced; failing to delete them loses
                // nothing, so it is not an error of the commit.
                let _ = std::fs::remove_dir_all(&backup);
                Ok(())
            }
            Err(e) => match self.undo(&retired, &placed, &backup) {
                Ok(()) => Err(e.context(format!(
                    "committing into {}: nothing was changed there",
                    self.out.display()
                ))),
                Err(u) => bail!(
                    "{e:#}; restoring {} failed too ({u:#}): the earlier results are in {}",
                    self.out.display(),
                    backup.display()
                ),
            },
        }
    }

    fn apply(
        &self,
        old: &Manifest,
        retire: &[String],
        new: &[String],
        backup: &Path,
        retired: &mut Vec<String>,
        placed: &mut Vec<String>,
    ) -> Result<()> {
        for n in retire {
            let p = self.out.join(n);
            if std::fs::symlink_metadata(&p).is_ok() {
                rename(&p, &backup.join(n))?;
                retired.push(n.clone());
            }
        }
        for n in new {
            rename(&self.staged.join(n), &self.out.join(n))?;
            placed.push(n.clone());
        }
        old.replaced(retire, self.owner, new)
            .write(self.out, self.tag)
    }

    fn undo(&self, retired: &[String], placed: &[String], backup: &Path) -> Result<()> {
        for n in placed.iter().rev() {
            rename(&self.out.join(n), &self.staged.join(n))?;
        }
        for n in retired.iter().rev() {
            rename(&backup.join(n), &self.out.join(n))?;
        }
        std::fs::remove_dir(backup).with_context(|| format!("removing {}", backup.display()))
    }
}
