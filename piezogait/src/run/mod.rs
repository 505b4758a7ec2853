//! One co-simulation run, from a scenario to `summary.json`.
//!
//! * [`scenario`] and [`shipped`]: loading and validating a scenario (a file or a shipped name,
//!   with `--set` overrides, [`overrides`]); [`checks`]: what is checked beyond each table's
//!   ranges (the dry run, shared sensing schedules, unused tables).
//! * [`hosts`]: the run's options (where its results go: [`hosts::OutDir`]) and the host
//!   configuration of each of its processes.
//! * [`launch`]: one run end to end ([`run`]): staging, starting, merging, committing.
//! * [`procs`]: the processes over iceoryx2 and their supervision; [`inproc`]: the same
//!   components as threads (`--in-process`).
//! * [`live`]: the progress and power view while a run goes.
//! * [`summary`]: `summary.json` merged from what every process wrote; [`reconverge`]: the
//!   robot's convergence and re-convergence after disturbances; [`iterations`]: the merged
//!   `iterations.csv`; [`robot_plots`]: a robot run's plots; [`joint_plots`]: a joint run's
//!   response plot.
//! * [`inject`]: disturbances into a running robot run; [`replay`]: re-running a finished run
//!   from its event log.
//! * [`command`]: the `run`, `validate` and `scenarios` subcommands; [`written`]: the files
//!   a run wrote, as `run` lists them.

pub mod checks;
pub mod command;
pub mod external;
pub mod hosts;
pub mod inject;
pub mod inproc;
pub mod iterations;
pub mod joint_plots;
pub mod launch;
pub mod live;
pub mod overrides;
pub mod problem;
pub mod procs;
pub mod reconverge;
pub mod reference;
pub mod replay;
pub mod robot_plots;
pub mod scenario;
pub mod shipped;
pub mod summary;
pub mod written;

pub use hosts::RunOptions;
pub use launch::{RunResult, run};
pub use scenario::Scenario;
