//! A controller process: creates its iceoryx2 ports for the legs it hosts, waits for its peers
//! and runs [`controller_proc::serve`] over them. Started by `piezogait run`.
//!
//! Usage: `piezogait-controller --host HOST.json --out DIR`

use std::path::PathBuf;
use std::process::ExitCode;

use controller_proc::host::{self, ControllerHost};
use ipc_types::run::role_main;

fn main() -> ExitCode {
    role_main(
        "piezogait-controller",
        |host: ControllerHost, out: PathBuf| {
            controller_proc::process::serve_process(&host, &out, &host::build_leg)
        },
    )
}
