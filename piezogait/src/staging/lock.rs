//! One writer per output directory: a staging holds `DIR/.piezogait.lock` (an exclusive
//! `flock`) from its creation to its commit, so a second command writing into `DIR` is told
//! that another process holds it instead of racing the first one's files.
//!
//! The kernel releases a `flock` when its holder dies, even by SIGKILL: a lock file left
//! behind has no holder and the next writer simply takes it. A holder removes the file when
//! it is done; a writer that opened the file just before that locks an unlinked file, so
//! after locking it checks that the path still names the file it locked, and else retries.
//! The descriptor is close-on-exec: a run's own processes never hold (or wait for) it.

use std::fs::File;
use std::io::{Read, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The lock file's name in an output directory (hidden, never in its manifest).
pub const NAME: &str = ".piezogait.lock";

/// Attempts before giving up on a lock file that keeps being replaced under us (each
/// replacement is another writer finishing; a handful is already unlikely).
const ATTEMPTS: usize = 64;

/// The held lock of one directory; dropping it removes the lock file and releases it.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock of `dir` (which must exist) or fails at once, naming the directory
    /// and, when it is known, the process that holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        let path = dir.join(NAME);
        for _ in 0..ATTEMPTS {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .mode(0o644)
                .custom_flags(libc::O_NOFOLLOW)
                .open(&path)
                .with_context(|| format!("creating the lock file {}", path.display()))?;
            // SAFETY: flock on a descriptor this function owns; no memory is involved.
            if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                let e = std::io::Error::last_os_error();
                match e.raw_os_error() {
                    Some(libc::EWOULDBLOCK) => bail!("{}", held_message(dir, &path)),
                    Some(libc::EINTR) => continue,
                    _ => {
                        return Err(e).with_context(|| format!("locking {}", path.display()));
                    }
                }
            }
            if !still_named(&file, &path) {
                continue;
            }
            let mut lock = DirLock { file, path };
            lock.record_pid()?;
            return Ok(lock);
        }
        bail!(
            "{}: the lock file kept being replaced ({ATTEMPTS} attempts); another piezogait \
             process is writing there: wait for it or choose another --out",
            path.display()
        )
    }

    /// Writes this process's id into the lock file, for the message a second writer gets.
    fn record_pid(&mut self) -> Result<()> {
        let fail = || format!("writing the lock file {}", self.path.display());
        self.file.set_len(0).with_context(fail)?;
        writeln!(self.file, "{}", std::process::id()).with_context(fail)
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Removed while still held, so no one can be holding the path we remove; the
        // descriptor (and with it the lock) closes after this.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether `path` still names the file `file` is open on.
fn still_named(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::symlink_metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// What a second writer is told: the directory, and the holder's pid when it wrote it.
fn held_message(dir: &Path, path: &Path) -> String {
    let mut text = String::new();
    // A pid is a few bytes: a larger file is not one piezogait wrote.
    let read = File::open(path).and_then(|f| f.take(32).read_to_string(&mut text));
    let pid = read
        .ok()
        .and_then(|_| text.trim().parse::<u32>().ok())
        .map_or(String::new(), |p| format!(" (pid {p})"));
    format!(
        "{} is being written by another piezogait process{pid}; wait for it or choose another \
         --out",
        dir.display()
    )
}
