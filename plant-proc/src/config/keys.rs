//! The key tables of `[plant]` and its sub-tables (see [`models::keys`]): [`super::PlantConfig`]'s
//! validation checks its ranges from these rows (the robot's in [`crate::robot::params`] and
//! [`crate::robot::terrain`]; the disturbances' are their kinds', [`crate::disturbance::kinds`]), and `piezogait
//! scenarios` prints them as the scenario reference. A range changed here changes both.

use models::keys::table::{key, n, row, v};
use models::keys::{Bound, KeyDef, KeyDefault, Range};

use crate::disturbance::kinds::friction::FRICTION;
use crate::disturbance::kinds::payload::PAYLOAD;
/// `[[plant.disturbances]]`: the keys every kind has, and each kind's own (its module's, under
/// [`crate::disturbance::kinds`]).
pub use crate::disturbance::kinds::{DISTURBANCE, DISTURBANCE_KINDS, disturbance_kind};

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
        "legs (a robot needs an even number, at least 2)", ""),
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
        Range::Closed(n(1e-9), Bound::Key { key: "step_period_s", scale: 1.0 - 1e-9, label: "step_period_s·(1 − 1e-9)" }),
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

/// `[plant.robot]` (model = "robot"): the robot's geometry, masses, contact and solver
/// ([`crate::robot::RobotParams`], SI units; defaults at the dissertation's scale, ~45 mg).
#[rustfmt::skip]
pub const ROBOT: &[KeyDef] = &[
    row("legs", "", KeyDefault::Omitted("plant.legs sets it"), Range::Rule("plant.legs (or leave it out)"),
        "legs; plant.legs sets the count", ""),
    row("body_length_m", "m", v("6e-3"), Range::Closed(n(1e-4), n(0.1)), "body box length along x (forward)", ""),
    row("body_width_m", "m", v("3e-3"), Range::Closed(n(1e-4), n(0.1)), "body box width along z (sideways)", ""),
    row("body_height_m", "m", v("1e-3"), Range::Closed(n(1e-5), n(0.1)), "body box height along y (up)", ""),
    row("density_kg_m3", "kg/m³", v("2330.0"), Range::Closed(n(10.0), n(30_000.0)),
        "density of body, hips and legs (2330 = silicon); foams to the densest metals", ""),
    row("payload_kg", "kg", v("0.0"), PAYLOAD, "payload at the body's centre; at most ~2× the default robot's 45 mg", ""),
    row("hip_size_m", "m", v("0.4e-3"), Range::Closed(n(1e-6), n(1e-2)), "edge of the cubic hip block at each leg pivot, rigid with the body", ""),
    row("leg_length_m", "m", v("2e-3"), Range::Closed(n(1e-5), n(0.1)), "leg link length, pivot to foot centre", ""),
    row("leg_width_m", "m", v("0.35e-3"), Range::Closed(n(1e-6), key("leg_length_m")),
        "leg link's square cross-section edge; a leg thicker than long is no link", ""),
    row("leg_down_deg", "deg", v("45.0"), Range::Closed(n(5.0), n(85.0)),
        "leg angle below the horizontal at rest; near 0 or 90 the feet leave no room to lift or swing", ""),
    row("foot_radius_m", "m", v("0.1e-3"), Range::Closed(n(1e-6), key("leg_length_m")),
        "foot sphere radius; only the feet and the body touch the ground", ""),
    row("joint_range_deg", "deg", v("24.0"), Range::Closed(n(1.0), n(90.0)),
        "joint end stops at ± this; 24 is the leg's travel (a full step peaks at ≈ 0.44 rad)", ""),
    row("friction", "", v("0.8"), FRICTION, "Coulomb friction of every ground contact outside patches (the ground's rules the pair)", ""),
    row("gravity_m_s2", "m/s²", v("9.81"), Range::Closed(n(0.0), n(100.0)), "gravity, pointing −y; 0 = none, up to ~10 g", ""),
    row("dt_ns", "ns", v("40000"), Range::Int(n(100.0), n(1e6)),
        "physics step (integer ns); ≤ 1 ms as the mems-leg joint's 3.6 ms period (3.58) needs several steps, below 100 ns a run is only slower", ""),
    row("solver_substeps", "", v("2"), Range::Int(n(1.0), n(16.0)),
        "rapier solver substeps per step (1-4 measured, README); each costs a solver pass", ""),
    row("pgs_iterations", "", v("1"), Range::Int(n(1.0), n(16.0)),
        "PGS iterations inside each substep; each costs ~40 % per step", ""),
    row("contact_frequency_hz", "Hz", v("3000.0"), Range::Closed(n(1.0), n(1e6)),
        "contact natural frequency; ≥ 3 kHz keeps mm feet from sinking (the static contact gets twice this)", ""),
    row("coupling", "", v("\"exact\""), Range::Choice(&["exact", "averaged"]),
        "how the joint models drive their motors: exact per step, or the step-averaged input (before issue 12)", ""),
    row("spawn_clearance_m", "m", v("0.0"), Range::Closed(n(0.0), n(0.1)), "gap between feet and ground at the start", ""),
    row("speed_cap", "", v("false"), Range::Bool,
        "rapier's default speed cap, 0.4 m/s at mm scale (before issue 24; for comparison only: it breaks free fall and pushes)", ""),
];

/// `[plant.robot.terrain]`: the ground ([`crate::robot::TerrainParams`]). A key of another
/// kind (`slope_deg` on flat ground) must stay at its default.
#[rustfmt::skip]
pub const TERRAIN: &[KeyDef] = &[
    row("kind", "", v("\"flat\""), Range::Choice(&["flat", "slope", "rough"]),
        "a horizontal plane, a uniform slope, or a seeded rough height field (stream \"terrain\")", ""),
    row("slope_deg", "deg", v("0.0"), Range::Closed(n(-30.0), n(30.0)),
        "kind = \"slope\": tilt about z, rising towards +x; steeper than 30° a 0.8 friction stance slides", ""),
    row("half_extent_m", "m", v("0.5"), Range::Closed(n(0.01), n(100.0)), "half side of the ground in x and z", ""),
    row("roughness_amplitude_m", "m", v("0.05e-3"), Range::Closed(n(0.0), n(1e-3)),
        "kind = \"rough\": RMS height of the field (peaks reach ~3.5×); 1 mm buries a mm robot", ""),
    row("roughness_wavelength_m", "m", v("3e-3"),
        Range::Closed(Bound::Key { key: "roughness_cell_m", scale: 4.0, label: "4·roughness_cell_m" }, n(0.1)),
        "kind = \"rough\": typical wavelength (components spread over λ/√2..λ·√2); ≥ 4 cells to be resolved", ""),
    row("roughness_cell_m", "m", v("0.2e-3"),
        Range::Closed(Bound::Key { key: "roughness_half_extent_m", scale: 1e-3, label: "roughness_half_extent_m/1000" },
                      Bound::Key { key: "roughness_half_extent_m", scale: 0.2, label: "roughness_half_extent_m/5" }),
        "kind = \"rough\": grid spacing of the height field; at most 2000 cells per side", ""),
    row("roughness_half_extent_m", "m", v("0.1"), Range::Closed(n(1e-3), key("half_extent_m")),
        "kind = \"rough\": half side of the rough square (it fades to flat over its outer wavelength)", ""),
];

/// The ground's half extent as a bound of a patch's or step's corner.
const EDGE: Bound = Bound::Key {
    key: "half_extent_m",
    scale: 1.0,
    label: "terrain.half_extent_m",
};
const NEG_EDGE: Bound = Bound::Key {
    key: "half_extent_m",
    scale: -1.0,
    label: "−terrain.half_extent_m",
};

/// Smallest side of a patch or step (m): a degenerate box would make a degenerate collider.
pub const MIN_SIDE_M: f64 = 1e-6;

/// `[[plant.robot.terrain.patches]]`: a ground-frame rectangle with its own friction.
#[rustfmt::skip]
pub const PATCH: &[KeyDef] = &[
    row("x0_m", "m", KeyDefault::Required, Range::Closed(NEG_EDGE, EDGE), "rear edge, x (forward) in the ground frame", ""),
    row("z0_m", "m", KeyDefault::Required, Range::Closed(NEG_EDGE, EDGE), "one side edge, z (sideways)", ""),
    row("x1_m", "m", KeyDefault::Required, Range::Closed(Bound::Plus { key: "x0_m", add: MIN_SIDE_M }, EDGE), "front edge, x", ""),
    row("z1_m", "m", KeyDefault::Required, Range::Closed(Bound::Plus { key: "z0_m", add: MIN_SIDE_M }, EDGE), "the other side edge, z", ""),
    row("friction", "", KeyDefault::Required, FRICTION, "the effective friction of every contact inside", ""),
];

/// `[[plant.robot.terrain.steps]]`: a box on the ground, its top `height_m` above y = 0.
#[rustfmt::skip]
pub const STEP: &[KeyDef] = &[
    row("x0_m", "m", KeyDefault::Required, Range::Closed(NEG_EDGE, EDGE), "rear edge, x (forward) in the ground frame", ""),
    row("x1_m", "m", KeyDefault::Required, Range::Closed(Bound::Plus { key: "x0_m", add: MIN_SIDE_M }, EDGE), "front edge, x", ""),
    row("z0_m", "m", KeyDefault::Omitted("the ground's edge −terrain.half_extent_m"), Range::Closed(NEG_EDGE, EDGE), "one side edge, z (sideways)", ""),
    row("z1_m", "m", KeyDefault::Omitted("the ground's edge terrain.half_extent_m"),
        Range::Closed(Bound::Plus { key: "z0_m", add: MIN_SIDE_M }, EDGE), "the other side edge, z", ""),
    row("height_m", "m", KeyDefault::Required, Range::Closed(n(1e-6), n(1e-2)), "height of the top above y = 0; a mm robot cannot climb 10 mm", ""),
];

/// The table of `[plant.<sub>]` (the robot's and the disturbances' are above, in their own
/// shapes: a table with a sub-table, an array of tables by kind).
pub fn table_of(sub: &str) -> Option<&'static [KeyDef]> {
    Some(match sub {
        "parametric" => PARAMETRIC,
        "deviations" => DEVIATIONS,
        "sensor_circuit" => SENSOR_CIRCUIT,
        "custom" => CUSTOM,
        "robot" => ROBOT,
        _ => return None,
    })
}
