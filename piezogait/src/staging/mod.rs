//! Staged output, the one type every command writes its results through: files go into a
//! hidden staging directory and reach the output directory only when all of them were
//! written, so an error leaves nothing half-written (and no directory this command created).
//!
//! Placements:
//! * [`Staging::new_run`] (a run's default): `PARENT/.partial-RUN_ID`, renamed whole to
//!   `PARENT/RUN_ID` on commit (one atomic rename); `PARENT/latest` then points at it.
//! * [`Staging::inside`] (a run's `--out DIR`): `DIR/.partial-RUN_ID`, so the run's processes
//!   write on the output directory's file system.
//! * [`Staging::beside`] (analyses): `PARENT/.NAME.partial-PID-N` next to `--out` (created
//!   here if missing).
//!
//! One writer at a time per output directory: a staging into `--out` holds its [`lock`]
//! from creation to commit, so a second command into it is refused at once, naming the
//! directory and the holder's pid (a new run directory is its run's alone and takes none).
//!
//! Into an existing directory a commit is a transaction ([`swap`]): the files it replaces
//! move into a backup, the new ones move in, and any failure undoes every move. Each output
//! directory keeps a [`manifest`] of the files piezogait wrote there. No commit touches a
//! file piezogait did not write: one in the way of a new file refuses the commit, changing
//! nothing (and [`Staging::refuse_foreign`] refuses it before the work). A run's commit
//! replaces every file an earlier run wrote there; an analysis's replaces the files of the
//! names it writes (`bounds.json`, …) and nothing else.
//!
//! [`scratch_dir`] names the temporary directories batches of runs use.

pub mod lock;
pub mod manifest;
pub mod swap;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};

use lock::DirLock;
use manifest::Manifest;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// The manifest owner of a run's files (an analysis's files are owned by `analysis`).
const RUN_OWNER: &str = "run";

/// Where the staged files go.
enum Target {
    /// Directly into this directory (`--out`).
    Dir(PathBuf),
    /// A new directory `parent/name`; `latest` then points at it if asked.
    NewRun {
        parent: PathBuf,
        name: String,
        latest: bool,
    },
}

/// A staging directory and the output directory it becomes. Dropped uncommitted, it removes
/// the staging directory and every directory it created.
pub struct Staging {
    target: Target,
    dir: PathBuf,
    /// Directories this staging created, deepest first (removed again unless committed).
    created: Vec<PathBuf>,
    /// Manifest owner of the staged files.
    owner: &'static str,
    /// Staged files that are never moved into the output directory.
    scratch: fn(&str) -> bool,
    /// Unique among stagings into the same directory.
    tag: String,
    /// The output directory's lock, held until committed or dropped.
    lock: Option<DirLock>,
    done: bool,
}

/// `p` and those of its ancestors that do not exist yet, deepest first.
fn missing_dirs(p: &Path) -> Vec<PathBuf> {
    let mut created = Vec::new();
    let mut p = p;
    while std::fs::symlink_metadata(p).is_err() {
        created.push(p.to_owned());
        match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => p = q,
            _ => break,
        }
    }
    created
}

/// Creates `dir` and its missing ancestors; returns those it created, deepest first. The
/// error names `what` (the flag or role of the directory) and the path.
fn create_dirs(dir: &Path, what: &str) -> Result<Vec<PathBuf>> {
    let created = missing_dirs(dir);
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{what} {}: cannot create it", dir.display()))?;
    if !dir.is_dir() {
        bail!(
            "{what} {}: allowed a directory (this is a file)",
            dir.display()
        );
    }
    Ok(created)
}

fn nothing(_: &str) -> bool {
    false
}

fn unique_tag() -> String {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{}-{n}", std::process::id())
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
        let created = create_dirs(out, "--out")?;
        let tag = unique_tag();
        let dir = parent.join(format!(".{name}.partial-{tag}"));
        let mut staged = Self::new(Target::Dir(out.to_owned()), dir, created, tag);
        staged.lock = Some(DirLock::acquire(out)?);
        std::fs::create_dir(&staged.dir).with_context(|| {
            format!(
                "--out {}: cannot write beside it ({})",
                out.display(),
                staged.dir.display()
            )
        })?;
        Ok(staged)
    }

    /// Staging inside `out` (a run's `--out`, created here if missing), named after the run.
    /// The run's files are `produces` (by file name): if `out` already holds such a file that
    /// piezogait did not write, the run is refused before it starts.
    pub fn inside(out: &Path, run_id: &str, produces: fn(&str) -> bool) -> Result<Self> {
        if out.exists() && !out.is_dir() {
            bail!(
                "--out {}: allowed a directory (this is a file)",
                out.display()
            );
        }
        let created = create_dirs(out, "--out")?;
        let dir = out.join(format!(".partial-{run_id}"));
        let mut staged = Self::new(Target::Dir(out.to_owned()), dir, created, run_id.to_owned());
        staged.owner = RUN_OWNER;
        // Locked first: another writer's files, half moved in, are not a user's.
        staged.lock = Some(DirLock::acquire(out)?);
        let m = Manifest::read(out)?;
        let read = std::fs::read_dir(out)
            .with_context(|| format!("--out {}: cannot read it", out.display()))?;
        let names = read
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| produces(n));
        if let Some(p) = swap::foreign(out, &m, names) {
            return Err(swap::refuse_foreign(&p));
        }
        std::fs::create_dir(&staged.dir)
            .with_context(|| format!("creating {}", staged.dir.display()))?;
        Ok(staged)
    }

    /// Staging for a new run directory `parent/run_id` (the default placement of a run);
    /// with `latest`, `parent/latest` points at it once committed.
    pub fn new_run(parent: &Path, run_id: &str, latest: bool) -> Result<Self> {
        let created = create_dirs(parent, "output directory")?;
        let target = Target::NewRun {
            parent: parent.to_owned(),
            name: run_id.to_owned(),
            latest,
        };
        let dir = parent.join(format!(".partial-{run_id}"));
        let mut staged = Self::new(target, dir, created, run_id.to_owned());
        staged.owner = RUN_OWNER;
        std::fs::create_dir(&staged.dir)
            .with_context(|| format!("creating {}", staged.dir.display()))?;
        Ok(staged)
    }

    fn new(target: Target, dir: PathBuf, created: Vec<PathBuf>, tag: String) -> Self {
        Self {
            target,
            dir,
            created,
            owner: "analysis",
            scratch: nothing,
            tag,
            lock: None,
            done: false,
        }
    }

    /// Fails now, naming the file, if the output directory holds one of `names` (what this
    /// command will write) that piezogait did not write: the commit would refuse it, but
    /// only after the work.
    pub fn refuse_foreign<S: AsRef<str>>(&self, names: &[S]) -> Result<()> {
        let out = self.out();
        let m = Manifest::read(&out)?;
        let names = names.iter().map(|n| n.as_ref().to_owned());
        match swap::foreign(&out, &m, names) {
            Some(p) => Err(swap::refuse_foreign(&p)),
            None => Ok(()),
        }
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
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))
    }

    /// Where a commit puts the results.
    pub fn out(&self) -> PathBuf {
        match &self.target {
            Target::Dir(out) => out.clone(),
            Target::NewRun { parent, name, .. } => parent.join(name),
        }
    }

    /// Moves the staged files into the output directory (see the module doc); returns it.
    pub fn commit(mut self) -> Result<PathBuf> {
        let out = self.out();
        let inside = self.dir.parent() == Some(out.as_path());
        let whole = matches!(self.target, Target::NewRun { .. })
            || (!inside && std::fs::symlink_metadata(&out).is_err());
        if whole {
            self.seal()?;
            std::fs::rename(&self.dir, &out)
                .with_context(|| format!("moving {} to {}", self.dir.display(), out.display()))?;
        } else {
            swap::Swap {
                out: &out,
                staged: &self.dir,
                owner: self.owner,
                tag: &self.tag,
                scratch: self.scratch,
                replace_owned: self.owner == RUN_OWNER,
            }
            .commit()?;
            // The results are in place; scratch left in the staging directory is not theirs.
            let _ = std::fs::remove_dir_all(&self.dir);
        }
        self.done = true;
        if let Target::NewRun {
            parent,
            name,
            latest: true,
        } = &self.target
        {
            point_latest(parent, name);
        }
        Ok(out)
    }

    /// Removes scratch files from the staging directory and writes its manifest: the staged
    /// directory becomes the output directory as it is.
    fn seal(&self) -> Result<()> {
        let mut names = Vec::new();
        let read = std::fs::read_dir(&self.dir)
            .with_context(|| format!("reading {}", self.dir.display()))?;
        for entry in read {
            let entry = entry.with_context(|| format!("reading {}", self.dir.display()))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if (self.scratch)(&name) {
                let p = entry.path();
                std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
            } else {
                names.push(name);
            }
        }
        names.sort();
        Manifest::default()
            .replaced(&[], self.owner, &names)
            .write(&self.dir, &self.tag)
    }
}

/// The directory a single result file `out` (a benchmark's report) goes into, and its name.
fn split_file(out: &Path) -> Result<(PathBuf, String)> {
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("--out {}: allowed a UTF-8 file path", out.display()))?;
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    // `.` and `..` name no directory to stage beside: their real path does.
    let dir = match dir.file_name() {
        Some(_) => dir,
        None => std::fs::canonicalize(&dir).with_context(|| {
            format!("--out {}: cannot resolve {}", out.display(), dir.display())
        })?,
    };
    Ok((dir, name.to_owned()))
}

/// A staging for the result file `out` that another program writes (the viewer's
/// recording): it writes `staging.path(&name)`, and the file reaches `out` on commit, under
/// the same rules as [`write_file`]'s (refused now if a file piezogait did not write is there).
pub fn file_staging(out: &Path) -> Result<(Staging, String)> {
    let (dir, name) = split_file(out)?;
    let staging = Staging::beside(&dir)?;
    staging.refuse_foreign(&[&name])?;
    Ok((staging, name))
}

/// Fails now, naming it, if the result file `out` exists and piezogait did not write it.
pub fn refuse_foreign_file(out: &Path) -> Result<()> {
    let (dir, name) = split_file(out)?;
    let m = Manifest::read(&dir)?;
    match swap::foreign(&dir, &m, [name]) {
        Some(p) => Err(swap::refuse_foreign(&p)),
        None => Ok(()),
    }
}

/// Writes the result file `out` through a staging beside its directory: in whole or not at
/// all, never over a file piezogait did not write, and listed in the directory's manifest.
pub fn write_file(out: &Path, bytes: &[u8]) -> Result<()> {
    let (dir, name) = split_file(out)?;
    let staging = Staging::beside(&dir)?;
    staging.write(&name, bytes)?;
    staging.commit().map(drop)
}

/// Points `parent/latest` at `name` (a relative symlink, replaced in one rename). Never
/// replaces a `latest` that is not a symlink (the user's own file), and a failure only
/// leaves `latest` where it was: the results are committed either way.
fn point_latest(parent: &Path, name: &str) {
    let latest = parent.join("latest");
    if let Ok(m) = std::fs::symlink_metadata(&latest)
        && !m.file_type().is_symlink()
    {
        return;
    }
    let tmp = parent.join(format!(".latest-{name}"));
    let linked =
        std::os::unix::fs::symlink(name, &tmp).and_then(|()| std::fs::rename(&tmp, &latest));
    if linked.is_err() {
        let _ = std::fs::remove_file(&tmp);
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
        // Its file goes before the directories it may be in.
        drop(self.lock.take());
        for p in &self.created {
            let _ = std::fs::remove_dir(p);
        }
    }
}
