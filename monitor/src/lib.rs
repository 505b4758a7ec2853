//! The power monitor's pure logic: Chapter 2 power models (`models`) and the energy ledger
//! (`ledger`). The binary in `src/bin/` only wires iceoryx2 to it.

pub mod config;
pub mod host;
pub mod ledger;
pub mod models;
pub mod shell;
