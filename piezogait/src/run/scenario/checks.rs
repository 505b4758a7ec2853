//! The checks of a scenario beyond each table's own ranges: that the controller's first
//! iteration fits the plant's (a dry run), that a leg's joints share one sensing schedule,
//! the `[run]` ranges, and which `[controller.<kind>]` tables the selected kind leaves unused.

use controllers::api::SamplePlan;
use controllers::config::{ControllerConfig, LINK_KEYS};
use controllers::kind::Reach;
use plant_proc::config::PlantConfig;

use crate::run::scenario::RunSection;
use crate::run::scenario::problem::Problem;
use crate::run::scenario::reference::tables;

/// Builds the controller and plans its first iteration, so a schedule that cannot fit the
/// plant's iteration or a message is refused before anything starts.
/// The joints of a leg are sampled together (one observation per leg and instant), so the
/// joints' first-iteration plans must be shareable, by the same rule the controller shell
/// applies every iteration ([`SamplePlan::shared_with`]).
pub fn same_sensing_schedule(
    plans: &[SamplePlan],
    default_plan: SamplePlan,
    joints: usize,
) -> Result<(), String> {
    let plan = |j: usize| plans.get(j).copied().unwrap_or(default_plan);
    let mut leg = plan(0);
    for j in 1..joints {
        leg = leg.shared_with(plan(j)).ok_or_else(|| {
            format!(
                "joint_controller[{j}]: samples at {} but the leg's other joints at {}; allowed: \
                 the joints of a leg share one sensing schedule (same sample instants, e.g. the \
                 same t_f_s, or none)",
                describe_plan(plan(j)),
                describe_plan(leg)
            )
        })?;
    }
    Ok(())
}

fn describe_plan(p: SamplePlan) -> String {
    if p.count == 0 {
        return "no instants".into();
    }
    let times: Vec<String> = (0..p.count.min(4))
        .map(|i| format!("{} s", p.offset_ns(i) as f64 * 1e-9))
        .collect();
    let more = if p.count > 4 { ", …" } else { "" };
    format!("[{}{more}] ({} samples)", times.join(", "), p.count)
}

/// Builds the controller and checks its first iteration against the plant; returns its
/// sample plan.
pub fn dry_run(plant: &PlantConfig, controller: &ControllerConfig) -> Result<SamplePlan, Problem> {
    use controllers::api::Program;
    // An external program plans at run time; the plant checks every program it is sent.
    if !controller.params().built_here() {
        return Ok(SamplePlan::NONE);
    }
    let p = plant.preset()?;
    let m = &p.model;
    let model = controllers::lqg::NominalModel {
        a: m.a.clone(),
        b: m.b.clone(),
        c: m.c.clone(),
        u_max_v: p.u_max_v,
    };
    controller.validate_within(plant.step_period_s)?;
    reachable_target(&p, controller)?;
    let mut c = controller.build(Some(&model), 0)?;
    let plan = c.begin_iteration(1);
    let period_ns = (plant.step_period_s * 1e9).round() as u64;
    let s = plan.samples;
    if s.count > 0 {
        let last = s.offset_ns(s.count - 1);
        if last >= period_ns {
            return Err(Problem::from_message(format!(
                "controller: its last sample at {} s falls outside the plant's iteration \
                 (plant.step_period_s = {} s); allowed: sample instants < step_period_s",
                last as f64 * 1e-9,
                plant.step_period_s
            )));
        }
    }
    if let Program::OnOff { toggles_s, .. } = &plan.program
        && let Some(&last) = toggles_s.last()
        && last >= plant.step_period_s
    {
        return Err(Problem::from_message(format!(
            "controller: its first iteration switches at {last:?} s, beyond the plant's \
             iteration (plant.step_period_s = {:?} s); allowed: switching instants < \
             step_period_s",
            plant.step_period_s
        )));
    }
    if let Program::OnOff { toggles_s, .. } = &plan.program
        && toggles_s.len() > ipc_types::MAX_TOGGLES
    {
        return Err(Problem::from_message(format!(
            "controller: one iteration's program needs {} switching instants; allowed: at most \
             {} (MAX_TOGGLES) — lower the drive frequency or the step duration",
            toggles_s.len(),
            ipc_types::MAX_TOGGLES
        )));
    }
    Ok(s)
}

/// The `[run]` ranges, from their rows of [`tables::RUN`], then the placement's CPUs.
pub fn validate_run(r: &RunSection) -> Result<(), String> {
    for (key, v) in [
        ("timeout_s", r.timeout_s),
        ("frames_hz", r.frames_hz),
        ("legs_per_process", r.legs_per_process as f64),
        ("realtime_priority", f64::from(r.realtime_priority)),
        ("stderr_limit_bytes", r.stderr_limit_bytes as f64),
    ] {
        let d = models::keys::def(tables::RUN, key);
        d.check(v, &|_| f64::NAN).map_err(|allowed| {
            let shown = match d.range {
                models::keys::Range::Int(..) => format!("{}", v as u64),
                _ => format!("{v:?}"),
            };
            format!("run.{key}: is {shown}; allowed: {allowed}")
        })?;
    }
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    placement(r).validate(cpus)
}

/// `run.allow_inject = true` needs a plant with a body: a plant of independent joints has
/// nothing `piezogait inject` could disturb, so every injection would be refused.
pub fn inject_needs_a_body(r: &RunSection, is_robot: bool) -> Result<(), String> {
    if r.allow_inject && !is_robot {
        return Err(
            "run.allow_inject: is true; allowed: false when plant.model = \"joint\" \
                    (independent joints have no body for `piezogait inject` to disturb; \
                    injection needs plant.model = \"robot\")"
                .into(),
        );
    }
    Ok(())
}

/// Where the run's processes go (`run.cpu_affinity`, `run.realtime_priority`).
pub fn placement(r: &RunSection) -> ipc_types::placement::Placement {
    ipc_types::placement::Placement {
        cpu_affinity: r.cpu_affinity.clone(),
        realtime_priority: r.realtime_priority,
    }
}

/// The `[controller.<kind>]` tables of `table` (a `[controller]` or `[[joint_controller]]`
/// table at `prefix`) that the selected kind does not read: a warning each, naming the table
/// and the kind (`--set controller.kind=lqg` on an SAA scenario leaves `[controller.saa]`).
pub fn unused_tables(prefix: &str, table: &toml::Table, c: &ControllerConfig) -> Vec<String> {
    let def = c.kind.def();
    let kind = def.name;
    let used: Vec<&str> = def.tables.iter().map(|t| t.name).collect();
    // Scalars (`kind`, `latency_s`, ...) belong to every kind; only kinds' tables can be unused.
    table
        .iter()
        .filter(|(_, v)| v.is_table())
        .map(|(k, _)| k)
        .filter(|k| !used.contains(&k.as_str()))
        .map(|k| {
            format!(
                "{prefix}.{k} is set but not used: {prefix}.kind = \"{kind}\" reads only {}",
                used.iter()
                    .map(|u| format!("{prefix}.{u}"))
                    .collect::<Vec<_>>()
                    .join(" and ")
            )
        })
        .collect()
}

/// The `[controller]` keys no joint reads when every joint of a leg has its own
/// `[[joint_controller]]`: a warning each, naming the key (`--set controller.saa.r=0.1` on a
/// robot scenario would otherwise change nothing, silently). `kind` is read (the run's kind)
/// and so are the link keys ([`LINK_KEYS`]), which every joint table that does not set them
/// inherits. `[controller.external]` of `kind = "external"` is exempt: its command is required
/// to validate even when every joint names its own.
pub fn shadowed_keys(table: &toml::Table, c: &ControllerConfig, joints: usize) -> Vec<String> {
    // A kind not built here reads its tables in every process that starts its program.
    let required: Vec<&str> = match c.params().built_here() {
        true => Vec::new(),
        false => c.kind.def().tables.iter().map(|t| t.name).collect(),
    };
    let mut keys = Vec::new();
    for (k, v) in table {
        let read = k == "kind" || LINK_KEYS.contains(&k.as_str()) || required.contains(&k.as_str());
        if !read {
            leaf_keys(k, v, &mut keys);
        }
    }
    keys.into_iter()
        .map(|k| {
            format!(
                "controller.{k} is set but not used: each of the {joints} joints has its own \
                 [[joint_controller]]; set joint_controller.<j>.{k} for joint j in 0..={}",
                joints.saturating_sub(1)
            )
        })
        .collect()
}

/// The dotted keys of the values under `path` (an empty table counts as one).
fn leaf_keys(path: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v.as_table() {
        Some(t) if !t.is_empty() => {
            for (k, v) in t {
                leaf_keys(&format!("{path}.{k}"), v, out);
            }
        }
        _ => out.push(path.to_owned()),
    }
}

/// `[plant]` keys only a robot reads, set on a scenario of independent joints.
pub fn robot_keys_on_joints(plant: Option<&toml::Value>, model_is_robot: bool) -> Vec<String> {
    let Some(plant) = plant.and_then(|p| p.as_table()).filter(|_| !model_is_robot) else {
        return Vec::new();
    };
    ["robot", "gait"]
        .into_iter()
        .filter(|k| plant.contains_key(*k))
        .map(|k| {
            format!(
                "plant.{k} is set but not used: plant.model = \"joint\" (only model = \"robot\" reads it)"
            )
        })
        .collect()
}

/// Margin on the nominal joint's reachable outputs for the members of its uncertainty
/// family and its nonlinear terms, which the linear bounds do not cover.
const REACH_MARGIN: f64 = 0.25;

/// The nominal joint `m` from rest: the smallest and largest step response s(t) = ∫₀ᵗ h
/// of its impulse response h = C e^{As} B on [0, `until`] (every 0.02 / |λ|max or finer, exact
/// one-step transition e^{A·dt}).
struct Response {
    s_min: f64,
    s_max: f64,
}

fn response(m: &models::joint::LinearModel, until: f64) -> Option<Response> {
    let eig = m.eigenvalues();
    let fastest = eig.iter().map(|e| e.norm()).fold(0.0_f64, f64::max);
    let slowest = (eig.iter().map(|e| -e.re))
        .filter(|r| *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !(fastest > 0.0 && slowest.is_finite()) {
        return None;
    }
    // Fine against the fastest mode, and at least 200 steps to `until` (a slow custom joint's
    // one 0.02/|λ| step would overshoot t_f and record nothing).
    let dt = (0.02 / fastest).min(until / 200.0);
    let steps = (until / dt).ceil().min(4e6) as usize;
    let phi = (&m.a * dt).exp();
    let mut x = m.b.clone();
    let mut r = Response {
        s_min: 0.0,
        s_max: 0.0,
    };
    let (mut h_prev, mut s) = ((&m.c * &x)[(0, 0)], 0.0);
    for k in 1..=steps {
        x = &phi * x;
        let h = (&m.c * &x)[(0, 0)];
        s += 0.5 * (h + h_prev) * dt;
        if k as f64 * dt <= until {
            (r.s_min, r.s_max) = (r.s_min.min(s), r.s_max.max(s));
        }
        h_prev = h;
    }
    Some(r)
}

/// The outputs controller `c` can drive the nominal joint `m` to, before the margin:
/// SAA's y(t_f) is a signed sum of step responses, one per switch of its Q instants (and
/// the initial level), so it lies within n_on·s_min − n_off·s_max .. n_on·s_max −
/// n_off·s_min over [0, t_f]. HA's duty phase (3.20) and LQG/PWM's held step regulate a
/// steady output: with the input in [0, 1] (on level u_max folded into B) its mean is the
/// duty (or the mean input) times the DC gain −C A⁻¹ B of (3.31)/(3.58), so the targets
/// they can hold lie in [min(0, K), max(0, K)] (K = 0.2255 rad for (3.58): LQG's default
/// r = 0.4 is out of reach on the mems-leg joint). None for open loop, whose r only labels
/// errors, and for an external program.
pub fn reachable_outputs(
    m: &models::joint::LinearModel,
    c: &ControllerConfig,
) -> Option<(f64, f64)> {
    match c.target()?.reach {
        Reach::Switching {
            t_f_s,
            switches: q,
            initial_on,
        } => {
            let r = response(m, t_f_s)?;
            // Switches to on: the initial level if on, then every other instant, starting
            // with the first if the joint starts off (instant 0 turns it on).
            let first_on = usize::from(initial_on);
            let n_on = usize::from(initial_on) + (first_on..q).step_by(2).count();
            let n_off = q + usize::from(initial_on) - n_on;
            let (on, off) = (n_on as f64, n_off as f64);
            Some((on * r.s_min - off * r.s_max, on * r.s_max - off * r.s_min))
        }
        Reach::Held => {
            let k = m.static_gain();
            k.is_finite().then(|| (k.min(0.0), k.max(0.0)))
        }
    }
}

/// The controller's target r must be an output the joint can reach (with
/// [`REACH_MARGIN`]): `controller.saa.r = -5` on a joint whose SAA motions end within
/// −0.4..0.9 rad can never converge.
fn reachable_target(p: &models::joint::JointPreset, c: &ControllerConfig) -> Result<(), String> {
    let (Some(target), Some((lo, hi))) = (c.target(), reachable_outputs(&p.model, c)) else {
        return Ok(());
    };
    let r = target.r;
    let span = (hi - lo).abs();
    let (lo, hi) = (lo - REACH_MARGIN * span, hi + REACH_MARGIN * span);
    if r >= lo && r <= hi {
        return Ok(());
    }
    // " rad", or nothing for a dimensionless output.
    let unit = match p.output_unit {
        "1" => String::new(),
        u => format!(" {u}"),
    };
    let kind = target.table;
    // Four decimals read well for the shipped joints; a slow custom joint's reach may be far
    // below 1e-4, where they would print [0.0000, 0.0000].
    let shown = |v: f64| {
        if span >= 1e-3 {
            format!("{v:.4}")
        } else {
            format!("{v:.3e}")
        }
    };
    let margin_for = if p.name == "custom" {
        "model error"
    } else {
        "its uncertainty family"
    };
    Err(format!(
        "controller.{kind}.r = {r:?}{unit}: allowed [{}, {}]{unit}, the outputs \
         the {} joint can reach {} with its input in [0, u_max] (with a {}% margin for \
         {margin_for})",
        shown(lo),
        shown(hi),
        p.name,
        match target.reach {
            Reach::Switching { .. } => "at t_f from rest under this switching schedule",
            Reach::Held => "and hold (DC gain −C A⁻¹ B, (3.31)/(3.58))",
        },
        (REACH_MARGIN * 100.0) as u32
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(kind: &str, r: f64) -> ControllerConfig {
        let text = format!("kind = \"{kind}\"\n[{kind}]\nr = {r}\n");
        toml::from_str(&text).unwrap()
    }

    /// A first-order joint, h = (g/τ)·e^{−t/τ} > 0: HA reaches [0, g].
    #[test]
    fn a_first_order_joint_reaches_zero_to_its_static_gain() {
        let m = models::joint::LinearModel::new(
            nalgebra::DMatrix::from_element(1, 1, -50.0),
            nalgebra::DVector::from_element(1, 100.0),
            nalgebra::RowDVector::from_element(1, 1.0),
        )
        .unwrap();
        let (lo, hi) = reachable_outputs(&m, &shipped("ha", 0.5)).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 2.0).abs() < 1e-3, "{hi}");
    }

    /// A slow joint (|λ| ≈ 1/s) seen over t_f = 2 ms: one 0.02/|λ| step overshot t_f and
    /// recorded nothing, so its reach read [0, 0]. From rest, one step response of the double
    /// integrator-like joint ẍ = −ẋ − x + u reaches about t²/2 = 2e-6 by 2 ms.
    #[test]
    fn a_slow_joints_reach_is_resolved_within_t_f() {
        let m = models::joint::LinearModel::new(
            nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -1.0]),
            nalgebra::DVector::from_column_slice(&[0.0, 1.0]),
            nalgebra::RowDVector::from_row_slice(&[1.0, 0.0]),
        )
        .unwrap();
        let s = response(&m, 0.002).unwrap();
        assert!((s.s_max - 2e-6).abs() < 2e-8, "{}", s.s_max);
    }

    /// Issue 17: `controller.saa.r = -5` passed validation on the mems-leg joint; 0.3 rad,
    /// the shipped target, must pass.
    #[test]
    fn saa_targets_the_mems_leg_cannot_reach_are_refused() {
        let p = models::joint::preset("mems-leg").unwrap();
        assert_eq!(reachable_target(&p, &shipped("saa", 0.3)), Ok(()));
        // One switch, on at τ₁ from rest (analyze energy's Q = 1): y(t_f) is one step
        // response, up to its overshoot peak, so 0.3 rad is reachable.
        let mut one = shipped("saa", 0.3);
        one.saa.tau_init_s = vec![0.0005];
        assert_eq!(reachable_target(&p, &one), Ok(()));
        let e = reachable_target(&p, &shipped("saa", -5.0)).unwrap_err();
        assert!(
            e.starts_with("controller.saa.r = -5.0 rad: allowed ["),
            "{e}"
        );
    }

    /// Issue 17: HA's reachable check was the impulse response's positive and negative areas
    /// (±8 on the lightly damped (3.31)), so `validate ha-macro --set controller.ha.r=-5`
    /// passed. HA's duty phase holds duty × DC gain: [0, K] with the 25 % margin.
    #[test]
    fn ha_targets_are_held_to_the_dc_gain() {
        let p = models::joint::preset("macro-testbed").unwrap();
        let k = p.model.static_gain();
        assert!((k - 0.837).abs() < 5e-4, "(3.31)'s static gain {k}");
        assert_eq!(reachable_target(&p, &shipped("ha", 0.5)), Ok(()));
        assert_eq!(reachable_target(&p, &shipped("ha", 1.04)), Ok(()));
        let e = reachable_target(&p, &shipped("ha", -5.0)).unwrap_err();
        let range = format!("[{:.4}, {:.4}]", -0.25 * k, 1.25 * k);
        assert!(
            e.starts_with(&format!("controller.ha.r = -5.0: allowed {range}, ")),
            "{e}"
        );
        assert!(reachable_target(&p, &shipped("ha", 1.05)).is_err());
    }

    /// LQG and PWM hold r with the input in [0, 1]: their shared default r = 0.4 is beyond
    /// (3.58)'s DC gain, 0.2255 rad (0.2819 rad with the margin), but within (3.31)'s; the
    /// shipped mems-leg scenarios' 0.15 rad passes.
    #[test]
    fn lqg_and_pwm_targets_are_held_to_the_dc_gain() {
        let mems = models::joint::preset("mems-leg").unwrap();
        let k = mems.model.static_gain();
        assert!((k - 0.2255).abs() < 5e-4, "(3.58)'s static gain {k}");
        let lqg = |kind: &str, r: f64| -> ControllerConfig {
            toml::from_str(&format!("kind = \"{kind}\"\n[lqg]\nr = {r}\n")).unwrap()
        };
        for kind in ["lqg", "pwm"] {
            let e = reachable_target(&mems, &lqg(kind, 0.4)).unwrap_err();
            assert!(
                e.starts_with("controller.lqg.r = 0.4 rad: allowed [-0.0564, 0.2819] rad, "),
                "{e}"
            );
            assert_eq!(reachable_target(&mems, &lqg(kind, 0.15)), Ok(()));
            assert_eq!(reachable_target(&mems, &lqg(kind, 0.28)), Ok(()));
        }
        let macro_testbed = models::joint::preset("macro-testbed").unwrap();
        assert_eq!(reachable_target(&macro_testbed, &lqg("lqg", 0.4)), Ok(()));
        assert!(reachable_target(&macro_testbed, &lqg("pwm", -0.3)).is_err());
    }
}
