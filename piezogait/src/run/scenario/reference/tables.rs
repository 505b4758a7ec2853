//! The key tables of the scenario's top level and `[run]` (see [`models::keys`]):
//! [`crate::run::scenario::checks::validate_run`] checks the `[run]` ranges from these rows.

use models::keys::table::{self, n, v};
use models::keys::{KeyDef, KeyDefault, Range};

/// A launcher key's row: none of them has a dissertation equation.
const fn row(
    key: &'static str,
    unit: &'static str,
    default: KeyDefault,
    range: Range,
    meaning: &'static str,
) -> KeyDef {
    table::row(key, unit, default, range, meaning, "")
}

/// The scenario's top-level keys.
#[rustfmt::skip]
pub const TOP: &[KeyDef] = &[
    row("name", "", KeyDefault::Omitted("the file name"), Range::Rule("a string"), "the scenario's name (out/<name>/)"),
    row("description", "", KeyDefault::Omitted("none"), Range::Rule("a string"), "one line for `piezogait scenarios`"),
];

/// `[run]`: how the processes run (never what they compute, except `seed`).
#[rustfmt::skip]
pub const RUN: &[KeyDef] = &[
    row("seed", "", v("1"), Range::Rule("integers 0..=9223372036854775807 (TOML integers are i64)"),
        "root of every random stream (plant draws, noise, SPSA perturbations, terrain)"),
    row("wait", "", v("\"blocking\""), Range::Choice(&["blocking", "spin"]),
        "plant and controllers sleep on iceoryx2 events, or busy-wait (give each a core); same results"),
    row("timeout_s", "s", v("10.0"), Range::Closed(n(0.1), n(3600.0)), "a peer silent this long (wall clock) fails the run"),
    row("legs_per_process", "", v("1"), Range::Int(n(1.0), n(ipc_types::MAX_LEGS as f64)), "legs hosted by one controller process"),
    row("allow_inject", "", v("false"), Range::Bool, "`piezogait inject` may disturb the running run (multi-process)"),
    row("frames_hz", "frames per simulated s", v("1000.0"), Range::Closed(n(0.0), n(100_000.0)),
        "robot runs: frames for viewers (frames.csv, preview); 0 = none; never in the hash"),
    row("realtime_priority", "", v("0"), Range::Int(n(0.0), n(ipc_types::placement::MAX_RT_PRIORITY as f64)),
        "1..=99: each role process asks for SCHED_FIFO at this priority + mlockall (refused: a warning); 0 = off"),
    row("stderr_limit_bytes", "bytes", v("1048576"), Range::Int(n(4096.0), n(1073741824.0)),
        "the most of each process's stderr its <role>.stderr keeps: the first and last halves, the bytes between counted"),
];

const CPUS: &str = "CPU indices below this machine's count";

/// `[run.cpu_affinity]`: CPUs per role, applied by each process to itself (`--in-process`
/// ignores it).
#[rustfmt::skip]
pub const CPU_AFFINITY: &[KeyDef] = &[
    row("plant", "", v("[]"), Range::Rule(CPUS), "CPUs of the plant process; [] = any"),
    row("controllers", "", v("[]"), Range::Rule(CPUS), "CPUs of the controller processes; [] = any"),
    row("monitor", "", v("[]"), Range::Rule(CPUS), "CPUs of the monitor process; [] = any"),
];
