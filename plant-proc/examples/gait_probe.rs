//! Open-loop gait probe: drives a 6-leg `RobotBody` (mems-leg joints) through `PlantBody::advance`
//! in 1 ms windows with one on-off program per joint per step (tripod, group B half a period
//! later), for a small grid of schedules and step periods, and prints a table of forward speed,
//! heading and lateral drift, height and joint excursions.
//!
//! Run: `cargo run --release -p plant-proc --example gait_probe [-- FILTER...]` (a case runs if
//! its name contains any FILTER; no filter = whole grid). `GAIT_SECONDS` sets the gait duration
//! (default 2 s, after 0.2 s standing); `GAIT_FRICTION` overrides the friction
//! coefficient (default 0.8). Runs two cases at a time.
//!
//! Schedules are built from three move primitives on a joint, each a list of switching instants
//! relative to the step start:
//! - plain:  one toggle at t;
//! - shaped: t, t + s, t + 2s with s = T_d / 6 (T_d the damped period of the joint model, 3.59 ms):
//!   on/off/on (or off/on/off) lands the free joint at the new rest with no residual ringing
//!   at t + 2s ≈ 1.2 ms;
//! - ramp:   from on to off by PWM (period p) whose duty falls linearly over D = k·T_d, a slow
//!   stance stroke (a linear ramp lasting a whole number of periods leaves no residual).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use ipc_types::JointProgram;
use models::joint::preset;
use plant_proc::bank::PlantBody;
use plant_proc::drive::JointDrive;
use plant_proc::robot::{GaitKind, LIFT, RobotBody, RobotParams, SWING, phase_offsets};

const WINDOW_NS: u64 = 1_000_000;
const SETTLE_NS: u64 = 200_000_000;

#[derive(Clone, Copy, Debug)]
enum Move {
    Plain,
    Shaped,
    /// PWM ramp down over `cycles` damped periods, PWM period `pwm_s`.
    Ramp {
        cycles: u32,
        pwm_s: f64,
    },
}

#[derive(Clone, Debug)]
struct Schedule {
    name: String,
    period_s: f64,
    /// Lift: on at 0 (move `lift_up`), off at `lift_off_s` (move `lift_down`).
    lift_up: Move,
    lift_off_s: f64,
    lift_down: Move,
    /// Swing: on at `swing_on_s` (move `swing_fwd`), off at `swing_off_s` (move `swing_back`).
    swing_on_s: f64,
    swing_fwd: Move,
    swing_off_s: f64,
    swing_back: Move,
}

/// Damped period of the mems-leg joint model (s).
fn damped_period() -> f64 {
    let m = preset("mems-leg").unwrap().model;
    let (a1, a2) = (-m.a[(1, 0)], -m.a[(1, 1)]);
    2.0 * std::f64::consts::PI / (a1 - a2 * a2 / 4.0).sqrt()
}

/// Appends the toggles of a move starting at `t` (rising if `rise`, else falling).
fn push_move(out: &mut Vec<f64>, t: f64, mv: Move, rise: bool) {
    let s = damped_period() / 6.0;
    match mv {
        Move::Plain => out.push(t),
        Move::Shaped => out.extend_from_slice(&[t, t + s, t + 2.0 * s]),
        Move::Ramp { cycles, pwm_s } => {
            assert!(!rise, "ramps are only used for falling moves");
            let d = cycles as f64 * damped_period();
            let n = (d / pwm_s).round().max(1.0) as usize;
            let p = d / n as f64;
            for k in 0..n {
                let on = (1.0 - (k as f64 + 0.5) / n as f64) * p;
                out.push(t + k as f64 * p + on); // off
                if k + 1 < n {
                    out.push(t + (k + 1) as f64 * p); // on
                }
            }
        }
    }
}

impl Schedule {
    fn lift_toggles(&self) -> Vec<f64> {
        let mut v = Vec::new();
        push_move(&mut v, 0.0, self.lift_up, true);
        push_move(&mut v, self.lift_off_s, self.lift_down, false);
        v
    }
    fn swing_toggles(&self) -> Vec<f64> {
        let mut v = Vec::new();
        push_move(&mut v, self.swing_on_s, self.swing_fwd, true);
        push_move(&mut v, self.swing_off_s, self.swing_back, false);
        v
    }
    fn check(&self) {
        for v in [self.lift_toggles(), self.swing_toggles()] {
            assert!(v.windows(2).all(|w| w[0] <= w[1]), "{}: {v:?}", self.name);
            assert!(
                *v.last().unwrap() < self.period_s,
                "{}: toggles past the period",
                self.name
            );
            assert!(
                v.len() <= ipc_types::MAX_TOGGLES,
                "{}: {} toggles",
                self.name,
                v.len()
            );
        }
    }
    fn describe(&self) -> String {
        let ms = |v: Vec<f64>| {
            v.iter()
                .map(|t| format!("{:.3}", t * 1e3))
                .collect::<Vec<_>>()
                .join(",")
        };
        let short = |v: Vec<f64>| {
            if v.len() > 8 {
                format!(
                    "{}..({} toggles)..{}",
                    ms(v[..4].to_vec()),
                    v.len(),
                    ms(v[v.len() - 1..].to_vec())
                )
            } else {
                ms(v)
            }
        };
        format!(
            "lift [{}] swing [{}] ms",
            short(self.lift_toggles()),
            short(self.swing_toggles())
        )
    }
}

#[derive(Debug, Default, Clone)]
struct Outcome {
    speed_mm_s: f64,
    speed_first_half: f64,
    speed_second_half: f64,
    /// Std of per-period speed over mean.
    cv: f64,
    heading_deg: f64,
    max_abs_heading_deg: f64,
    lateral_mm: f64,
    height_mean_mm: f64,
    height_min_mm: f64,
    height_max_mm: f64,
    /// Max |pitch| / |roll| (deg).
    tilt_deg: f64,
    lift_max_rad: f64,
    lift_min_rad: f64,
    swing_max_rad: f64,
    swing_min_rad: f64,
    /// Ideal no-slip speed from the measured swing excursion (mm/s).
    ideal_mm_s: f64,
    wall_s: f64,
    us_per_step: f64,
}

fn yaw(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    let fx = 1.0 - 2.0 * (y * y + z * z);
    let fz = 2.0 * (x * z - w * y);
    (-fz).atan2(fx)
}

/// Pitch (about z) and roll (about x) magnitudes, deg, from the body's axes.
fn tilt(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    let up_x = 2.0 * (x * y - w * z); // body y axis, world x component
    let up_z = 2.0 * (y * z + w * x);
    up_x.abs().max(up_z.abs()).asin().to_degrees()
}

/// What one walk recorded: the pose at each period boundary of the gait, the body height
/// after every window, the extremes of heading, tilt and joint angles, and the cost.
struct Trace {
    p0: plant_proc::robot::BodyPose,
    /// Ends with the pose at the end of the walk.
    per_period: Vec<(u64, plant_proc::robot::BodyPose)>,
    heights: Vec<f64>,
    max_abs_heading: f64,
    max_tilt: f64,
    /// Lift max, lift min, swing max, swing min (rad), from the second period on.
    extremes: (f64, f64, f64, f64),
    wall_s: f64,
    steps: u64,
}

/// Settles the robot, then walks `s` for `gait_ns`.
fn walk(s: &Schedule, gait_ns: u64) -> Trace {
    s.check();
    let params = RobotParams::default();
    let mut body = RobotBody::new(&params, &preset("mems-leg").unwrap(), 7).unwrap();
    if let Some(mu) = std::env::var("GAIT_FRICTION")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        body.set_friction(mu);
    }
    let legs = body.legs();
    let mut drives: Vec<JointDrive> = (0..legs * 2)
        .map(|i| JointDrive::new(body.u_max_v(i / 2, i % 2)))
        .collect();
    let horizon = vec![u64::MAX; legs];
    let offsets = phase_offsets(GaitKind::Tripod, legs);
    let period_ns = (s.period_s * 1e9).round() as u64;
    let lift = JointProgram::on_off(false, &s.lift_toggles()).unwrap();
    let swing = JointProgram::on_off(false, &s.swing_toggles()).unwrap();
    let offset_ns: Vec<u64> = offsets
        .iter()
        .map(|o| (o * period_ns as f64).round() as u64)
        .collect();
    for o in &offset_ns {
        assert_eq!(
            o % WINDOW_NS,
            0,
            "step starts must fall on window boundaries"
        );
    }
    assert_eq!(period_ns % WINDOW_NS, 0);

    let end_ns = SETTLE_NS + gait_ns;
    let mut t = 0;
    let start = Instant::now();
    let steps0 = body.steps();
    // Samples during the gait: (t, pose) at each period boundary.
    let mut per_period = Vec::new();
    let mut heights = Vec::new();
    let mut max_abs_heading = 0.0_f64;
    let mut max_tilt = 0.0_f64;
    let (mut lmax, mut lmin, mut smax, mut smin) = (f64::MIN, f64::MAX, f64::MIN, f64::MAX);
    let mut p0 = None;
    while t < end_ns {
        if t >= SETTLE_NS {
            let g = t - SETTLE_NS;
            for leg in 0..legs {
                if g >= offset_ns[leg] && (g - offset_ns[leg]).is_multiple_of(period_ns) {
                    drives[leg * 2 + LIFT].apply(t, &lift).unwrap();
                    drives[leg * 2 + SWING].apply(t, &swing).unwrap();
                }
            }
            if g.is_multiple_of(period_ns) {
                per_period.push((t, body.body_pose()));
            }
        }
        if t == SETTLE_NS {
            p0 = Some(body.body_pose());
        }
        let to = t + WINDOW_NS;
        body.advance(t, to, &mut drives, &horizon, &mut |_, _| {});
        t = to;
        if t > SETTLE_NS {
            let p = body.body_pose();
            heights.push(p.position[1]);
            let y0 = yaw(p0.unwrap().quaternion);
            max_abs_heading = max_abs_heading.max((yaw(p.quaternion) - y0).abs());
            max_tilt = max_tilt.max(tilt(p.quaternion));
            // Skip the first period (group B has not started yet).
            if t > SETTLE_NS + period_ns {
                for leg in 0..legs {
                    lmax = lmax.max(body.output(leg, LIFT));
                    lmin = lmin.min(body.output(leg, LIFT));
                    smax = smax.max(body.output(leg, SWING));
                    smin = smin.min(body.output(leg, SWING));
                }
            }
        }
    }
    per_period.push((t, body.body_pose()));
    Trace {
        p0: p0.unwrap(),
        per_period,
        heights,
        max_abs_heading,
        max_tilt,
        extremes: (lmax, lmin, smax, smin),
        wall_s: start.elapsed().as_secs_f64(),
        steps: body.steps() - steps0,
    }
}

fn run(s: &Schedule, gait_ns: u64) -> Outcome {
    let params = RobotParams::default();
    let tr = walk(s, gait_ns);
    let (per_period, heights, p0) = (&tr.per_period, &tr.heights, tr.p0);
    let (lmax, lmin, smax, smin) = tr.extremes;
    let y0 = yaw(p0.quaternion);
    let (fx, fz) = (y0.cos(), -y0.sin()); // initial forward axis in world x/z
    let along = |p: &plant_proc::robot::BodyPose| {
        let dx = p.position[0] - p0.position[0];
        let dz = p.position[2] - p0.position[2];
        (dx * fx + dz * fz, -dx * fz + dz * fx)
    };
    let pend = per_period.last().expect("the end pose").1;
    let (fwd, lat) = along(&pend);
    let gait_s = gait_ns as f64 * 1e-9;
    // Per-period speeds (skip the first period: only group A steps).
    let sp: Vec<f64> = per_period
        .windows(2)
        .skip(1)
        .map(|w| (along(&w[1].1).0 - along(&w[0].1).0) / ((w[1].0 - w[0].0) as f64 * 1e-9))
        .collect();
    let mean = sp.iter().sum::<f64>() / sp.len().max(1) as f64;
    let var = sp.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / sp.len().max(1) as f64;
    let half = per_period.len() / 2;
    let seg = |a: usize, b: usize| {
        let (ta, pa) = &per_period[a];
        let (tb, pb) = &per_period[b];
        (along(pb).0 - along(pa).0) / ((tb - ta) as f64 * 1e-9) * 1e3
    };
    let hmean = heights.iter().sum::<f64>() / heights.len() as f64;
    // Reach of the foot from the swing axis (horizontal): leg length · cos(leg down angle).
    let reach = params.leg_length_m * params.leg_down_deg.to_radians().cos();
    let stride = reach * (smax.sin() - smin.max(-smax).sin()).abs();
    Outcome {
        speed_mm_s: fwd / gait_s * 1e3,
        speed_first_half: seg(1, half),
        speed_second_half: seg(half, per_period.len() - 1),
        cv: if mean.abs() > 0.0 {
            var.sqrt() / mean.abs()
        } else {
            f64::NAN
        },
        heading_deg: (yaw(pend.quaternion) - y0).to_degrees(),
        max_abs_heading_deg: tr.max_abs_heading.to_degrees(),
        lateral_mm: lat * 1e3,
        height_mean_mm: hmean * 1e3,
        height_min_mm: heights.iter().cloned().fold(f64::MAX, f64::min) * 1e3,
        height_max_mm: heights.iter().cloned().fold(f64::MIN, f64::max) * 1e3,
        tilt_deg: tr.max_tilt,
        lift_max_rad: lmax,
        lift_min_rad: lmin,
        swing_max_rad: smax,
        swing_min_rad: smin,
        ideal_mm_s: 2.0 * stride / s.period_s * 1e3,
        wall_s: tr.wall_s,
        us_per_step: tr.wall_s * 1e6 / tr.steps as f64,
    }
}

fn grid() -> Vec<Schedule> {
    let td = damped_period();
    let m = td / 3.0 + 0.3e-3; // a shaped move plus margin
    let mut v = Vec::new();
    for period in [0.2, 0.05, 0.02, 0.01] {
        let half = period / 2.0;
        let tag = format!("T{:.0}ms", period * 1e3);
        // Stance window for the push while the other tripod is in the air:
        // [half + m, period - m - (down move)], leaving double support at both ends.
        let base = |name: &str, mv: Move| Schedule {
            name: format!("{tag}-{name}"),
            period_s: period,
            lift_up: mv,
            lift_off_s: half - m,
            lift_down: mv,
            swing_on_s: m,
            swing_fwd: mv,
            swing_off_s: half + m,
            swing_back: mv,
        };
        // 1. Shaped moves; push in stance while the other tripod is airborne.
        v.push(base("shaped", Move::Shaped));
        // 2. Same instants, plain on/off.
        v.push(base("plain", Move::Plain));
        // 3. Shaped, but push right after landing while all six feet are down.
        v.push(Schedule {
            swing_off_s: half - m,
            lift_off_s: half - 2.0 * m,
            ..base("shaped-push6", Move::Shaped)
        });
        // 4. Shaped, but swing forward starts with the lift (foot still on the ground).
        v.push(Schedule {
            swing_on_s: 0.0,
            ..base("shaped-swing-early", Move::Shaped)
        });
        // 5. Slow stance stroke: PWM ramp over k damped periods (no slip if slow enough).
        let window = half - 2.0 * m - m; // from half + m to period - 2m
        let cycles = ((window / td).floor() as u32).clamp(1, 7);
        if window >= td {
            let d = cycles as f64 * td;
            let pwm = (2.0 * d / 120.0).max(0.25e-3);
            v.push(Schedule {
                name: format!("{tag}-ramp{cycles}"),
                swing_back: Move::Ramp { cycles, pwm_s: pwm },
                ..base("", Move::Shaped)
            });
            // 6. Same, also the touchdown as a ramp (gentle load transfer).
            let lift_cycles = 1;
            let ld = lift_cycles as f64 * td;
            if half - m - ld > m + m {
                v.push(Schedule {
                    name: format!("{tag}-ramp{cycles}-softland"),
                    lift_off_s: half - m - ld,
                    lift_down: Move::Ramp {
                        cycles: lift_cycles,
                        pwm_s: 0.25e-3,
                    },
                    swing_back: Move::Ramp { cycles, pwm_s: pwm },
                    ..base("", Move::Shaped)
                });
            }
        }
    }
    // Timing variants around the fastest schedules (shaped moves throughout).
    for period in [0.03, 0.02, 0.01] {
        let half = period / 2.0;
        for (dl, db) in [(0.0, 0.0), (1e-3, 0.0), (0.0, 1.5e-3), (1e-3, 1.5e-3)] {
            if period != 0.03 && dl == 0.0 && db == 0.0 {
                continue; // already in the grid
            }
            v.push(Schedule {
                name: format!(
                    "T{:.0}ms-tune-l{:.1}-b{:.1}",
                    period * 1e3,
                    dl * 1e3,
                    db * 1e3
                ),
                period_s: period,
                lift_up: Move::Shaped,
                lift_off_s: half - m - dl,
                lift_down: Move::Shaped,
                swing_on_s: m,
                swing_fwd: Move::Shaped,
                swing_off_s: half + m + db,
                swing_back: Move::Shaped,
            });
        }
    }
    v
}

fn main() {
    let filters: Vec<String> = std::env::args().skip(1).collect();
    let gait_s: f64 = std::env::var("GAIT_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2.0);
    let gait_ns = (gait_s * 1e3).round() as u64 * 1_000_000;
    let cases: Vec<Schedule> = grid()
        .into_iter()
        .filter(|s| filters.is_empty() || filters.iter().any(|f| s.name.contains(f.as_str())))
        .collect();
    println!(
        "damped period {:.4} ms, shaping step s = {:.4} ms; gait {gait_s} s after 0.2 s standing, 1 ms windows, dt 20 µs",
        damped_period() * 1e3,
        damped_period() / 6.0 * 1e3
    );
    for s in &cases {
        println!("{:<28} {}", s.name, s.describe());
    }
    let next = AtomicUsize::new(0);
    let results = Mutex::new(vec![None; cases.len()]);
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= cases.len() {
                        break;
                    }
                    let o = run(&cases[i], gait_ns);
                    eprintln!("done {} ({:.1} s wall)", cases[i].name, o.wall_s);
                    results.lock().unwrap()[i] = Some(o);
                }
            });
        }
    });
    let results = results.into_inner().unwrap();
    println!();
    println!(
        "| case | v mm/s | v 1st/2nd half | CV/period | ideal no-slip mm/s | heading end / max deg | lateral mm | height mean [min, max] mm | tilt deg | lift [min, max] rad | swing [min, max] rad | µs/step |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (s, o) in cases.iter().zip(&results) {
        let o = o.as_ref().unwrap();
        println!(
            "| {} | {:.2} | {:.2} / {:.2} | {:.2} | {:.1} | {:+.2} / {:.2} | {:+.3} | {:.3} [{:.3}, {:.3}] | {:.2} | [{:+.3}, {:+.3}] | [{:+.3}, {:+.3}] | {:.0} |",
            s.name,
            o.speed_mm_s,
            o.speed_first_half,
            o.speed_second_half,
            o.cv,
            o.ideal_mm_s,
            o.heading_deg,
            o.max_abs_heading_deg,
            o.lateral_mm,
            o.height_mean_mm,
            o.height_min_mm,
            o.height_max_mm,
            o.tilt_deg,
            o.lift_min_rad,
            o.lift_max_rad,
            o.swing_min_rad,
            o.swing_max_rad,
            o.us_per_step,
        );
    }
}
