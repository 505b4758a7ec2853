//! The controller process: hosts the joint controllers of the `controllers` crate for one or
//! more legs and answers the plant's rendezvous for them (`shell`), from a host file written by
//! the launcher (`host`). The binary in `src/bin/` only wires iceoryx2 to it.

pub mod host;
pub mod shell;
