//! The multi-process run ([`run_processes`]) and its child processes: spawning them
//! (`procs/child.rs`: each the leader of its own process group, stderr through a bounded
//! pipe copy), watching them, and stopping them all (their whole groups) when one fails,
//! naming the one to blame: a stopped child, else the controllers the failed one waited for
//! (a controller that exited, even with status 0, before the run ended is to blame itself),
//! else a child killed by a signal, else the first that failed. SIGINT and SIGTERM stop them
//! too (`procs/signals.rs`: [`Interrupted`]); children die with the launcher on their own
//! (`ipc_types::run::die_with_launcher`).

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use iceoryx2::prelude::ipc;
use ipc_types::transport::iox;

use crate::run::launch::hosts::Hosts;
use crate::run::launch::live::Viewer;
use crate::run::output::summary::ProcessInfo;

mod child;
mod group;
pub mod signals;
mod stderr;

use child::{Child, Out, Role};
pub use signals::Interrupted;

/// Where the process binaries are: `$PIEZOGAIT_BIN_DIR`, else next to this executable.
pub fn bin_dir() -> Result<PathBuf> {
    if let Some(d) = std::env::var_os("PIEZOGAIT_BIN_DIR") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("locating the piezogait executable")?;
    Ok(exe.parent().map(Path::to_path_buf).unwrap_or_default())
}

/// Stops and reaps every child still running, with what it started (its process group):
/// SIGTERM, then SIGKILL to those still running after [`group::GRACE`].
fn kill_all(children: &mut [Child]) {
    for c in children.iter() {
        c.signal_group(libc::SIGTERM);
        // A stopped child acts on the SIGTERM once continued.
        c.signal_group(libc::SIGCONT);
    }
    let start = Instant::now();
    while start.elapsed() < group::GRACE && children.iter().any(Child::running) {
        std::thread::sleep(Duration::from_millis(5));
    }
    for c in children.iter() {
        c.signal_group(libc::SIGKILL);
    }
    for c in children.iter_mut() {
        let _ = c.reap(true);
    }
}

/// What a failed child's stderr says it waited for in vain.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Awaited {
    /// The plant's rendezvous got no answer from these legs.
    Answer(Vec<usize>),
    /// A peer never connected to this leg's stream.
    LegPeer(usize),
    /// A peer never connected to controller process `p`'s stream (`ctl/<p>/…`).
    ControllerPeer(usize),
}

/// Reads [`Awaited`] from a stderr text: the plant's "no answer from legs [..]", or a
/// transport's "waiting for peers to connect to piezogait/<run>/leg/<i>/…" (or `ctl/<p>/…`).
fn awaited(stderr: &str) -> Option<Awaited> {
    if let Some(rest) = stderr.split("no answer from legs [").nth(1) {
        let list = rest.split(']').next().unwrap_or("");
        let legs = list.split(',').filter_map(|s| s.trim().parse().ok());
        return Some(Awaited::Answer(legs.collect()));
    }
    let service = stderr.split("waiting for peers to connect to ").nth(1)?;
    let service = service.split_whitespace().next().unwrap_or("");
    let index = |part: &str| -> Option<usize> {
        let rest = service.split(part).nth(1)?;
        rest.split('/').next()?.parse().ok()
    };
    (index("/leg/").map(Awaited::LegPeer)).or_else(|| index("/ctl/").map(Awaited::ControllerPeer))
}

/// The controllers a failed child waited for in vain (indices into `children`), and what
/// they did, if its stderr says.
fn awaited_controllers(children: &[Child], stderr: &str) -> Option<(Vec<usize>, &'static str)> {
    let a = awaited(stderr)?;
    let hit = |c: &Child| match (&a, c.role) {
        (_, Role::Plant | Role::Monitor) => false,
        (Awaited::Answer(legs), _) => c.legs.iter().any(|l| legs.contains(l)),
        (Awaited::LegPeer(leg), _) => c.legs.contains(leg),
        (Awaited::ControllerPeer(p), Role::Controller(q)) => *p == q,
    };
    let found: Vec<usize> = (0..children.len()).filter(|i| hit(&children[*i])).collect();
    let what = match a {
        Awaited::Answer(_) => "stopped answering",
        _ => "never connected",
    };
    (!found.is_empty()).then_some((found, what))
}

/// When the child to blame gave up on controllers that are still there, names them.
fn silent_controllers(children: &[Child], culprit: &Child) -> String {
    let Some((found, what)) = awaited_controllers(children, &culprit.stderr_tail()) else {
        return String::new();
    };
    let names: Vec<String> = found.iter().map(|i| children[*i].describe()).collect();
    format!(
        "{} {what} (the {} timed out waiting), so ",
        names.join(", "),
        culprit.role.file_stem()
    )
}

/// Children that are stopped (SIGSTOP, a debugger) while another failed: the likely cause.
fn stopped_children(children: &[Child]) -> String {
    let stopped: Vec<String> = (children.iter())
        .filter(|c| c.is_stopped())
        .map(Child::describe)
        .collect();
    if stopped.is_empty() {
        String::new()
    } else {
        format!("{} is stopped (SIGSTOP?), so ", stopped.join(", "))
    }
}

/// How long after the first failure the others may still fail too: the plant's report (it
/// names the legs it waited for) is preferred over its peers' timeouts that follow it.
const SETTLE: Duration = Duration::from_millis(300);

/// The child to blame among the failed ones: one killed by a signal (a crash, SIGKILL), else
/// the plant (it knows which legs it waited for) unless it only noticed that a peer had gone,
/// else the first that failed for its own reason (a full disk, a refused port).
fn culprit(children: &[Child], failed: &[usize]) -> usize {
    let killed = |i: &usize| children[*i].exit.is_some_and(|s| s.signal().is_some());
    let own = |i: &usize| !noticed_peer_gone(&children[*i]);
    let plant = |i: &usize| children[*i].role == Role::Plant && own(i);
    let c = (failed.iter().copied().find(killed))
        .or_else(|| failed.iter().copied().find(plant))
        .or_else(|| failed.iter().copied().find(own))
        .unwrap_or(failed[0]);
    // It waited for a controller that had already exited: that one went first.
    let gone = awaited_controllers(children, &children[c].stderr_tail())
        .and_then(|(found, _)| found.into_iter().find(|i| children[*i].done()));
    gone.unwrap_or(c)
}

/// Whether a child failed only because a peer it sends to had already exited: the peer's own
/// error is the cause, and it may be reaped a moment later.
fn noticed_peer_gone(c: &Child) -> bool {
    c.stderr_tail().contains(ipc_types::transport::PEER_GONE)
}

/// The error for a failed run: the culprit named with the tail of its stderr.
fn failure(children: &[Child], failed: &[usize]) -> anyhow::Error {
    let c = &children[culprit(children, failed)];
    let status = c.ending();
    let t = c.stderr_tail();
    // A stopped child is the cause; else the controllers the culprit waited for, if it says.
    let mut blame = stopped_children(children);
    if blame.is_empty() {
        blame = silent_controllers(children, c);
    }
    let t = if t.trim().is_empty() {
        "(no output on stderr)".to_owned()
    } else {
        t
    };
    anyhow::anyhow!(
        "{blame}{} {status}; stopped the other processes.\n--- last lines of its stderr ---\n{t}",
        c.describe()
    )
}

/// Reaps what has exited; returns the indices of children that failed (a non-zero status,
/// or status 0 before the end of the run: [`Child::left_early`]).
fn reap_finished(children: &mut [Child]) -> Result<Vec<usize>> {
    let mut failed = Vec::new();
    for (i, c) in children.iter_mut().enumerate() {
        if !c.done()
            && let Some(status) = c.reap(false)?
            && (!status.success() || c.left_early())
        {
            failed.push(i);
        }
    }
    Ok(failed)
}

/// Waits for every child. The one to blame for a failure is named (with the tail of its
/// stderr), the others are stopped, and what dead processes left in shared memory is removed.
/// SIGINT or SIGTERM to the launcher stops them all too and returns [`Interrupted`].
fn supervise(children: &mut [Child], tick: &mut dyn FnMut()) -> Result<()> {
    let signals = signals::Guard::install();
    let mut failed: Vec<usize> = Vec::new();
    let mut first_failure: Option<Instant> = None;
    loop {
        tick();
        if let Some(interrupted) = signals.received() {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "piezogait: {}: stopping the run's processes",
                signals::signal_name(interrupted.signal)
            );
            kill_all(children);
            iox::cleanup_dead_nodes::<ipc::Service>();
            return Err(interrupted.into());
        }
        failed.extend(reap_finished(children)?);
        if !failed.is_empty() {
            let since = *first_failure.get_or_insert_with(Instant::now);
            // Name the stopped one at once; else let the plant's own report arrive.
            let settled = since.elapsed() >= SETTLE || children.iter().any(Child::is_stopped);
            let c = &children[culprit(children, &failed)];
            let killed = c.exit.is_some_and(|s| s.signal().is_some());
            let plant_report = c.role == Role::Plant && !noticed_peer_gone(c);
            let all_done = children.iter().all(Child::done);
            if settled || killed || plant_report || all_done {
                let e = failure(children, &failed);
                kill_all(children);
                iox::cleanup_dead_nodes::<ipc::Service>();
                return Err(e);
            }
        }
        if children.iter().all(Child::done) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Runs the hosts as processes over iceoryx2 (the host files and the processes' output go
/// into `dir`, each `<role>.stderr` at most `stderr_limit` bytes), supervised until every
/// one has finished; returns who ran.
pub fn run_processes(h: &Hosts, dir: &Path, stderr_limit: u64) -> Result<Vec<ProcessInfo>> {
    iox::quiet_logs();
    iox::cleanup_dead_nodes::<ipc::Service>();
    // From the first spawn on: children in their own groups miss a terminal's Ctrl-C, so the
    // launcher must not die of it before it stops them (`supervise` sees it at once).
    let _signals = signals::Guard::install();
    let write = |name: &str, v: &dyn erased_json::Json| -> Result<PathBuf> {
        let p = dir.join(name);
        std::fs::write(&p, v.to_json()?)?;
        Ok(p)
    };
    let mut children: Vec<Child> = Vec::new();
    let spawned = (|| -> Result<()> {
        let bin = bin_dir()?;
        let out = Out { dir, stderr_limit };
        let p = write("monitor.host.json", &h.monitor)?;
        children.push(Child::spawn(&bin, Role::Monitor, vec![], &p, &out)?);
        let program = external_program(h, &bin)?;
        for (i, c) in h.controllers.iter().enumerate() {
            let p = write(&format!("controller-{i}.host.json"), c)?;
            let legs = h.run.legs_of(i);
            let role = Role::Controller(i);
            children.push(match &program {
                None => Child::spawn(&bin, role, legs, &p, &out)?,
                Some(program) => Child::spawn_program(program, role, legs, &p, &out)?,
            });
        }
        let p = write("plant.host.json", &h.plant)?;
        let legs = (0..h.run.legs).collect();
        children.push(Child::spawn(&bin, Role::Plant, legs, &p, &out)?);
        Ok(())
    })();
    if let Err(e) = spawned {
        kill_all(&mut children);
        iox::cleanup_dead_nodes::<ipc::Service>();
        return Err(e);
    }
    let total_s = h.plant.plant.iterations as f64 * h.plant.plant.step_period_s;
    let mut view = Viewer::new(dir, total_s);
    let supervised = supervise(&mut children, &mut || view.tick());
    view.finish();
    supervised?;
    let infos = children.iter().map(Child::info).collect();
    // The live view's `frames` service is the forwarder's too: checked when it is stopped
    // (`view::live::Forwarder::finish`), after the run's own processes.
    let frames = format!("piezogait/{}/frames", h.run.run_id);
    let left: Vec<String> = iox::services_of_run::<ipc::Service>(&h.run.run_id)
        .into_iter()
        .filter(|s| *s != frames)
        .collect();
    if !left.is_empty() {
        iox::cleanup_dead_nodes::<ipc::Service>();
        bail!("the run left iceoryx2 services behind: {left:?}");
    }
    Ok(infos)
}

/// The external controller program (path, arguments), resolved (see
/// [`crate::run::scenario::external::resolve`]), if the scenario has one.
fn external_program(h: &Hosts, bin: &Path) -> Result<Option<(PathBuf, Vec<String>)>> {
    let Some((command, base)) = &h.external else {
        return Ok(None);
    };
    let (first, args) = command
        .split_first()
        .context("controller.external.command")?;
    let path = crate::run::scenario::external::resolve(first, base.as_deref(), bin)?;
    Ok(Some((path, args.to_vec())))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_a_failed_child_waited_for_is_read_from_its_stderr() {
        let plant = "piezogait-plant: no answer from legs [0, 2] to the rendezvous at t = 5 ns";
        assert_eq!(awaited(plant), Some(Awaited::Answer(vec![0, 2])));
        let connect = "piezogait-plant: timed out after 1.0001s waiting for peers to connect \
                       to piezogait/ext-mems-1a-2-0/leg/3/obs";
        assert_eq!(awaited(connect), Some(Awaited::LegPeer(3)));
        let monitor = "piezogait-monitor: timed out after 1s waiting for peers to connect to \
                       piezogait/r-1/ctl/1/status\nmore";
        assert_eq!(awaited(monitor), Some(Awaited::ControllerPeer(1)));
        let power = "timed out after 1s waiting for peers to connect to piezogait/r/power";
        assert_eq!(awaited(power), None);
        assert_eq!(awaited("controller-0: cannot start"), None);
    }
}
