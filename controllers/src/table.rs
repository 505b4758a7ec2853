//! The static description of a controller kind: the tables it reads, for the scenario
//! reference and the checks of what a kind reads. Data only, below every kind's module (the
//! kinds and `sensing_off` build their tables from it).

use models::keys::KeyDef;

/// A `[controller.<name>]` table: its rows (the validators check their ranges from them) and
/// what the scenario reference says of it.
#[derive(Debug)]
pub struct KindTable {
    /// As scenarios spell the table (`open_loop`).
    pub name: &'static str,
    pub rows: &'static [KeyDef],
    /// Said after the table's header in the reference.
    pub note: &'static str,
    /// Its sub-tables (`sensing_off`).
    pub children: &'static [&'static KindTable],
}

/// The static description of a kind.
#[derive(Debug)]
pub struct KindDef {
    /// `controller.kind` as scenarios spell it (`open-loop`).
    pub name: &'static str,
    /// The tables it reads, in the reference's order (PWM reads `[controller.lqg]` too).
    pub tables: &'static [&'static KindTable],
}
