//! Explores physics-step settings for contacts and cost: standing 1 s with joints off (body
//! height drift over [0.2, 1] s), a tripod stepping 0.5 s (forward speed) and the wall time
//! per simulated second of both. `cargo run --release -p plant-proc --example settings_probe
//! -- DT_US,.. SUBSTEPS,.. [PGS,..] [exact|averaged]`

use std::time::Instant;

use ipc_types::JointProgram;
use models::joint::preset;
use plant_proc::bank::PlantBody;
use plant_proc::drive::JointDrive;
use plant_proc::robot::{CouplingKind, GaitKind, RobotBody, RobotParams, SWING, phase_offsets};

fn list(arg: Option<String>, default: &str) -> Vec<u64> {
    arg.unwrap_or_else(|| default.into())
        .split(',')
        .map(|s| s.parse().expect("a list of integers"))
        .collect()
}

/// Body height drift over [0.2, 1] s standing (µm) and the wall time (s).
fn stand(params: &RobotParams) -> (f64, f64) {
    let mut body = RobotBody::new(params, &preset("mems-leg").unwrap(), 7).unwrap();
    let mut d: Vec<JointDrive> = (0..12).map(|_| JointDrive::new(1.0)).collect();
    let horizon = vec![u64::MAX; 6];
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    let t0 = Instant::now();
    for k in 1..=1000u64 {
        body.advance(
            (k - 1) * 1_000_000,
            k * 1_000_000,
            &mut d,
            &horizon,
            &mut |_, _| {},
        );
        if k > 200 {
            let y = body.body_pose().position[1];
            (lo, hi) = (lo.min(y), hi.max(y));
        }
    }
    ((hi - lo) * 1e6, t0.elapsed().as_secs_f64())
}

/// Forward speed (mm/s) of a shaped tripod over [0.1, 0.5] s and the wall time (s).
fn walk(params: &RobotParams) -> (f64, f64) {
    let mut body = RobotBody::new(params, &preset("mems-leg").unwrap(), 7).unwrap();
    let mut d: Vec<JointDrive> = (0..12).map(|_| JointDrive::new(1.0)).collect();
    let offsets = phase_offsets(GaitKind::Tripod, 6);
    let period = 20e-3;
    let horizon = vec![u64::MAX; 6];
    let mut x0 = 0.0;
    let t0 = Instant::now();
    for k in 0..25u64 {
        let (t, to) = (k * 20_000_000, (k + 1) * 20_000_000);
        for (i, drive) in d.iter_mut().enumerate() {
            let phase = offsets[i / 2] * period + if i % 2 == SWING { 1.5e-3 } else { 0.0 };
            let s = 0.6e-3;
            let p = JointProgram::on_off(
                false,
                &[
                    phase,
                    phase + s,
                    phase + 2.0 * s,
                    phase + 8.5e-3,
                    phase + 9.1e-3,
                    phase + 9.7e-3,
                ],
            );
            drive.apply(t, &p.unwrap()).unwrap();
        }
        body.advance(t, to, &mut d, &horizon, &mut |_, _| {});
        if k == 4 {
            x0 = body.body_pose().position[0];
        }
    }
    let x1 = body.body_pose().position[0];
    ((x1 - x0) * 1e3 / 0.4, t0.elapsed().as_secs_f64())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dts = list(args.next(), "20,50,100");
    let subs = list(args.next(), "1,2,4");
    let pgs = list(args.next(), "1");
    let coupling = match args.next().as_deref() {
        Some("averaged") => CouplingKind::Averaged,
        _ => CouplingKind::Exact,
    };
    println!(
        "| dt µs | substeps | pgs | stand drift µm | walk mm/s | µs per step | wall s per sim s |"
    );
    println!("|---|---|---|---|---|---|---|");
    for &dt in &dts {
        for &m in &subs {
            for &g in &pgs {
                let params = RobotParams {
                    dt_ns: dt * 1000,
                    solver_substeps: m as usize,
                    pgs_iterations: g as usize,
                    coupling,
                    ..RobotParams::default()
                };
                let (drift, w1) = stand(&params);
                let (speed, w2) = walk(&params);
                let steps = 1.5e6 / dt as f64;
                println!(
                    "| {dt} | {m} | {g} | {drift:.3} | {speed:.2} | {:.1} | {:.2} |",
                    (w1 + w2) * 1e6 / steps,
                    (w1 + w2) / 1.5
                );
            }
        }
    }
}
