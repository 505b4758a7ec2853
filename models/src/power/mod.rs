//! Chapter 2 power models of the dissertation (one file per component), plus the §6.1.1
//! state-of-the-art sensing circuit and the §1.1 battery budget.
//!
//! Every function is pure and takes and returns SI units (W, J, F, V, s, A, Hz). Reports
//! (see `monitor::ledger::PowerReport`) convert to µW / µJ; nothing in this module does.

pub mod actuator;
pub mod analog_drive;
pub mod battery;
pub mod sensing;
pub mod switching_drive;
