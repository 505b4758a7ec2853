//! One co-simulation run, from a scenario to `summary.json`, in three parts and the commands
//! over them:
//!
//! * [`scenario`]: loading and validating a scenario (a file or a shipped name, with `--set`
//!   overrides), what is checked beyond each table's ranges (the dry run, shared sensing
//!   schedules, unused tables), the scenario reference and an external controller's program.
//! * [`launch`]: one run end to end ([`run`]): its options and each process's host
//!   configuration, the processes over iceoryx2 and their supervision (`--in-process`: the
//!   same components as threads), the live progress and power view.
//! * [`output`]: what a run leaves: `summary.json` merged from what every process wrote, the
//!   robot's re-convergence after disturbances, the merged `iterations.csv`, the plots, the
//!   list of files written.
//! * [`command`]: the `run`, `validate` and `scenarios` subcommands; [`inject`]: disturbances
//!   into a running robot run; [`replay`]: re-running a finished run from its event log.
//!
//! Each part uses only the parts listed before it.

pub mod command;
pub mod inject;
pub mod launch;
pub mod output;
pub mod replay;
pub mod scenario;

/// `launch/procs/` names `summary` at this path (that folder moves as one unit, unedited).
pub use output::summary;

pub use launch::hosts::RunOptions;
pub use launch::{RunResult, run};
pub use scenario::Scenario;
