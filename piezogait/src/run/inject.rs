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
    /// Run id of a running multi-process robot run.
    #[arg(long)]
    run: String,
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// Friction coefficient from now on.
    Friction {
        #[arg(allow_hyphen_values = true)]
        value: f64,
    },
    /// Payload mass on the body (kg).
    Payload {
        #[arg(allow_hyphen_values = true)]
        kg: f64,
    },
    /// An impulse on the body (N·s, x y z; y is up). Negative values need no `--`.
    Push {
        #[arg(allow_hyphen_values = true)]
        x: f64,
        #[arg(allow_hyphen_values = true)]
        y: f64,
        #[arg(allow_hyphen_values = true)]
        z: f64,
    },
    /// Scale one joint's stiffness a1 and gain b (actuator ageing).
    Joint {
        leg: usize,
        joint: usize,
        #[arg(allow_hyphen_values = true)]
        stiffness: f64,
        #[arg(allow_hyphen_values = true)]
        gain: f64,
    },
    /// A friction patch MU appearing over the ground-frame rectangle [X0, X1] × [Z0, Z1] (m).
    Patch {
        #[arg(allow_hyphen_values = true)]
        x0: f64,
        #[arg(allow_hyphen_values = true)]
        z0: f64,
        #[arg(allow_hyphen_values = true)]
        x1: f64,
        #[arg(allow_hyphen_values = true)]
        z1: f64,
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
    let start = std::time::Instant::now();
    loop {
        let services = iox::services_of_run::<ipc::Service>(&a.run);
        if services.contains(&name) {
            break;
        }
        if start.elapsed() > Duration::from_secs(5) {
            return Err(absent(&a.run, &name, !services.is_empty()));
        }
        std::thread::sleep(Duration::from_millis(20));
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
            sayln!("injected {} into run {}", d.kind(), a.run);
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

/// Why run `run` has no injection service `name` to open: it runs without allowing
/// injection, belongs to another user, or is not running.
fn absent(run: &str, name: &str, has_services: bool) -> anyhow::Error {
    if has_services {
        return anyhow::anyhow!(
            "run {run:?} is running but does not allow injection: its scenario has \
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

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}
