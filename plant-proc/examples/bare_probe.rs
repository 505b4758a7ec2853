//! Cost of stepping the robot with rapier alone, standing (all inputs off).
use plant_proc::joint::preset;
use plant_proc::robot::{RobotBody, RobotParams};
use std::time::Instant;
fn main() {
    let p = RobotParams::default();
    let mut b = RobotBody::new(&p, &preset("mems-leg").unwrap(), 7).unwrap();
    for chunk in 0..5 {
        let t = Instant::now();
        b.step_bare(2000, &mut |_, _, _| 0.0);
        println!(
            "chunk {chunk}: {:.1} µs/step, y {:.3} mm",
            t.elapsed().as_secs_f64() * 1e6 / 2000.0,
            b.body_pose().position[1] * 1e3
        );
    }
}
