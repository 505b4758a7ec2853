//! The physics law suite: the robot against laws nobody here wrote — Newton (free fall,
//! momentum after a push), Coulomb (sliding at g·(sin θ − μ·cos θ), sticking below tan⁻¹ μ),
//! rest (no slip, no creep, normal forces equal to the weight) and the joint model (a leg's
//! free oscillation against (3.58)). Every joint is driven with `u = 0` throughout, so only
//! the rigid-body physics and the joints' own springs act.
//!
//! Each check returns a [`LawCheck`]: the error it measured beside the tolerance it is held
//! to. The tests (`plant-proc/tests/laws.rs`) assert them with the tolerances written there
//! as absolute numbers (so a change of step cannot loosen a test by itself);
//! `piezogait bench laws` prints them.

use ipc_types::JointProgram;
use models::joint::{JointPreset, TruePlant, simulate_on_off};

use crate::bank::PlantBody;
use crate::drive::JointDrive;

use super::fidelity::uneven_ends;
use super::{LIFT, RobotBody, RobotError, RobotParams, TerrainKind, TerrainParams};

/// One law, measured.
#[derive(Debug, Clone, PartialEq)]
pub struct LawCheck {
    /// What was checked, e.g. "free fall: velocity at 60 ms".
    pub law: String,
    /// The measured error (in `unit`).
    pub error: f64,
    /// What the law allows (in `unit`).
    pub tolerance: f64,
    pub unit: &'static str,
}

impl LawCheck {
    pub fn holds(&self) -> bool {
        self.error <= self.tolerance
    }
}

/// A robot of `p` at rest with every joint off, and its drives.
struct Rig {
    body: RobotBody,
    drives: Vec<JointDrive>,
}

impl Rig {
    fn new(p: &RobotParams, preset: &JointPreset) -> Result<Rig, RobotError> {
        let body = RobotBody::new(p, preset, 1)?;
        let drives = (0..body.legs() * body.joints_per_leg())
            .map(|i| JointDrive::new(body.u_max_v(i / 2, i % 2)))
            .collect();
        Ok(Rig { body, drives })
    }

    /// Advances `ns` in 1 ms windows (the last one shorter).
    fn run(&mut self, ns: u64) {
        let horizon = vec![u64::MAX; self.body.legs()];
        let end = self.body.time_ns() + ns;
        while self.body.time_ns() < end {
            let from = self.body.time_ns();
            let to = (from + 1_000_000).min(end);
            self.body
                .advance(from, to, &mut self.drives, &horizon, &mut |_, _| {});
        }
    }

    fn mass_kg(&self) -> f64 {
        self.body.mass_kg().expect("a robot has a mass")
    }

    /// The centre of mass's velocity (m/s).
    fn com_velocity(&self) -> [f64; 3] {
        let m = self.mass_kg();
        self.body.momentum().linear_n_s.map(|p| p / m)
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The substep (s): semi-implicit Euler's position bias is g·t·h/2.
fn substep_s(p: &RobotParams) -> f64 {
    p.dt_ns as f64 * 1e-9 / p.solver_substeps as f64
}

/// Dropped from 20 mm, 60 ms of fall (it lands after 63.9 ms): the centre of mass's velocity
/// against g·t (relative) and its drop against ½·g·t² (m; semi-implicit Euler drops
/// ½·g·t·(t + h), so the tolerance is g·t·h/2 + 1e-9 m).
pub fn free_fall(p: &RobotParams, preset: &JointPreset) -> Result<[LawCheck; 2], RobotError> {
    let p = RobotParams {
        spawn_clearance_m: 20e-3,
        terrain: TerrainParams::default(),
        ..p.clone()
    };
    let mut rig = Rig::new(&p, preset)?;
    let y0 = rig.body.centre_of_mass()[1];
    let t = 60e-3;
    rig.run(60_000_000);
    let g = p.gravity_m_s2;
    let v = rig.com_velocity();
    let drop = y0 - rig.body.centre_of_mass()[1];
    let ideal = 0.5 * g * t * t;
    Ok([
        LawCheck {
            law: "free fall: velocity after 60 ms vs g·t".into(),
            error: (norm(sub(v, [0.0, -g * t, 0.0])) / (g * t)),
            tolerance: 1e-9,
            unit: "relative",
        },
        LawCheck {
            law: "free fall: drop after 60 ms vs ½·g·t²".into(),
            error: (drop - ideal).abs(),
            tolerance: g * t * substep_s(&p) / 2.0 + 1e-9,
            unit: "m",
        },
    ])
}

/// A push of `impulse_n_s` along +x in free space (gravity off, 10 mm clear of the ground),
/// at the centre of mass or 0.5 mm above it: the robot's linear momentum after 1 ms against
/// the impulse, and its angular momentum about its centre of mass against r × J (both
/// relative to the impulse's, J and |r|·J).
pub fn push_in_free_space(
    p: &RobotParams,
    preset: &JointPreset,
    impulse_n_s: f64,
    off_centre: bool,
) -> Result<[LawCheck; 2], RobotError> {
    let p = RobotParams {
        spawn_clearance_m: 10e-3,
        gravity_m_s2: 0.0,
        terrain: TerrainParams::default(),
        ..p.clone()
    };
    let mut rig = Rig::new(&p, preset)?;
    let c = rig.body.centre_of_mass();
    let r = [0.0, if off_centre { 0.5e-3 } else { 0.0 }, 0.0];
    let j = [impulse_n_s, 0.0, 0.0];
    rig.body
        .apply_push_at(j, [c[0] + r[0], c[1] + r[1], c[2] + r[2]]);
    rig.run(1_000_000);
    let m = rig.body.momentum();
    let where_ = if off_centre { "0.5 mm above" } else { "at" };
    let l_ref = if off_centre {
        0.5e-3 * impulse_n_s
    } else {
        impulse_n_s * 1e-3
    };
    Ok([
        LawCheck {
            law: format!("push {impulse_n_s:e} N·s {where_} the centre: linear momentum"),
            error: norm(sub(m.linear_n_s, j)) / impulse_n_s,
            tolerance: 1e-6,
            unit: "relative",
        },
        LawCheck {
            law: format!("push {impulse_n_s:e} N·s {where_} the centre: angular momentum"),
            error: norm(sub(m.angular_n_m_s, cross(r, j))) / l_ref,
            tolerance: 1e-6,
            unit: "relative",
        },
    ])
}

/// A push straight down into flat ground on the robot at rest (after 20 ms), `times` the
/// largest a scenario may ask for ([`RobotParams::resolvable_speed_m_s`]): over the next
/// 5 ms, the deepest any foot centre came below its resting height above the ground,
/// against the foot's radius (deeper, the foot has passed through the surface).
pub fn push_into_ground(
    p: &RobotParams,
    preset: &JointPreset,
    times: f64,
) -> Result<LawCheck, RobotError> {
    let p = RobotParams {
        terrain: TerrainParams::default(),
        spawn_clearance_m: 0.0,
        ..p.clone()
    };
    let mut rig = Rig::new(&p, preset)?;
    rig.run(20_000_000);
    let j = times * rig.mass_kg() * p.resolvable_speed_m_s();
    rig.body
        .apply_push_at([0.0, -j, 0.0], rig.body.centre_of_mass());
    let mut lowest = f64::MAX;
    let horizon = vec![u64::MAX; rig.body.legs()];
    for _ in 0..125 {
        let from = rig.body.time_ns();
        let to = from + p.dt_ns;
        rig.body
            .advance(from, to, &mut rig.drives, &horizon, &mut |_, _| {});
        for (f, _) in rig.body.feet() {
            lowest = lowest.min(f[1]);
        }
    }
    Ok(LawCheck {
        law: format!("push of {j:.3e} N·s down into the ground: deepest foot penetration"),
        error: (p.foot_radius_m - lowest).max(0.0),
        tolerance: p.foot_radius_m,
        unit: "m",
    })
}

fn slope(p: &RobotParams, deg: f64, mu: f64) -> RobotParams {
    RobotParams {
        friction: mu,
        terrain: TerrainParams {
            kind: TerrainKind::Slope,
            slope_deg: deg,
            ..TerrainParams::default()
        },
        ..p.clone()
    }
}

/// The robot on a `deg` slope with μ below tan θ: once every foot slides (after 50 ms), the
/// centre of mass accelerates down the slope at g·(sin θ − μ·cos θ) (relative error of the
/// acceleration over [50, 250] ms).
pub fn coulomb_slide(
    p: &RobotParams,
    preset: &JointPreset,
    deg: f64,
    mu: f64,
) -> Result<LawCheck, RobotError> {
    let p = slope(p, deg, mu);
    let th = deg.to_radians();
    let along = |v: [f64; 3]| v[0] * th.cos() + v[1] * th.sin();
    let mut rig = Rig::new(&p, preset)?;
    rig.run(50_000_000);
    let v0 = along(rig.com_velocity());
    rig.run(200_000_000);
    let v1 = along(rig.com_velocity());
    let a = -(v1 - v0) / 0.2;
    let coulomb = p.gravity_m_s2 * (th.sin() - mu * th.cos());
    Ok(LawCheck {
        law: format!("slide on {deg}° at μ {mu}: acceleration vs g·(sin θ − μ·cos θ)"),
        error: (a / coulomb - 1.0).abs(),
        tolerance: 5e-3,
        unit: "relative",
    })
}

/// What a robot placed on ground it should hold does: after 50 ms of settling, over the
/// next `hold_ns`, each foot's total slip along the ground (m, the largest), the largest
/// mean body speed over any 0.1 s window (m/s) and the body's creep (displacement per
/// second, m/s).
pub struct Rest {
    pub foot_slip_m: f64,
    pub window_speed_m_s: f64,
    pub creep_m_s: f64,
    /// |Σ normal forces| / (weight · cos θ) − 1 at the end (on a slope friction carries
    /// the rest of the weight).
    pub normal_force_error: f64,
}

/// The robot at rest on a `deg` slope (0: flat) of friction `mu` for 50 ms + `hold_ns`.
pub fn rest(
    p: &RobotParams,
    preset: &JointPreset,
    deg: f64,
    mu: f64,
    hold_ns: u64,
) -> Result<Rest, RobotError> {
    let p = if deg == 0.0 {
        RobotParams {
            friction: mu,
            terrain: TerrainParams::default(),
            ..p.clone()
        }
    } else {
        slope(p, deg, mu)
    };
    let mut rig = Rig::new(&p, preset)?;
    rig.run(50_000_000);
    let feet0: Vec<[f64; 3]> = rig.body.feet().iter().map(|f| f.0).collect();
    let mut prev_feet = feet0.clone();
    let mut slip = vec![0.0; feet0.len()];
    let start = rig.body.body_pose().position;
    // Body positions every ms, for the 0.1 s windows.
    let mut track = vec![start];
    let ms = hold_ns / 1_000_000;
    for _ in 0..ms {
        rig.run(1_000_000);
        track.push(rig.body.body_pose().position);
        for (k, f) in rig.body.feet().iter().enumerate() {
            slip[k] += norm(sub(f.0, prev_feet[k]));
            prev_feet[k] = f.0;
        }
    }
    let window_speed_m_s = track
        .windows(101)
        .map(|w| norm(sub(w[100], w[0])) / 0.1)
        .fold(0.0, f64::max);
    let end = *track.last().expect("at least the start");
    let weight = rig.mass_kg() * p.gravity_m_s2 * deg.to_radians().cos();
    Ok(Rest {
        foot_slip_m: slip.iter().copied().fold(0.0, f64::max),
        window_speed_m_s,
        creep_m_s: norm(sub(end, start)) / (ms as f64 * 1e-3),
        normal_force_error: (norm(rig.body.ground_normal_force_n()) / weight - 1.0).abs(),
    })
}

/// The rest checks of [`rest`] against the acceptance's limits: slip < 1 µm, window speed
/// < 1e-4 m/s (Drake's default stiction tolerance), creep < 1 µm/s, normal forces within
/// 1e-3 of the weight.
pub fn rest_checks(
    p: &RobotParams,
    preset: &JointPreset,
    deg: f64,
    mu: f64,
) -> Result<[LawCheck; 4], RobotError> {
    let r = rest(p, preset, deg, mu, 1_000_000_000)?;
    let on = if deg == 0.0 {
        format!("flat ground, μ {mu}")
    } else {
        format!("{deg}° slope, μ {mu}")
    };
    Ok([
        LawCheck {
            law: format!("rest on {on}: largest foot slip over 1 s"),
            error: r.foot_slip_m,
            tolerance: 1e-6,
            unit: "m",
        },
        LawCheck {
            law: format!("rest on {on}: largest mean body speed over 0.1 s"),
            error: r.window_speed_m_s,
            tolerance: 1e-4,
            unit: "m/s",
        },
        LawCheck {
            law: format!("rest on {on}: body creep"),
            error: r.creep_m_s,
            tolerance: 1e-6,
            unit: "m/s",
        },
        LawCheck {
            law: format!("rest on {on}: Σ normal forces vs the weight's normal part"),
            error: r.normal_force_error,
            tolerance: 1e-3,
            unit: "relative",
        },
    ])
}

/// A leg's free oscillation: the body pinned, gravity off, leg 2's lift joint pulsed on for
/// 0.2 ms and then left alone for 2 ms; its angle at uneven window ends against (3.58)'s
/// exact response to the same input (max error, rad).
pub fn free_oscillation(p: &RobotParams, preset: &JointPreset) -> Result<LawCheck, RobotError> {
    let p = RobotParams {
        gravity_m_s2: 0.0,
        spawn_clearance_m: 1e-3,
        terrain: TerrainParams::default(),
        ..p.clone()
    };
    let mut rig = Rig::new(&p, preset)?;
    rig.body.set_body_fixed(true);
    let (leg, off_at) = (2, [0.2e-3]);
    let program = JointProgram::on_off(true, &off_at).expect("a valid schedule");
    rig.drives[leg * 2 + LIFT]
        .apply(0, &program)
        .expect("a program at t = 0 applies");
    let ends = uneven_ends(2_200_000);
    let times: Vec<f64> = ends.iter().map(|&t| t as f64 * 1e-9).collect();
    let model = simulate_on_off(&TruePlant::nominal(preset), true, &off_at, &times);
    let horizon = vec![u64::MAX; rig.body.legs()];
    let mut worst: f64 = 0.0;
    for (k, &to) in ends.iter().enumerate() {
        let from = rig.body.time_ns();
        rig.body
            .advance(from, to, &mut rig.drives, &horizon, &mut |_, _| {});
        worst = worst.max((rig.body.output(leg, LIFT) - model[k]).abs());
    }
    Ok(LawCheck {
        law: "free oscillation of a leg after a 0.2 ms pulse vs (3.58)".into(),
        error: worst,
        tolerance: 1e-5,
        unit: "rad",
    })
}

/// Every law at the settings of `p` (its terrain and friction replaced where a law needs
/// its own): what `piezogait bench laws` prints.
pub fn suite(p: &RobotParams, preset: &JointPreset) -> Result<Vec<LawCheck>, RobotError> {
    let mut out = Vec::new();
    out.extend(free_fall(p, preset)?);
    for j in [1e-7, 1e-5, 1e-3] {
        for off in [false, true] {
            out.extend(push_in_free_space(p, preset, j, off)?);
        }
    }
    for times in [1.0, 10.0] {
        out.push(push_into_ground(p, preset, times)?);
    }
    for (deg, mu) in [(20.0, 0.3), (30.0, 0.5)] {
        out.push(coulomb_slide(p, preset, deg, mu)?);
    }
    for (deg, mu) in [(0.0, 0.8), (20.0, 0.8)] {
        out.extend(rest_checks(p, preset, deg, mu)?);
    }
    out.push(free_oscillation(p, preset)?);
    Ok(out)
}
