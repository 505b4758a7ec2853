//! One child process of a multi-process run: spawned as the leader of its own process group
//! with its stderr on a pipe (`procs/stderr.rs`), reaped with `waitpid` (never through std,
//! so a reaped pid is never signalled) after what it left running in its group is stopped
//! (`procs/group.rs`), and inspected for being stopped.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Stdio};

use anyhow::{Context, Result};

use super::group;
use super::stderr::StderrTee;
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

    /// The file a role writes at the end of its run: exiting without it, it left early.
    fn result_file(self) -> String {
        format!("{}.json", self.file_stem())
    }
}

/// Where children write: the run's directory, and how much of each one's stderr its
/// `<role>.stderr` keeps (`run.stderr_limit_bytes`).
pub(super) struct Out<'a> {
    pub(super) dir: &'a Path,
    pub(super) stderr_limit: u64,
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
    /// The file it writes at the end of its run (`plant.json`, `controller-<p>.json`, ...).
    result: PathBuf,
}

impl Child {
    /// Starts the binary of `role` (in `bin_dir`) on the host file `host`, writing into `out`.
    pub(super) fn spawn(
        bin_dir: &Path,
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        out: &Out,
    ) -> Result<Child> {
        let bin = bin_dir.join(role.binary());
        let hint = "build it with `cargo build --release` or set PIEZOGAIT_BIN_DIR";
        Self::start(&bin, &[], role, legs, host, out, hint)
    }

    /// Starts an external controller `program` (path, arguments; `controller.external`)
    /// as `role` on the host file `host`, writing into `out`.
    pub(super) fn spawn_program(
        (path, args): &(PathBuf, Vec<String>),
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        out: &Out,
    ) -> Result<Child> {
        let hint = "controller.external.command: it must be an executable program";
        let mut c = Self::start(path, args, role, legs, host, out, hint)?;
        c.program = Some(path.display().to_string());
        Ok(c)
    }

    fn start(
        bin: &Path,
        args: &[String],
        role: Role,
        legs: Vec<usize>,
        host: &Path,
        out: &Out,
        hint: &str,
    ) -> Result<Child> {
        let dir = out.dir;
        let launcher = std::process::id();
        let mut cmd = std::process::Command::new(bin);
        // Its own group: what it starts in the background is stopped with it. A terminal's
        // Ctrl-C then reaches only the launcher, which stops every group (`signals.rs`).
        cmd.process_group(0);
        // SAFETY: between fork and exec only async-signal-safe calls: prctl, getppid, _exit.
        unsafe {
            cmd.pre_exec(move || {
                // Any program (a script too) dies with the launcher, as the roles do
                // themselves (ipc_types::run::die_with_launcher).
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
                if libc::getppid() as u32 != launcher {
                    libc::_exit(1);
                }
                Ok(())
            })
        };
        let mut proc = cmd
            .args(args)
            .arg("--host")
            .arg(host)
            .arg("--out")
            .arg(dir)
            // The child dies with us (ipc_types::run::die_with_launcher).
            .env(ipc_types::run::LAUNCHER_PID_ENV, launcher.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {} ({bin:?}); {hint}", role.file_stem()))?;
        let pipe = proc.stderr.take().context("the child's stderr pipe")?;
        let path = dir.join(format!("{}.stderr", role.file_stem()));
        let stderr = StderrTee::start(pipe, path, out.stderr_limit);
        Ok(Child {
            role,
            legs,
            pid: proc.id(),
            _proc: proc,
            stderr,
            exit: None,
            program: None,
            result: dir.join(role.result_file()),
        })
    }

    /// Whether it exited with status 0 without its result file: before the run ended (an
    /// external controller that never joined the run).
    pub(super) fn left_early(&self) -> bool {
        self.exit.is_some_and(|s| s.success()) && !self.result.exists()
    }

    /// How it ended, for errors: its status, and if it left early, that it did.
    pub(super) fn ending(&self) -> String {
        let Some(s) = self.exit else {
            return String::new();
        };
        if self.left_early() {
            return format!(
                "exited with status 0 before the run ended (it wrote no {})",
                self.role.result_file()
            );
        }
        match (s.code(), s.signal()) {
            (Some(code), _) => format!("exited with status {code}"),
            (None, Some(9)) => "was killed (SIGKILL)".into(),
            (None, Some(sig)) => format!("was killed by signal {sig}"),
            _ => format!("ended: {s}"),
        }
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

    /// Reaps the child if it has exited (`block`: waits for it), after stopping what it left
    /// running in its group; returns its status then.
    pub(super) fn reap(&mut self, block: bool) -> Result<Option<ExitStatus>> {
        if let Some(s) = self.exit {
            return Ok(Some(s));
        }
        if !self.exited(block)? {
            return Ok(None);
        }
        // Unreaped, its pid (the group's id) cannot be reused: stop the group's rest now.
        group::stop_members(self.pid);
        let mut status = 0;
        // SAFETY: `pid` is our unreaped child; waitpid writes only into `status`.
        let r = unsafe { libc::waitpid(self.pid as i32, &mut status, 0) };
        if r < 0 {
            let e = std::io::Error::last_os_error();
            return Err(e).with_context(|| format!("waiting for {}", self.describe()));
        }
        let s = ExitStatus::from_raw(status);
        self.exit = Some(s);
        self.stderr.finish();
        Ok(Some(s))
    }

    /// Whether the child has exited (`block`: waits for it), leaving it unreaped.
    fn exited(&self, block: bool) -> Result<bool> {
        let flags = libc::WEXITED | libc::WNOWAIT | if block { 0 } else { libc::WNOHANG };
        // SAFETY: a zeroed siginfo_t is valid; waitid writes only into it.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        // SAFETY: `pid` is our unreaped child.
        let r = unsafe { libc::waitid(libc::P_PID, self.pid, &mut info, flags) };
        if r < 0 {
            let e = std::io::Error::last_os_error();
            return Err(e).with_context(|| format!("waiting for {}", self.describe()));
        }
        // SAFETY: waitid filled `info` (with WNOHANG and nothing to report, si_pid stays 0).
        Ok(unsafe { info.si_pid() } != 0)
    }

    /// Whether the child still runs (not exited, or not yet seen to).
    pub(super) fn running(&self) -> bool {
        !self.done() && !self.exited(false).unwrap_or(true)
    }

    /// Sends `signal` to the child's whole group unless it is reaped (a reaped pid may
    /// belong to another process by now).
    pub(super) fn signal_group(&self, signal: libc::c_int) {
        if !self.done() {
            group::signal(self.pid, signal);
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
