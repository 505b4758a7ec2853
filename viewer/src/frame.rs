//! One robot frame ([`plant_proc::robot::frames`]) as rerun entities, the same for a recording
//! from a finished run and for the live view:
//!
//! | entity | what |
//! |---|---|
//! | `world/body` | the body's pose (`Transform3D`; its box is static) |
//! | `world/legs` | each leg as a capsule from its hip pivot to its foot |
//! | `world/feet` | the feet, green while touching the ground, grey in the air |
//! | `world/contacts` | each touching foot's normal force as an arrow from its contact point ([`FORCE_MM_PER_MN`]) |
//! | `joints/leg<i>/<lift\|swing>/angle`, `…/input` | joint angle (rad) and the input applied (0..1) |
//!
//! Timelines: `sim_time` (simulation time) and `frame` (the frame's index in `frames.csv`).

use plant_proc::robot::frames::{FrameLayout, leg};
use rerun::{Arrows3D, Capsules3D, Points3D, RecordingStream, Scalars, Transform3D};

use crate::scene::MM;

/// Arrow length per contact force: mm per mN (a 46 mg hexapod stands on ~0.45 mN).
pub const FORCE_MM_PER_MN: f64 = 2.0;

/// The names of a leg's joint slots, in slot order.
pub const JOINT_NAMES: [&str; 2] = ["lift", "swing"];

/// The timeline of frames (and of every sampled series of a recording).
pub const SIM_TIME: &str = "sim_time";
/// The frame counter timeline.
pub const FRAME: &str = "frame";

/// Sets the simulation time of what is logged next: `secs` to the ns (rounded, as the
/// plant's integer-ns clock wrote it); negative or NaN times become 0.
pub fn set_sim_time(rec: &RecordingStream, secs: f64) {
    let ns = if secs.is_finite() && secs > 0.0 {
        (secs * 1e9).round() as u64
    } else {
        0
    };
    rec.set_time(SIM_TIME, std::time::Duration::from_nanos(ns));
}

fn mm3(row: &[f64], at: usize) -> [f32; 3] {
    [
        (row[at] * MM) as f32,
        (row[at + 1] * MM) as f32,
        (row[at + 2] * MM) as f32,
    ]
}

fn quat(row: &[f64], at: usize) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw([
        row[at] as f32,
        row[at + 1] as f32,
        row[at + 2] as f32,
        row[at + 3] as f32,
    ])
}

/// Logs frame `index` (`row`, of `layout`) at its simulation time.
pub fn log_frame(
    rec: &RecordingStream,
    layout: FrameLayout,
    index: i64,
    row: &[f64],
    radii_mm: [f32; 2],
) -> rerun::RecordingStreamResult<()> {
    set_sim_time(rec, row[0]);
    rec.set_time_sequence(FRAME, index);
    rec.log(
        "world/body",
        &Transform3D::from_translation_rotation(mm3(row, 1), quat(row, 4)),
    )?;
    let legs = 0..layout.legs;
    let hips: Vec<[f32; 3]> = legs
        .clone()
        .map(|l| mm3(row, layout.leg(l, leg::HIP)))
        .collect();
    let feet: Vec<[f32; 3]> = legs
        .clone()
        .map(|l| mm3(row, layout.leg(l, leg::FOOT)))
        .collect();
    let [leg_r, foot_r] = radii_mm;
    rec.log(
        "world/legs",
        &Capsules3D::from_endpoints_and_radii(hips, feet.clone(), vec![leg_r; layout.legs])
            .with_colors(vec![rerun::Color::from_rgb(200, 170, 60); layout.legs]),
    )?;
    let touching = |l: usize| row[layout.leg(l, leg::CONTACT)] > 0.5;
    let colors: Vec<rerun::Color> = legs
        .clone()
        .map(|l| {
            if touching(l) {
                rerun::Color::from_rgb(40, 200, 90)
            } else {
                rerun::Color::from_rgb(150, 150, 150)
            }
        })
        .collect();
    rec.log(
        "world/feet",
        &Points3D::new(feet)
            .with_radii(vec![foot_r; layout.legs])
            .with_colors(colors),
    )?;
    let (mut origins, mut vectors) = (Vec::new(), Vec::new());
    for l in legs.clone().filter(|&l| touching(l)) {
        let p = mm3(row, layout.leg(l, leg::CONTACT_POINT));
        let f_mn = row[layout.leg(l, leg::NORMAL_FORCE)] * 1e3;
        let foot = mm3(row, layout.leg(l, leg::FOOT));
        // Along the normal: from the contact point through the foot's centre.
        let d = [foot[0] - p[0], foot[1] - p[1], foot[2] - p[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
        let s = (f_mn * FORCE_MM_PER_MN) as f32 / n;
        origins.push(p);
        vectors.push([d[0] * s, d[1] * s, d[2] * s]);
    }
    rec.log(
        "world/contacts",
        &Arrows3D::from_vectors(vectors).with_origins(origins),
    )?;
    for l in legs {
        for (s, name) in JOINT_NAMES.iter().enumerate() {
            let angle = row[layout.leg(l, leg::ANGLES + s)];
            let input = row[layout.leg(l, leg::INPUTS + s)];
            rec.log(
                format!("joints/leg{l}/{name}/angle"),
                &Scalars::single(angle),
            )?;
            rec.log(
                format!("joints/leg{l}/{name}/input"),
                &Scalars::single(input),
            )?;
        }
    }
    Ok(())
}
