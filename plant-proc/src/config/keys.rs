//! The key tables of `[plant]` and its sub-tables (see [`models::keys`]): [`super::PlantConfig`]'s
//! validation checks its ranges from these rows, and `piezogait scenarios` prints them as the
//! scenario reference. A range changed here changes both.

use models::keys::table::{n, row, v};
use models::keys::{Bound, KeyDef, KeyDefault, Range};

/// The largest `plant.iterations`.
pub const MAX_ITERATIONS: f64 = 1e6;

/// `[plant]`.
#[rustfmt::skip]
pub const PLANT: &[KeyDef] = &[
    row("model", "", v("\"joint\""), Range::Choice(&["joint", "robot"]),
        "independent piezo joints, one per leg, or a rapier3d robot with two joints per leg (0 = lift, 1 = swing)", ""),
    row("preset", "", KeyDefault::Required, Range::Choice(&["mems-leg", "macro-testbed", "custom"]),
        "the joint model: mems-leg (3.58), macro-testbed (3.31), or custom (+ [plant.custom])", "(3.31), (3.58)"),
    row("legs", "", v("1"), Range::Int(n(1.0), n(ipc_types::MAX_LEGS as f64)),
        "legs (a robot: an even number in 2..=32)", ""),
    row("gait", "", v("\"tripod\""), Range::Choice(&["tripod", "wave", "ripple"]), "robot: the gait, which sets each leg's phase", ""),
    row("iterations", "", KeyDefault::Required, Range::Int(n(1.0), n(MAX_ITERATIONS)), "leg step iterations", ""),
    row("step_period_s", "s", v("0.2"), Range::Closed(n(1e-6), n(3600.0)), "iteration period: 1 / stepping rate", ""),
    row("reset_each_iteration", "", v("true"), Range::Bool, "start every iteration from rest", "(3.8)"),
    row("uncertainty", "", v("\"none\""), Range::Choice(&["none", "draw", "corners", "explicit", "parametric-corners"]),
        "which member of the plant family each leg runs: nominal, a seeded draw, corner (corner + leg) mod 8, [plant.deviations], or ±[plant.parametric]", "(3.2)–(3.4)"),
    row("corner", "", v("0"), Range::Int(n(0.0), n((models::joint::CORNER_COUNT - 1) as f64)), "first corner (uncertainty = \"corners\" or \"parametric-corners\")", "(3.33)"),
    row("noise_model", "", v("\"sigma\""), Range::Choice(&["sigma", "circuit"]),
        "measurement noise: fixed σ, or the sensing circuit's noise at each sample period (+ [plant.sensor_circuit])", "(3.5), (2.32)"),
    row("noise_sigma", "output units", v("0.0"), Range::Closed(n(0.0), n(1e3)), "measurement noise σ of d_v", "(3.5)"),
    row("truth_probe_s", "s", KeyDefault::Omitted("no truth.csv"),
        Range::Closed(n(1e-9), Bound::Key { key: "step_period_s", scale: 1.0 - 1e-9, label: "step_period_s" }),
        "record the noise-free output this long into every iteration (truth.csv); not a measurement", ""),
];

/// `[plant.parametric]` (uncertainty = "parametric-corners").
#[rustfmt::skip]
pub const PARAMETRIC: &[KeyDef] = &[
    row("stiffness", "(relative)", v("0.05"), Range::Closed(n(0.0), n(0.5)), "±a1 of the nominal model", "§3.3.4"),
    row("gain", "(relative)", v("0.05"), Range::Closed(n(0.0), n(0.5)), "±b of the nominal model", "§3.3.4"),
    row("damping", "(relative)", v("0.2"), Range::Closed(n(0.0), n(0.9)), "±a2 of the nominal model", "§3.3.4"),
];

const BUDGET: &str = "within the preset's uncertainty bounds (3.3)/(3.4)";

/// `[plant.deviations]` (uncertainty = "explicit"): fractions of each bound's budget.
#[rustfmt::skip]
pub const DEVIATIONS: &[KeyDef] = &[
    row("stiffness", "(relative)", v("0.0"), Range::Rule(BUDGET), "stiffness deviation", "(3.3)"),
    row("damping", "(relative)", v("0.0"), Range::Rule(BUDGET), "damping deviation", "(3.3)"),
    row("gain", "(relative)", v("0.0"), Range::Rule(BUDGET), "gain deviation", "(3.3)"),
    row("hardening", "(fraction)", v("0.0"), Range::Rule(BUDGET), "hardening nonlinearity", "(3.4)"),
    row("hysteresis", "(fraction)", v("0.0"), Range::Rule(BUDGET), "hysteresis", "(3.4)"),
];

/// `[plant.sensor_circuit]` (noise_model = "circuit").
#[rustfmt::skip]
pub const SENSOR_CIRCUIT: &[KeyDef] = &[
    row("vn_op_v_per_rthz", "V/√Hz", KeyDefault::Required, Range::Closed(n(0.0), n(1e-3)),
        "op-amp voltage noise density v_n,op (the dissertation gives none)", "(2.32), (2.33)"),
    row("sensitivity_v_per_unit", "V per output unit", KeyDefault::Required, Range::Closed(n(1e-9), n(1e9)),
        "sensing circuit output per unit joint output", "(2.32)"),
];

/// `[plant.custom]` (preset = "custom").
#[rustfmt::skip]
pub const CUSTOM: &[KeyDef] = &[
    row("a", "", KeyDefault::Required, Range::Rule("M×M rows, a stable state matrix"), "state matrix A, row by row", "(3.1)"),
    row("b", "", KeyDefault::Required, Range::Rule("M entries"), "input matrix B per unit input", "(3.1)"),
    row("c", "", KeyDefault::Required, Range::Rule("M entries"), "output row C", "(3.1)"),
    row("u_max_v", "V", KeyDefault::Required, Range::Closed(n(1e-3), n(1e4)), "the 'on' voltage", ""),
];

/// The table of `[plant.<sub>]`, where the reference has one (`robot` and `disturbances`
/// are the robot's own, validated in `crate::robot` and `crate::disturbance`).
pub fn table_of(sub: &str) -> Option<&'static [KeyDef]> {
    Some(match sub {
        "parametric" => PARAMETRIC,
        "deviations" => DEVIATIONS,
        "sensor_circuit" => SENSOR_CIRCUIT,
        "custom" => CUSTOM,
        _ => return None,
    })
}
