//! piezogait, the launcher as a library: co-simulations of piezoelectric micro-robot legs
//! under low-power on-off control (the plant, one controller process per leg and a power
//! monitor as OS processes over iceoryx2 in deterministic lockstep, or as threads), and the
//! analyses built on them. The `piezogait` binary only parses its command line and calls
//! this crate.
//!
//! # Folders
//!
//! * [`run`]: one co-simulation, from a scenario to `summary.json`, in three folders:
//!   [`run::scenario`] (loading, `--set`, checks, the scenario reference),
//!   [`run::launch`] (host configurations, processes and their supervision, the in-process
//!   host, the live view) and [`run::output`] (the summary merge, re-convergence, the merged
//!   `iterations.csv`, plots); injecting disturbances and replaying runs.
//! * [`analyze`]: what is computed from models and runs: Monte Carlo sweeps
//!   ([`analyze::sweep`]), the Table 5.1/5.2 comparison ([`analyze::compare`]), the offline
//!   analyses (error bounds, HA region, SAA local minima) and Chapter 4's rate and energy
//!   planning.
//! * [`bench`](mod@bench): the lockstep round trip, the robot co-simulation's cost, the HA region map's
//!   wall time.
//! * [`plot`]: the one plot writer (every figure to SVG and PNG) and the line chart.
//! * [`staging`]: the one staging type every command writes its results through (atomic
//!   commits, the per-directory manifest of what piezogait wrote).
//! * [`input`]: reading the files a command is given (regular files, bounded size);
//!   [`say`](mod@say): printing that never panics.
//! * [`pool`]: the one worker pool batches of runs use.
//! * [`probe`]: a joint preset's noise-free output under a schedule; [`progress`]: progress
//!   bars.
//!
//! # API
//!
//! Run a scenario and read its summary:
//!
//! ```no_run
//! use piezogait::run::{RunOptions, run};
//!
//! let s = piezogait::run::scenario::load("ha-macro", &["plant.iterations=20".to_owned()])?;
//! let r = run(&s, &RunOptions::into_dir("out/ha-macro".into()))?;
//! assert_eq!(r.summary["lost_messages"], 0);
//! println!("trajectory hash {}", r.trajectory_hash());
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! A sweep over seeds, and an offline analysis, returned as data (the command line writes the
//! same data to `sweep.json` and `bounds.json`):
//!
//! ```no_run
//! use piezogait::analyze::args::Preset;
//! use piezogait::analyze::{bounds, sweep};
//!
//! let report = sweep::sweep(&sweep::SweepArgs::new("saa-mems", 10))?;
//! let g = &report.aggregate;
//! println!("median {:?}, converged {}", g.median, g.fraction_converged);
//!
//! let b = bounds::analyze(&bounds::BoundsArgs::new(Preset::MemsLeg))?;
//! println!("largest |C|Δ {}", b.max_c_delta());
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! Every analysis has the same shape: `analyze(&Args) -> Result<…Report>`; the `Args` are the
//! subcommand's flags (public fields, `new` giving the command line's defaults), the report
//! holds what was computed, and `command(&Args)` is the subcommand itself, which prints the
//! report and writes its files. The offline analyses' reports implement
//! [`analyze::report::Report`] (their printed text and files).

// Flag docs are the command line's help text too ("default out/sweep-<scenario>"), which
// rustdoc would otherwise read as HTML.
#![allow(rustdoc::invalid_html_tags)]

pub mod analyze;
pub mod bench;
pub mod cluster;
pub mod csv_columns;
pub mod input;
pub mod plot;
pub mod pool;
pub mod probe;
pub mod progress;
pub mod run;
pub mod say;
pub mod staging;
pub mod view;
