//! `piezogait bench laws`: the physics law suite ([`plant_proc::robot::laws`]) at a robot's
//! settings, each law's measured error beside its tolerance. Checks, not timings: the same
//! numbers on every machine with the same libm.

use anyhow::{Result, anyhow};
use clap::Args;

use models::joint::preset;
use plant_proc::robot::RobotParams;
use plant_proc::robot::laws;

#[derive(Debug, Args)]
pub struct LawsArgs {
    /// Physics step (ns).
    #[arg(long, default_value_t = RobotParams::default().dt_ns)]
    pub dt_ns: u64,
    /// Solver substeps per step.
    #[arg(long, default_value_t = RobotParams::default().solver_substeps)]
    pub substeps: usize,
    /// rapier's default speed cap and prediction distance (the settings before issue 24),
    /// to see what they broke.
    #[arg(long)]
    pub speed_cap: bool,
}

pub fn command(a: &LawsArgs) -> Result<()> {
    let p = RobotParams {
        dt_ns: a.dt_ns,
        solver_substeps: a.substeps,
        speed_cap: a.speed_cap,
        ..RobotParams::default()
    };
    p.validate().map_err(|e| anyhow!("{e}"))?;
    let preset = preset("mems-leg").ok_or_else(|| anyhow!("the mems-leg preset is missing"))?;
    let checks = laws::suite(&p, &preset).map_err(|e| anyhow!("{e}"))?;
    println!(
        "physics laws, default hexapod, dt {} µs / {} substeps{}",
        a.dt_ns as f64 * 1e-3,
        a.substeps,
        if a.speed_cap {
            ", rapier's speed cap"
        } else {
            ""
        }
    );
    println!("{:<82} {:>10} {:>10}  unit", "law", "error", "tolerance");
    for c in &checks {
        println!(
            "{:<82} {:>10.3e} {:>10.1e}  {:<8} {}",
            c.law,
            c.error,
            c.tolerance,
            c.unit,
            if c.holds() { "holds" } else { "EXCEEDS" }
        );
    }
    let held = checks.iter().filter(|c| c.holds()).count();
    println!("{held} of {} laws hold", checks.len());
    Ok(())
}
