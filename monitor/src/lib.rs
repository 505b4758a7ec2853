//! The power monitor's logic: the energy ledger (`ledger`) over the Chapter 2 power models of
//! the `models` crate, and what the monitor process is configured with and reports. The binary
//! in `src/bin/` only wires iceoryx2 to it.

pub mod config;
pub mod host;
pub mod ledger;
pub mod shell;
