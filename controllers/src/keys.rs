//! The key tables of each `[controller.<kind>]` (see [`models::keys`]): the validators in this
//! crate check their ranges from these rows, and `piezogait scenarios` prints them as the
//! scenario reference. A range changed here changes both. `[controller]`'s own table, whose
//! `kind` lists the registered kinds, is `config::CONTROLLER`.

use models::keys::table::{key, n, row, v};
use models::keys::{Bound, KeyDef, KeyDefault, Range};

/// `[controller.ha]`: the hybrid approach (§3.3).
#[rustfmt::skip]
pub const HA: &[KeyDef] = &[
    row("r", "output units", v("0.5"), Range::Finite, "target output; validate refuses one outside [0, DC gain] of the joint, 25 % margin", "(3.18)"),
    row("step_duration_s", "s", v("0.05"), Range::OpenClosed(n(0.0), n(10.0)), "step duration t_N", "(3.20)"),
    row("tau_p_s", "s", v("0.002"), Range::Closed(n(0.0), key("step_duration_s")), "initial pulse length τp¹", "(3.20)"),
    row("tau_s_s", "s", v("0.010"), Range::Closed(key("tau_p_s"), key("step_duration_s")), "initial standby end τs¹", "(3.20)"),
    row("f_d_hz", "Hz", v("150.0"), Range::OpenClosed(n(0.0), n(1e6)), "duty switching frequency f_d", "(3.20)"),
    row("tau_d_s", "s", v("0.001"), Range::Closed(n(0.0), Bound::Inv { key: "f_d_hz", scale: 1.0 }), "initial duty on-time τd¹", "(3.20)"),
    row("gamma_p", "s per unit error", v("0.009"), Range::Closed(n(0.0), n(1.0)), "τp update gain γp", "(3.18)"),
    row("gamma_s", "s per unit error", v("0.008"), Range::Closed(n(0.0), n(1.0)), "τs update gain γs", "(3.18)"),
    row("gamma_d_eff_s", "s per unit error", v("0.008"), Range::Closed(n(0.0), n(1.0)), "effective τd gain γd/f_d", "(3.18), (3.34)"),
    row("sample_period_ns", "ns", v("8300000"), Range::Int(n(1000.0), Bound::Key { key: "step_duration_s", scale: 1e9 / 3.0, label: "step_duration_s·1e9/3" }),
        "sample period Ts: at least 3 samples (y_p, y_s, y_d) in t_N", "§3.3.4"),
    row("max_change_p_s", "s", v("0.005"), Range::OpenClosed(n(0.0), n(10.0)), "δτp,max: largest change of τp per iteration", "(3.17)"),
    row("max_change_s_s", "s", v("0.005"), Range::OpenClosed(n(0.0), n(10.0)), "δτs,max", "(3.17)"),
    row("max_change_d_s", "s", v("0.005"), Range::OpenClosed(n(0.0), n(10.0)), "δτd,max", "(3.17)"),
    row("tau_p_range_s", "s", v("[0.0, 10.0]"), Range::Rule("[lo, hi] with 0 <= lo <= hi <= 10"), "allowed range of τp", "(3.17)"),
    row("tau_s_range_s", "s", v("[0.0, 10.0]"), Range::Rule("[lo, hi] with 0 <= lo <= hi <= 10"), "allowed range of τs", "(3.17)"),
    row("tau_d_range_s", "s", v("[0.0, 10.0]"), Range::Rule("[lo, hi] with 0 <= lo <= hi <= 10"), "allowed range of τd", "(3.17)"),
];

/// `[controller.saa]`: the SPSA-based approach (§3.4).
#[rustfmt::skip]
pub const SAA: &[KeyDef] = &[
    row("r", "output units", v("0.3"), Range::Finite, "target output at t_f; validate refuses one outside the signed sums of step responses, 25 % margin", "(3.41)"),
    row("t_f_s", "s", v("0.002"), Range::OpenClosed(n(0.0), n(10.0)), "final (measurement) time t_f", "(3.40)"),
    row("tau_init_s", "s", v("[0.0007, 0.0011, 0.0017]"), Range::Rule("1..=64 non-decreasing instants in [0, t_f_s]"),
        "initial switching instants τ¹; u = 1 on [τ(2q−1), τ(2q))", "(3.40)"),
    row("initial_on", "", v("false"), Range::Bool, "input level on [0, τ1)", "(3.40)"),
    row("release_s", "s", v("[]"), Range::Rule("increasing instants in (t_f_s, 10], the input ending off"),
        "fixed toggles after t_f (robot legs: release the stance load); empty: off at t_f", ""),
    row("variant", "", v("\"secant\""), Range::Choice(&["plain", "secant"]),
        "update rule: one-measurement SPSA as written, or local linear model + Newton step", "(3.42)–(3.44)"),
    row("a", "s² per unit cost", KeyDefault::Omitted("chosen by (3.45) after calibration_motions (plain only); §3.4.3 uses 1.3e-5"),
        Range::OpenClosed(n(0.0), n(1.0)), "gain a", "(3.42)"),
    row("c", "s", v("5e-5"), Range::OpenClosed(n(0.0), key("t_f_s")), "perturbation size c", "(3.43)"),
    row("a_g", "iterations", v("2000.0"), Range::Closed(n(0.0), n(1e9)), "stability constant A", "(3.42)"),
    row("alpha", "", v("0.602"), Range::OpenClosed(n(0.0), n(2.0)), "gain decay α", "(3.42)"),
    row("gamma", "", v("0.101"), Range::Closed(n(0.0), n(2.0)), "perturbation decay γ", "(3.43)"),
    row("desired_change_s", "s", v("5e-6"), Range::OpenClosed(n(0.0), key("t_f_s")), "smallest desired change of τ̂ at k = 1", "(3.45)"),
    row("calibration_motions", "", v("8"), Range::Int(Bound::Plus { key: "len(tau_init_s)", add: 1.0 }, n(1000.0)),
        "perturbed motions fitting max|g⁰| (at least Q + 1, Q = instants)", "(3.45)"),
    row("step_bound_s", "s", v("0.0"), Range::Closed(n(0.0), key("t_f_s")), "stop when ‖Δτ̂‖∞ falls below this; 0 disables", "step 9"),
    row("max_iterations", "", v("1000000"), Range::Int(n(1.0), n(1e9)), "stop after this many perturbed motions", "step 9"),
    row("constrain_346", "", v("true"), Range::Bool, "apply the ordering constraint on τ̂", "(3.46)"),
    row("noise_std", "output units", v("0.01"), Range::OpenClosed(n(0.0), n(10.0)), "secant: assumed measurement noise σ", "§3.4.3"),
    row("gradient_prior", "output units per s", KeyDefault::Omitted("3·max(|r|, noise_std)/t_f"), Range::OpenClosed(n(0.0), n(1e12)),
        "secant: prior σ of each ∂y_f/∂τ_i", ""),
    row("forgetting", "", v("0.995"), Range::OpenClosed(n(0.0), n(1.0)), "secant: forgetting factor per motion", ""),
    row("max_step_s", "s", v("2e-4"), Range::OpenClosed(n(0.0), key("t_f_s")), "secant: largest step of any τ̂ component per motion", ""),
    row("probe_snr", "", v("0.3"), Range::OpenClosed(n(0.0), n(100.0)), "secant: probe size in noise_std of the expected output change", ""),
    row("c_min_s", "s", v("2e-6"), Range::OpenClosed(n(0.0), key("c")), "secant: smallest probe c_k", ""),
];

/// `[controller.<ha|saa>.sensing_off]` (§5.1).
#[rustfmt::skip]
pub const SENSING_OFF: &[KeyDef] = &[
    row("tolerance", "output units", v("0.01"), Range::OpenClosed(n(0.0), n(10.0)), "convergence tolerance on the controller's error", "§5.1"),
    row("hold_iterations", "", v("3"), Range::Int(n(0.0), n(1e6)),
        "consecutive measured iterations within tolerance before sensing turns off; 0 = never", "§5.1"),
    row("recheck_every", "", v("0"), Range::Int(n(0.0), n(1e6)),
        "every N-th open-loop iteration is a measured re-check; 0 = never", "§5.1"),
];

const WEIGHT: &str = "the preset's";

/// `[controller.lqg]` (§5.2.1, §5.3.1); PWM uses it for its voltage command.
#[rustfmt::skip]
pub const LQG: &[KeyDef] = &[
    row("preset", "", v("\"tuned-macro-testbed\""),
        Range::Choice(&["paper-macro-testbed", "paper-mems-leg", "tuned-macro-testbed", "tuned-mems-leg"]),
        "weight preset; the weight keys below override it", "§5.2.1, §5.3.1"),
    row("q_x", "", KeyDefault::Omitted(WEIGHT), Range::Rule("one entry per state, each in [0, 1e12]"), "diagonal of the state weight Qx", "§5.2.1"),
    row("r_u", "", KeyDefault::Omitted(WEIGHT), Range::OpenClosed(n(0.0), n(1e12)), "input weight Ru", "§5.2.1"),
    row("q_k", "", KeyDefault::Omitted(WEIGHT), Range::Closed(n(0.0), n(1e12)), "Kalman process noise Qk", "§5.2.1"),
    row("r_k", "", KeyDefault::Omitted(WEIGHT), Range::OpenClosed(n(0.0), n(1e12)), "Kalman measurement noise Rk", "§5.2.1"),
    row("q_dist", "", KeyDefault::Omitted("the preset's (0 without a preset)"), Range::Closed(n(0.0), n(1e12)),
        "input-disturbance random-walk variance per sample", ""),
    row("r", "output units", v("0.4"), Range::Finite, "reference, a held output; validate refuses one outside [0, DC gain] of the joint, 25 % margin", "(3.31), (3.58)"),
    row("sample_period_ns", "ns", v("1000000"), Range::Int(n(1000.0), n(1e9)), "sample and command period Ts (< window_s)", "§5.2.1"),
    row("window_s", "s", v("0.05"), Range::OpenClosed(n(0.0), n(10.0)), "step window: samples at 0, Ts, … ≤ window; off after", ""),
    row("replay_after_first", "", v("false"), Range::Bool, "sensing off after the first iteration: replay its commands", "§5.1"),
];

/// `[controller.pwm]`.
#[rustfmt::skip]
pub const PWM: &[KeyDef] = &[row(
    "carrier_hz", "Hz", v("5000.0"), Range::OpenClosed(n(0.0), n(1e8)),
    "PWM carrier frequency (§5.3.1 uses 37000)", "§5.2.1",
)];

/// `[controller.open_loop]`.
#[rustfmt::skip]
pub const OPEN_LOOP: &[KeyDef] = &[
    row("initial_on", "", v("false"), Range::Bool, "input level from t = 0", ""),
    row("toggles_s", "s", v("[]"), Range::Rule("non-decreasing instants in [0, 10] s"), "switching instants after the iteration start", ""),
    row("sample_first_ns", "ns", v("0"), Range::Rule("an integer >= 0"), "first sample after the iteration start", ""),
    row("sample_period_ns", "ns", v("1000000"), Range::Int(n(1.0), n(1e10)), "sample period (checked when sample_count > 1)", ""),
    row("sample_count", "", v("0"), Range::Int(n(0.0), n(1e5)), "samples per iteration", ""),
    row("r", "output units", KeyDefault::Omitted("no error reported"), Range::Finite, "reference: the reported error is |y_last − r|", ""),
];

/// `[controller.external]`.
#[rustfmt::skip]
pub const EXTERNAL: &[KeyDef] = &[
    row("command", "", KeyDefault::Required, Range::Rule("[\"program\", \"arg\", …], a non-empty program name"),
        "the user's controller program (see Write your own controller)", ""),
    row("params", "", v("{}"), Range::Rule("any table"), "passed to the program unchanged, as JSON", ""),
];
