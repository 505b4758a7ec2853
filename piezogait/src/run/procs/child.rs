//! One child process of a multi-process run: spawned with its stderr on a pipe that a thread
//! copies into `<role>.stderr` while keeping the last lines in memory (so the cause of a
//! failure reaches the launcher even when the output directory's disk is full), reaped with
//! `waitpid` (never through std, so a reaped pid is never signalled), and inspected for being
//! stopped.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use anyhow::{Context, Result};

use crate::run::summary::ProcessInfo;

/// What a child process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    Plant,
    Controller(usize),
    Monitor,
}

impl Role {
    fn binary(self) -> &'static str {
        match self {
            Role::Plant => "piezogait-plant",
            Role::Controller(_) => "piezogait-controller",
            Role::Monitor => "piezogait-monitor",
        }
    }

    pub(super) fn role(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller(_) => "controller",
            Role::Monitor => "monitor",
        }
    }

    pub(super) fn file_stem(self) -> String {
        match self {
            Role::Controller(i) => format!("controller-{i}"),
            r => r.role().to_owned(),
        }
    }
}

/// Lines of a child's stderr kept for the error message, and the longest line kept whole.
const TAIL_LINES: usize = 20;
const LINE_BYTES: usize = 4096;

/// The copy of a child's stderr: the thread writing `<role>.stderr` and the last lines.
struct StderrTee {
    path: PathBuf,
    tail: Arc<Mutex<VecDeque<String>>>,
    /// The first write to the file that failed (e.g. ENOSPC), as text.
    write_error: Arc<Mutex<Option<String>>>,
    thread: Option<JoinHandle<()>>,
}

impl StderrTee {
    fn start(pipe: std::process::ChildStderr, path: PathBuf) -> Self {
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let write_error = Arc::new(Mutex::new(None));
        let (t, w, p) = (tail.clone(), write_error.clone(), path.clone());
        let thread = std::thread::spawn(move || copy_lines(pipe, &p, &t, &w));
        StderrTee {
            path,
            tail,
            write_error,
            thread: Some(thread),
        }
    }

    /// Waits for the copy to end (the child has exited, so its end of the pipe is closed).
    fn finish(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    fn tail(&self) -> String {
        let lines = self.tail.lock().map(|t| t.clone()).unwrap_or_default();
        let mut text = Vec::from(lines).join("\n");
        if let Some(e) = self.write_error.lock().ok().and_then(|e| e.clone()) {
            text.push_str(&format!(
                "\n(writing {}: {e}; the lines above came through the pipe)",
                self.path.display()
            ));
        }
        text
    }
}

/// Copies `pipe` line by line into the file at `path` (best effort: the first failure is
/// remembered) and into the last [`TAIL_LINES`] lines of `tail`.
fn copy_lines(
    pipe: std::process::ChildStderr,
    path: &Path,
    tail: &Mutex<VecDeque<String>>,
    write_error: &Mutex<Option<String>>,
) {
    let mut file = std::fs::File::create(path).map_err(|e| e.to_string());
    let mut reader = BufReader::new(pipe);
    let mut line = Vec::new();
    loop {
        line.clear();
        match reader.read_until(b'\n', &mut line) {
            Ok(0) | Err(_) => break,
            Ok(_) => {}
        }
        if let Ok(f) = file.as_mut()
            && let Err(e) = f.write_all(&line)
        {
            file = Err(e.to_string());
        }
        if let Err(e) = &file
            && let Ok(mut w) = write_error.lock()
        {
            w.get_or_insert_with(|| e.clone());
        }
        let text = String::from_utf8_lossy(&line[..line.len().min(LINE_BYTES)]);
        if let Ok(mut t) = tail.lock() {
            if t.len() == TAIL_LINES {
                t.pop_front();
            }
            t.push_back(text.trim_end_matches('\n').to_owned());
        }
    }
}

/// A spawned child.
pub(super) struct Child {
    pub(super) role: Role,
    pub(super) legs: Vec<usize>,
    pid: u32,
    /// Never waited through std (reaped with `waitpid` in [`Child::reap`]).
    _proc: std::process::Child,
    stderr: StderrTee,
    /// Set once reaped: the exit status.
    pub(super) exit: Option<ExitStatus>,
    /// An external controller's program (named in errors).
    program: Option<String>,
}

impl Child {
    /// Starts the binary of `role` (in `bin_dir`) on the host file `host`, writing into `dir`.
    pub(super) fn spawn(
        bin_dir: &Path,
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        dir: &Path,
    ) -> Result<Child> {
        let bin = bin_dir.join(role.binary());
        let hint = "build it with `cargo build --release` or set PIEZOGAIT_BIN_DIR";
        Self::start(&bin, &[], role, legs, host, dir, hint)
    }

    /// Starts an external controller `program` (path, arguments; `controller.external`)
    /// as `role` on the host file `host`, writing into `dir`.
    pub(super) fn spawn_program(
        (path, args): &(PathBuf, Vec<String>),
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        dir: &Path,
    ) -> Result<Child> {
        let hint = "controller.external.command: it must be an executable program";
        let mut c = Self::start(path, args, role, legs, host, dir, hint)?;
        c.program = Some(path.display().to_string());
        Ok(c)
    }

    fn start(
        bin: &Path,
        args: &[String],
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        dir: &Path,
        hint: &str,
    ) -> Result<Child> {
        let mut proc = std::process::Command::new(bin)
            .args(args)
            .arg("--host")
            .arg(host)
            .arg("--out")
            .arg(dir)
            // The child dies with us (ipc_types::run::die_with_launcher).
            .env(
                ipc_types::run::LAUNCHER_PID_ENV,
                std::process::id().to_string(),
            )
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {} ({bin:?}); {hint}", role.file_stem()))?;
        let pipe = proc.stderr.take().context("the child's stderr pipe")?;
        let stderr = StderrTee::start(pipe, dir.join(format!("{}.stderr", role.file_stem())));
        Ok(Child {
            role,
            legs,
            pid: proc.id(),
            _proc: proc,
            stderr,
            exit: None,
            program: None,
        })
    }

    pub(super) fn done(&self) -> bool {
        self.exit.is_some()
    }

    pub(super) fn info(&self) -> ProcessInfo {
        ProcessInfo {
            role: self.role.role().to_owned(),
            legs: self.legs.clone(),
            pid: self.pid,
            // Each process reports its own (`summary::merge`): a child's wait4 maximum also
            // counts the launcher it was forked from.
            peak_rss_kib: None,
        }
    }

    pub(super) fn describe(&self) -> String {
        let legs = match self.role {
            Role::Controller(_) => format!(" of legs {:?}", self.legs),
            _ => String::new(),
        };
        let program = (self.program.as_ref()).map_or(String::new(), |p| format!(" ({p})"));
        format!(
            "{}{program}{legs} (pid {})",
            self.role.file_stem(),
            self.pid
        )
    }

    /// Reaps the child if it has exited (`block`: waits for it); returns its status then.
    pub(super) fn reap(&mut self, block: bool) -> Result<Option<ExitStatus>> {
        if let Some(s) = self.exit {
            return Ok(Some(s));
        }
        let mut status = 0;
        let flags = if block { 0 } else { libc::WNOHANG };
        // SAFETY: `pid` is our unreaped child; waitpid writes only into `status`.
        let r = unsafe { libc::waitpid(self.pid as i32, &mut status, flags) };
        if r == 0 {
            return Ok(None);
        }
        if r < 0 {
            let e = std::io::Error::last_os_error();
            return Err(e).with_context(|| format!("waiting for {}", self.describe()));
        }
        let s = ExitStatus::from_raw(status);
        self.exit = Some(s);
        self.stderr.finish();
        Ok(Some(s))
    }

    /// Sends SIGKILL unless reaped (a reaped pid may belong to another process by now).
    pub(super) fn kill(&self) {
        if !self.done() {
            // SAFETY: kill takes a pid and a signal number and touches no memory.
            unsafe { libc::kill(self.pid as i32, libc::SIGKILL) };
        }
    }

    /// Whether the child is stopped (SIGSTOP, SIGTSTP, a debugger): it cannot answer.
    pub(super) fn is_stopped(&self) -> bool {
        if self.done() {
            return false;
        }
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.pid)).unwrap_or_default();
        // "pid (comm) S ...": the state follows the last ')'.
        let state = stat
            .rsplit(')')
            .next()
            .and_then(|r| r.trim_start().chars().next());
        matches!(state, Some('T' | 't'))
    }

    /// The last lines of its stderr.
    pub(super) fn stderr_tail(&self) -> String {
        self.stderr.tail()
    }
}
