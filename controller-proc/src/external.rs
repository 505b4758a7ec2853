//! Your own controller in the lockstep: a program outside this workspace that implements
//! [`JointController`] and joins a run as a controller process with one call, [`serve`].
//!
//! A scenario selects it per joint with `controller.kind = "external"` (or in a
//! `[[joint_controller]]` table):
//!
//! ```toml
//! [controller]
//! kind = "external"
//! [controller.external]
//! command = ["my-controller", "--verbose"]   # appended: --host HOST.json --out DIR
//! [controller.external.params]                # handed to your factory as JSON
//! target = 0.3
//! ```
//!
//! The launcher starts the program once per controller process (one per leg by default) in
//! place of `piezogait-controller`. [`serve`] then does everything the built-in controller
//! process does, through the same code: it reads the host file, creates the same iceoryx2
//! ports in the same order (see [`crate::process`]), checks every observation's protocol
//! version, time and sequence number, calls your controller at each rendezvous, measures
//! `compute_ns` around your calls only, reports each iteration to the monitor, and writes
//! `controller-<p>.json` and `iterations-<p>.csv`. Joints of the leg whose kind is built in
//! (`"saa"`, `"ha"`, ...) get the built-in controller, so a leg can mix both.
//!
//! # Keeping the run deterministic
//! Your controller must be a function of what it is given: the observations, its
//! [`JointContext`] (including [`JointContext::seed`] for any randomness, e.g. a
//! `rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed)`), and its params. No clock, no
//! unseeded randomness, no files or shared state outside the protocol. Then the run's
//! `trajectory_hash` is the same in a repeat, with `run.wait = "spin"` or `"blocking"`, and
//! with `--debug-jitter-us`.
//!
//! # Example
//!
//! A complete controller program (`examples/rust-controller/` in the repository is this,
//! with tests): switch on at the iteration start, sample every 50 µs, switch off at the
//! first sample at or above the target.
//!
//! ```no_run
//! use controllers::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};
//! use controller_proc::external::{self, JointContext};
//!
//! struct BangBang { target: f64, report: IterationReport, k: u64, done: bool }
//!
//! impl JointController for BangBang {
//!     fn kind(&self) -> &'static str { "bang-bang" }
//!     fn begin_iteration(&mut self, k: u64) -> IterationPlan {
//!         self.k = k;
//!         self.done = false;
//!         let samples = SamplePlan { first_ns: 50_000, period_ns: 50_000, count: 40, measure: true };
//!         IterationPlan { program: Program::OnOff { initial_on: true, toggles_s: vec![] }, samples }
//!     }
//!     fn on_sample(&mut self, _index: u32, _offset_ns: u64, y: f64) -> Program {
//!         if self.done || y < self.target {
//!             return Program::Keep;
//!         }
//!         self.done = true;
//!         self.report = IterationReport { iteration: self.k, cost: 0.0, error: (y - self.target).abs(),
//!                                         sensing_on: true, converged: true, measurements: 1 };
//!         Program::OnOff { initial_on: false, toggles_s: vec![] }
//!     }
//!     fn report(&self) -> IterationReport { self.report }
//!     fn schedule_s(&self) -> Vec<f64> { vec![] }
//! }
//!
//! fn main() -> std::process::ExitCode {
//!     external::serve("my-controller", |ctx: &JointContext| {
//!         let target = ctx.params.get("target").and_then(|v| v.as_f64()).unwrap_or(0.3);
//!         Ok(Box::new(BangBang { target, report: IterationReport::default(), k: 0, done: false }))
//!     })
//! }
//! ```
//!
//! # What your controller sees and returns
//! - [`JointController::begin_iteration`]`(k)` at the start of leg step iteration k (1-based;
//!   the joint is at rest, (3.8)): return the iteration's program ([`Program::OnOff`] with
//!   switching instants in seconds after now, [`Program::Analog`], or [`Program::Keep`]) and
//!   its [`SamplePlan`] (`count` samples at `first_ns + i·period_ns` after the iteration
//!   start; the joints of one leg share one plan, or ask for none).
//! - [`JointController::on_sample`]`(i, offset_ns, y)` at each planned sample: `y` is the
//!   measured output with noise (NaN when `measure` is false); return what to apply from
//!   now (instants relative to now).
//! - [`JointController::report`] right before the next `begin_iteration` and at the end: the
//!   iteration's cost, error, whether it converged (the summary's
//!   `iterations_to_converge` is the first iteration reported converged) and measurements used.
//!
//! [`Program::OnOff`]: controllers::api::Program::OnOff
//! [`Program::Analog`]: controllers::api::Program::Analog
//! [`Program::Keep`]: controllers::api::Program::Keep
//! [`SamplePlan`]: controllers::api::SamplePlan

use std::path::PathBuf;
use std::process::ExitCode;

use controllers::api::JointController;
use controllers::config::ControllerKind;
use controllers::lqg::NominalModel;
use ipc_types::run::{RunParams, role_main};

use crate::host::{self, ControllerHost};

/// What the factory of an external controller is told about the joint it builds for.
#[derive(Debug)]
pub struct JointContext<'a> {
    pub leg: usize,
    /// 0 for a single joint; robot legs: 0 = lift, 1 = swing.
    pub joint: usize,
    /// This joint's seed, derived from `run.seed` (the named stream "controller" of this
    /// (leg, joint)): seed any randomness with it and nothing else.
    pub seed: u64,
    /// The joint's `[controller.external.params]` as JSON (an empty object if absent).
    pub params: &'a serde_json::Value,
    /// The nominal model of the plant's joint preset (A, B, C, u_max).
    pub nominal: &'a NominalModel,
    /// The run: legs, joints per leg, wait mode, timeout, seed.
    pub run: &'a RunParams,
}

/// What a factory returns: the joint's controller, or why it cannot be built (shown with
/// the leg and joint in the run's error).
pub type Built = Result<Box<dyn JointController>, String>;

/// The whole `main` of an external controller program named `program` (as its errors name
/// it): joins the run it was started for (`--host HOST.json --out DIR`, as the launcher
/// passes them), building each of its joints whose kind is `"external"` with `factory`,
/// and answers the plant until the run ends. Returns the process's exit code: a failure
/// is one line `program: error` on stderr, which the launcher shows.
pub fn serve<F>(program: &str, factory: F) -> ExitCode
where
    F: Fn(&JointContext) -> Built,
{
    role_main(program, |host: ControllerHost, out: PathBuf| {
        let build = |h: &ControllerHost, leg: usize| {
            host::build_leg_with(h, leg, &|h, leg, joint, cfg, model, seed| {
                if cfg.kind != ControllerKind::External {
                    return cfg.build(Some(model), seed).map_err(|e| e.to_string());
                }
                let empty = serde_json::Value::Object(Default::default());
                let params = h.external.get(joint).and_then(Option::as_ref);
                factory(&JointContext {
                    leg,
                    joint,
                    seed,
                    params: params.unwrap_or(&empty),
                    nominal: model,
                    run: &h.run,
                })
            })
        };
        crate::process::serve_process(&host, &out, &build)
    })
}
