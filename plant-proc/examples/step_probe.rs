//! Explores physics-step settings: joint fidelity (both couplings) per step size and
//! substeps, the settings `plant.robot.{dt_ns, solver_substeps, pgs_iterations}` were chosen
//! from. `cargo run --release -p plant-proc --example step_probe -- [dt_us,..] [substeps,..]`

use models::joint::preset;
use plant_proc::robot::fidelity::{FidelityCase, measure};
use plant_proc::robot::{CouplingKind, RobotParams};

fn list(arg: Option<String>, default: &str) -> Vec<u64> {
    arg.unwrap_or_else(|| default.into())
        .split(',')
        .map(|s| s.parse().expect("a list of integers"))
        .collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dts = list(args.next(), "20,50,100,200");
    let subs = list(args.next(), "1,2,4");
    let pgs = list(args.next(), "1");
    let p = preset("mems-leg").expect("built-in");
    println!(
        "| dt µs | substeps | pgs | coupling | lift | swing (lift held) | swing (lift free) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for &dt in &dts {
        for &m in &subs {
            for &g in &pgs {
                for coupling in [CouplingKind::Exact, CouplingKind::Averaged] {
                    let params = RobotParams {
                        dt_ns: dt * 1000,
                        solver_substeps: m as usize,
                        pgs_iterations: g as usize,
                        coupling,
                        ..RobotParams::default()
                    };
                    let e = |c| measure(&params, &p, c).expect("valid").max_error_rad;
                    println!(
                        "| {dt} | {m} | {g} | {coupling:?} | {:.2e} | {:.2e} | {:.2e} |",
                        e(FidelityCase::Lift),
                        e(FidelityCase::SwingLiftHeld),
                        e(FidelityCase::SwingLiftFree)
                    );
                }
            }
        }
    }
}
