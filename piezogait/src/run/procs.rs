//! The multi-process run ([`run_processes`]) and its child processes: spawning them,
//! watching them, and stopping them all when one fails, naming the one that did.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Stdio};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use iceoryx2::prelude::ipc;
use ipc_types::transport::iox;

use crate::run::hosts::Hosts;
use crate::run::live::Viewer;
use crate::run::summary::ProcessInfo;

/// What a child process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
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

    fn role(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller(_) => "controller",
            Role::Monitor => "monitor",
        }
    }

    fn file_stem(self) -> String {
        match self {
            Role::Controller(i) => format!("controller-{i}"),
            r => r.role().to_owned(),
        }
    }
}

/// A spawned child and where its stderr goes.
struct Child {
    role: Role,
    legs: Vec<usize>,
    proc: std::process::Child,
    stderr: PathBuf,
    done: bool,
}

impl Child {
    fn info(&self) -> ProcessInfo {
        ProcessInfo {
            role: self.role.role().to_owned(),
            legs: self.legs.clone(),
            pid: self.proc.id(),
        }
    }

    fn describe(&self) -> String {
        let legs = match self.role {
            Role::Controller(_) => format!(" of legs {:?}", self.legs),
            _ => String::new(),
        };
        format!("{}{legs} (pid {})", self.role.file_stem(), self.proc.id())
    }
}

/// Where the process binaries are: `$PIEZOGAIT_BIN_DIR`, else next to this executable.
pub fn bin_dir() -> Result<PathBuf> {
    if let Some(d) = std::env::var_os("PIEZOGAIT_BIN_DIR") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("locating the piezogait executable")?;
    Ok(exe.parent().map(Path::to_path_buf).unwrap_or_default())
}

/// Starts the binary of `role` on the host file `host`, writing into `dir`.
fn spawn(role: Role, legs: Vec<usize>, host: &Path, dir: &Path) -> Result<Child> {
    let bin = bin_dir()?.join(role.binary());
    let stderr = dir.join(format!("{}.stderr", role.file_stem()));
    let err_file = std::fs::File::create(&stderr)?;
    let proc = std::process::Command::new(&bin)
        .arg("--host")
        .arg(host)
        .arg("--out")
        .arg(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err_file)
        .spawn()
        .with_context(|| {
            format!(
                "starting {} ({bin:?}); build it with `cargo build --release` or set PIEZOGAIT_BIN_DIR",
                role.file_stem()
            )
        })?;
    Ok(Child {
        role,
        legs,
        proc,
        stderr,
        done: false,
    })
}

/// Kills and reaps every child still running.
fn kill_all(children: &mut [Child]) {
    for c in children.iter_mut().filter(|c| !c.done) {
        let _ = c.proc.kill();
    }
    for c in children.iter_mut().filter(|c| !c.done) {
        let _ = c.proc.wait();
        c.done = true;
    }
}

fn status_text(s: ExitStatus) -> String {
    match (s.code(), s.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(9)) => "was killed (SIGKILL)".into(),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => format!("ended: {s}"),
    }
}

fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// When the plant gave up on legs whose controller stopped answering, names that controller.
fn silent_controllers(children: &[Child], plant_stderr: &str) -> String {
    let Some(rest) = plant_stderr.split("no answer from legs [").nth(1) else {
        return String::new();
    };
    let legs: Vec<usize> = rest
        .split(']')
        .next()
        .unwrap_or("")
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let hung: Vec<String> = children
        .iter()
        .filter(|c| {
            matches!(c.role, Role::Controller(_)) && c.legs.iter().any(|l| legs.contains(l))
        })
        .map(Child::describe)
        .collect();
    if hung.is_empty() {
        String::new()
    } else {
        format!(
            "{} stopped answering (the plant timed out waiting), so ",
            hung.join(", ")
        )
    }
}

/// Waits for every child. The first one to fail is named (with the tail of its stderr), the
/// others are stopped, and what dead processes left in shared memory is removed.
fn supervise(children: &mut [Child], tick: &mut dyn FnMut()) -> Result<()> {
    loop {
        tick();
        let mut failed = None;
        for (i, c) in children.iter_mut().enumerate().filter(|(_, c)| !c.done) {
            if let Some(status) = c.proc.try_wait()? {
                c.done = true;
                if !status.success() {
                    failed = Some((i, status));
                    break;
                }
            }
        }
        if let Some((i, status)) = failed {
            kill_all(children);
            iox::cleanup_dead_nodes::<ipc::Service>();
            let c = &children[i];
            let t = tail(&c.stderr, 20);
            let blame = silent_controllers(children, &t);
            let t = if t.is_empty() {
                "(no output on stderr)".to_owned()
            } else {
                t
            };
            bail!(
                "{}{} {}; stopped the other processes.\n--- last lines of its stderr ---\n{t}",
                blame,
                c.describe(),
                status_text(status)
            );
        }
        if children.iter().all(|c| c.done) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Runs the hosts as processes over iceoryx2 (the host files and the processes' output go
/// into `dir`), supervised until every one has finished; returns who ran.
pub fn run_processes(h: &Hosts, dir: &Path) -> Result<Vec<ProcessInfo>> {
    if h.run.allow_inject {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "piezogait: run {} started (inject: piezogait inject --run {} friction 0.3)",
            h.run.run_id,
            h.run.run_id
        );
    }
    iox::quiet_logs();
    iox::cleanup_dead_nodes::<ipc::Service>();
    let write = |name: &str, v: &dyn erased_json::Json| -> Result<PathBuf> {
        let p = dir.join(name);
        std::fs::write(&p, v.to_json()?)?;
        Ok(p)
    };
    let mut children: Vec<Child> = Vec::new();
    let spawned = (|| -> Result<()> {
        let p = write("monitor.host.json", &h.monitor)?;
        children.push(spawn(Role::Monitor, vec![], &p, dir)?);
        for (i, c) in h.controllers.iter().enumerate() {
            let p = write(&format!("controller-{i}.host.json"), c)?;
            children.push(spawn(Role::Controller(i), h.run.legs_of(i), &p, dir)?);
        }
        let p = write("plant.host.json", &h.plant)?;
        children.push(spawn(Role::Plant, (0..h.run.legs).collect(), &p, dir)?);
        Ok(())
    })();
    if let Err(e) = spawned {
        kill_all(&mut children);
        iox::cleanup_dead_nodes::<ipc::Service>();
        return Err(e);
    }
    let infos = children.iter().map(Child::info).collect();
    let total_s = h.plant.plant.iterations as f64 * h.plant.plant.step_period_s;
    let mut view = Viewer::new(dir, total_s);
    let supervised = supervise(&mut children, &mut || view.tick());
    view.finish();
    supervised?;
    let left = iox::services_of_run::<ipc::Service>(&h.run.run_id);
    if !left.is_empty() {
        iox::cleanup_dead_nodes::<ipc::Service>();
        bail!("the run left iceoryx2 services behind: {left:?}");
    }
    Ok(infos)
}

/// Serialising the three host types through one closure.
mod erased_json {
    pub trait Json {
        fn to_json(&self) -> anyhow::Result<Vec<u8>>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> anyhow::Result<Vec<u8>> {
            Ok(serde_json::to_vec_pretty(self)?)
        }
    }
}
