//! `piezogait inject --run RUN_ID <disturbance>`: sends a disturbance to a running robot
//! co-simulation whose scenario allows it (`run.allow_inject`) and prints the plant's answer
//! to it: the rendezvous and simulation time it landed at, or why the run refused it
//! ([`plant_proc::inject`] has both ends). The plant logs it, and `piezogait replay RUN_DIR`
//! ([`crate::run::replay`]) re-runs the run from that log bit for bit.

use std::time::Duration;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use iceoryx2::prelude::ipc;
use ipc_types::InjectOutcome;
use ipc_types::services::RunServices;
use ipc_types::transport::iox;
use plant_proc::disturbance::Disturbance;
use plant_proc::inject::{InjectError, Waits};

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

/// `piezogait inject`: sends the disturbance and waits for the plant's answer to it.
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
    // Errors name the argument as the user typed it (no scenario key); the run's own leg
    // count is the plant's to check.
    d.validate("", ipc_types::MAX_LEGS)
        .map_err(|e| anyhow::anyhow!("inject {} {e}", d.kind()))?;
    iox::quiet_logs();
    let names = RunServices::new(&a.run).map_err(anyhow::Error::msg)?;
    // Another user's run: its shared memory is not this user's to open.
    let node = iox::create_node::<ipc::Service>("piezogait-inject").map_err(|e| {
        anyhow::anyhow!(
            "run {:?} is not accessible to this user (uid {}): its iceoryx2 shared memory \
             cannot be opened ({e}); inject as the user who started it",
            a.run,
            euid()
        )
    })?;
    // Unique among the injectors alive on this machine, and what the plant's answer names.
    let id = u64::from(std::process::id());
    let reply = plant_proc::inject::request(&node, &names.inject(), d.to_inject(id), WAITS)
        .map_err(|e| not_answered(&a.run, d.kind(), e))?;
    match reply.outcome() {
        Some(InjectOutcome::Applied) => {
            sayln!(
                "injected {} into run {} (injection {id}): applied at rendezvous {}, simulation \
                 time {:.6} s (logged in its events.csv)",
                d.kind(),
                a.run,
                reply.rendezvous,
                reply.header.t_ns as f64 * 1e-9
            );
            Ok(())
        }
        Some(InjectOutcome::Refused) => bail!("run {} {}", a.run, reply.reason()),
        None => bail!(
            "run {}: the plant answered injection {id} with outcome {}, which this piezogait \
             does not know; nothing is known to have been applied",
            a.run,
            reply.outcome
        ),
    }
}

/// How long `inject` waits for a run just started to open its service, and for its answer.
const WAITS: Waits = Waits {
    appear: Duration::from_secs(5),
    answer: Duration::from_secs(10),
};

/// The error for an injection of `kind` into run `run` that got no answer.
fn not_answered(run: &str, kind: &str, e: InjectError) -> anyhow::Error {
    match e {
        InjectError::Absent(waited) => anyhow::anyhow!(
            "no running multi-process run {run:?} (its injection service did not appear within \
             {waited:?}; the run id is printed when a run starts and is in its summary.json)"
        ),
        InjectError::NotAccessible => anyhow::anyhow!(
            "run {run:?} exists but is not accessible to this user (uid {}): inject as the user \
             who started it",
            euid()
        ),
        e => anyhow::anyhow!("run {run}: the {kind} injection got no answer: {e}"),
    }
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}
