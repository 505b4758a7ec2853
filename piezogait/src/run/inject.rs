//! `piezogait inject --run RUN_ID <disturbance>`: sends a disturbance to a running robot
//! co-simulation whose scenario allows it (`run.allow_inject`); the plant applies it at its
//! next rendezvous and logs it, and `piezogait replay RUN_DIR` ([`crate::run::replay`])
//! re-runs the run from that log bit for bit.

use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use iceoryx2::prelude::ipc;
use ipc_types::services::RunServices;
use ipc_types::transport::iox::{self, StreamShape};
use plant_proc::disturbance::Disturbance;

use crate::say::sayln;

/// The flags of `piezogait inject`.
#[derive(Debug, Args)]
#[command(
    after_help = "The run's scenario must allow it (run.allow_inject = true, as the shipped \
hexapod scenarios do); its run id is printed when it starts (and is in summary.json).\n\
Examples:\n  piezogait inject --run hexapod-tripod-flat-… friction 0.3\n  \
piezogait inject --run … payload 2e-5\n  piezogait inject --run … push 0 0 1e-7\n  \
piezogait inject --run … joint 2 1 0.9 0.95\n  \
piezogait inject --run … patch 0.01 -0.005 0.02 0.005 0.2"
)]
pub struct InjectArgs {
    /// Run id of a running multi-process robot run (printed when it starts; the name of its
    /// directory under out/<scenario>/).
    #[arg(long, value_name = "RUN_ID")]
    run: String,
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// Friction coefficient of every ground contact from now on (patches included, which it
    /// removes).
    #[command(after_help = "Example:\n  piezogait inject --run RUN_ID friction 0.3")]
    Friction {
        /// Effective contact friction coefficient μ, in [0, 10] (the shipped ground has 0.8).
        #[arg(allow_hyphen_values = true, value_name = "MU")]
        value: f64,
    },
    /// The payload the body carries from now on (kg), replacing `plant.robot.payload_kg`.
    #[command(after_help = "Example (20 mg):\n  piezogait inject --run RUN_ID payload 2e-5")]
    Payload {
        /// Payload mass (kg, in [0, 1e-4]; 20 mg = 2e-5).
        #[arg(allow_hyphen_values = true)]
        kg: f64,
    },
    /// An impulse on the body (N·s, x y z; y is up). Negative values need no `--`.
    #[command(
        after_help = "Example (sideways, +z):\n  piezogait inject --run RUN_ID push 0 0 1e-7"
    )]
    Push {
        /// Impulse along x, the walking direction (N·s, in [-1e-3, 1e-3]).
        #[arg(allow_hyphen_values = true)]
        x: f64,
        /// Impulse along y, up (N·s, in [-1e-3, 1e-3]).
        #[arg(allow_hyphen_values = true)]
        y: f64,
        /// Impulse along z, sideways (N·s, in [-1e-3, 1e-3]).
        #[arg(allow_hyphen_values = true)]
        z: f64,
    },
    /// Scale one joint's stiffness a1 and gain b (actuator ageing).
    #[command(
        after_help = "Example (leg 2's swing joint 10 % softer, 5 % weaker):\n  \
piezogait inject --run RUN_ID joint 2 1 0.9 0.95"
    )]
    Joint {
        /// Leg index (0 .. legs − 1; summary.json's `robot.legs`).
        leg: usize,
        /// Joint of the leg: 0 = lift, 1 = swing.
        joint: usize,
        /// Factor on the joint's stiffness a1 (in [0.1, 10]; 1 = unchanged).
        #[arg(allow_hyphen_values = true)]
        stiffness: f64,
        /// Factor on the joint's input gain b (in [0.1, 10]; 1 = unchanged).
        #[arg(allow_hyphen_values = true)]
        gain: f64,
    },
    /// A friction patch MU appearing over the ground-frame rectangle [X0, X1] × [Z0, Z1] (m).
    #[command(after_help = "Example (a slippery strip 1-2 cm ahead):\n  \
piezogait inject --run RUN_ID patch 0.01 -0.005 0.02 0.005 0.2")]
    Patch {
        /// Rectangle's smaller x corner (m, ground frame; x is the walking direction).
        #[arg(allow_hyphen_values = true)]
        x0: f64,
        /// Rectangle's smaller z corner (m, ground frame; z is sideways).
        #[arg(allow_hyphen_values = true)]
        z0: f64,
        /// Rectangle's larger x corner (m).
        #[arg(allow_hyphen_values = true)]
        x1: f64,
        /// Rectangle's larger z corner (m).
        #[arg(allow_hyphen_values = true)]
        z1: f64,
        /// Friction coefficient μ on the patch, in [0, 10].
        #[arg(allow_hyphen_values = true)]
        mu: f64,
    },
}

/// `piezogait inject`: sends the disturbance and waits until the plant took (or refused) it.
pub fn inject(a: &InjectArgs) -> Result<()> {
    let d = match a.what {
        What::Friction { value } => Disturbance::Friction { value },
        What::Payload { kg } => Disturbance::Payload { value: kg },
        What::Push { x, y, z } => Disturbance::Push {
            impulse_n_s: [x, y, z],
        },
        What::Joint {
            leg,
            joint,
            stiffness,
            gain,
        } => Disturbance::Joint {
            leg,
            joint,
            stiffness,
            gain,
        },
        What::Patch { x0, z0, x1, z1, mu } => Disturbance::TerrainPatch {
            value: mu,
            rect_m: [x0, z0, x1, z1],
        },
    };
    // Errors name the argument as the user typed it (no scenario key).
    d.validate("", ipc_types::MAX_LEGS)
        .map_err(|e| anyhow::anyhow!("inject {} {e}", d.kind()))?;
    iox::quiet_logs();
    let names = RunServices::new(&a.run).map_err(anyhow::Error::msg)?;
    let name = names.inject();
    // A run that has just started may not have opened its services yet: wait a little.
    // A run seen without it does not allow injection, even if it ended during the wait.
    let (start, mut seen) = (std::time::Instant::now(), false);
    loop {
        let services = iox::services_of_run::<ipc::Service>(&a.run);
        if services.contains(&name) {
            break;
        }
        seen |= !services.is_empty();
        if start.elapsed() > Duration::from_secs(5) {
            return Err(absent(&a.run, &name, seen));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The run's own leg count, where its scenario can be read: a leg it does not have is
    // refused here, by name, rather than by the plant.
    // Found once: both the leg check and the landing time read files beside its host file.
    let dir = run_dir(&a.run);
    if let Some(legs) = dir.as_deref().and_then(legs_of) {
        d.validate("", legs).map_err(|e| {
            anyhow::anyhow!("inject {} {e} (run {} has {legs} legs)", d.kind(), a.run)
        })?;
    }
    let node = iox::create_node::<ipc::Service>("piezogait-inject")?;
    let f = iox::open_stream::<_, ipc_types::Inject>(&node, &name, StreamShape::INJECT)?;
    let tx = iox::IoxSender::new(&f, &name)?;
    let (_ack_f, mut ack) = iox::doorbell(&node, &names.inject_ack())?;
    let (_reject_f, mut reject) = iox::doorbell(&node, &names.inject_reject())?;
    iox::wait_for_subscribers(&f, &name, 1, Duration::from_secs(5))?;
    let mut out = ipc_types::transport::OutStream::new(name.clone(), Box::new(tx));
    out.send(d.to_inject()).context("sending the injection")?;
    // Stay until the plant took it: the sample lives in this process's shared memory.
    let start = std::time::Instant::now();
    loop {
        if ack
            .wait(Duration::from_millis(20))
            .map_err(anyhow::Error::msg)?
        {
            match dir.as_deref().and_then(landed) {
                Some(t_ns) => sayln!(
                    "injected {} into run {}: applied at simulation time {:.6} s (logged in \
                     its events.csv)",
                    d.kind(),
                    a.run,
                    t_ns as f64 * 1e-9
                ),
                None => sayln!(
                    "injected {} into run {} (its events.csv gives the simulation time it \
                     was applied at)",
                    d.kind(),
                    a.run
                ),
            }
            return Ok(());
        }
        if reject.wait(Duration::ZERO).map_err(anyhow::Error::msg)? {
            bail!(
                "run {} refused the {} injection: not valid for that run (e.g. a leg or joint \
                 it does not have: see its plant.stderr); nothing was applied",
                a.run,
                d.kind()
            );
        }
        if start.elapsed() > Duration::from_secs(10) {
            bail!(
                "run {}: the plant did not take the injection within 10 s",
                a.run
            );
        }
    }
}

/// Why run `run` has no injection service `name` to open: it runs (or ran during the
/// wait) without allowing injection, belongs to another user, or is not running.
fn absent(run: &str, name: &str, has_services: bool) -> anyhow::Error {
    if has_services {
        return anyhow::anyhow!(
            "run {run:?} does not allow injection: its scenario has \
             run.allow_inject = false (set run.allow_inject = true in the scenario, or run it \
             with --set run.allow_inject=true, to allow `piezogait inject`)"
        );
    }
    if let Some((pid, uid)) = plant_of(run)
        && uid != euid()
    {
        return anyhow::anyhow!(
            "run {run:?} exists (its plant is pid {pid}, of uid {uid}) but is not accessible \
             to this user (uid {}): inject as the user who started it",
            euid()
        );
    }
    anyhow::anyhow!(
        "no running multi-process run {run:?} (its inject service {name} did not appear within \
         5 s; the run id is printed when a run starts and is in its summary.json)"
    )
}

/// The pid and owner uid of run `run`'s plant process, found by its command line (every
/// role is started with `--host <dir>/.partial-<run id>/<role>.host.json`), which `/proc`
/// shows to every user even when the run's shared memory is not accessible.
fn plant_of(run: &str) -> Option<(u32, u32)> {
    let needle = format!(".partial-{run}/plant.host.json");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
        if !String::from_utf8_lossy(&cmd).contains(&needle) {
            return None;
        }
        let status = std::fs::read_to_string(e.path().join("status")).ok()?;
        let uid = status
            .lines()
            .find_map(|l| l.strip_prefix("Uid:"))?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        Some((pid, uid))
    })
}

/// The simulation time (ns) of the last disturbance a run's plant logged, read from the
/// `events.csv` in its directory `dir` (the plant flushes each row before it acknowledges).
fn landed(dir: &std::path::Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("events.csv")).ok()?;
    let last = text.lines().skip(1).last()?;
    plant_proc::disturbance::csv::parse_row(last)
        .ok()
        .map(|(t, _)| t)
}

/// `plant.legs` of the run in `dir`, from the resolved `scenario.toml` it staged when it
/// started.
fn legs_of(dir: &std::path::Path) -> Option<usize> {
    let text = std::fs::read_to_string(dir.join("scenario.toml")).ok()?;
    let t: toml::Table = toml::from_str(&text).ok()?;
    let legs = t
        .get("plant")?
        .get("legs")
        .map_or(Some(1), toml::Value::as_integer)?;
    usize::try_from(legs).ok()
}

/// Run `run`'s staging directory, beside its plant's host file.
fn run_dir(run: &str) -> Option<std::path::PathBuf> {
    let needle = format!(".partial-{run}/plant.host.json");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        e.file_name().to_str()?.parse::<u32>().ok()?;
        let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
        let host = cmd
            .split(|b| *b == 0)
            .map(String::from_utf8_lossy)
            .find(|a| a.ends_with(&needle))?;
        let host = std::path::Path::new(host.as_ref());
        let host = if host.is_relative() {
            std::fs::read_link(e.path().join("cwd")).ok()?.join(host)
        } else {
            host.to_path_buf()
        };
        Some(host.parent()?.to_path_buf())
    })
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}
