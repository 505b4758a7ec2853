//! `piezogait analyze …`: the offline analyses of the `analysis` crate from the command line.
//! Each subcommand checks its flags, runs one analysis, prints the model's figures next to the
//! dissertation's, and writes `<sub>.json` and its plots (PNG and SVG) into a staging directory
//! that becomes `--out` only when everything was written.

mod args;
mod bounds;
pub mod compare;
pub mod energy;
mod ha_region;
mod rate;
mod saa_minima;
pub mod sweep;
#[cfg(test)]
mod tests;

use anyhow::Result;
use clap::Subcommand;

pub use args::say;
pub use ha_region::{
    HaRegionArgs, analyze as analyze_ha_region, config as ha_config, fig_3_6_grid, write_map,
};

#[derive(Debug, Subcommand)]
pub enum AnalyzeCmd {
    /// Δ(t) of (3.25b) for one schedule, and Δ_DT/Δ_IC of (3.26)/(3.27) for a change of it.
    #[command(long_about = bounds::LONG_ABOUT, after_help = bounds::AFTER_HELP)]
    Bounds(bounds::BoundsArgs),
    /// HA convergence region (3.21)/(3.28), reference range (3.30), gain bounds (3.34) and the
    /// closed set (3.29), next to the dissertation's §3.3.3 figures.
    #[command(long_about = ha_region::LONG_ABOUT, after_help = ha_region::AFTER_HELP)]
    HaRegion(HaRegionArgs),
    /// SAA local-minimum-free output range and initial switching-time box, (3.50)-(3.57) and
    /// Appendix C, next to the dissertation's §3.4.2.2 figures.
    #[command(long_about = saa_minima::LONG_ABOUT, after_help = saa_minima::AFTER_HELP)]
    SaaMinima(saa_minima::SaaMinimaArgs),
    /// Chapter 4's convergence-rate estimate ((4.8)–(4.20) HA, (4.22)–(4.27) SAA) against the
    /// error measured in co-simulations, per iteration (Figs 4.1, 4.8).
    Rate(rate::RateArgs),
    /// Energy planning (Figs 4.4–4.7, 4.11–4.15): co-simulations over HA sample rates or SAA
    /// switch counts; energy to converge, energy after sensing stops, the measured optimum.
    Energy(energy::EnergyArgs),
}

/// One co-simulation of `s` into `dir` (threads, or processes over iceoryx2), for the
/// analyses that measure what the controllers do.
fn cosimulate(
    s: &crate::run::scenario::Scenario,
    dir: &std::path::Path,
    in_process: bool,
) -> Result<crate::run::launch::RunResult> {
    let opts = crate::run::launch::RunOptions {
        in_process,
        ..crate::run::launch::RunOptions::into_dir(dir.to_path_buf())
    };
    crate::run::launch::run(s, &opts)
}

pub fn run(cmd: &AnalyzeCmd) -> Result<()> {
    match cmd {
        AnalyzeCmd::Bounds(a) => bounds::run(a),
        AnalyzeCmd::HaRegion(a) => ha_region::run(a),
        AnalyzeCmd::SaaMinima(a) => saa_minima::run(a),
        AnalyzeCmd::Rate(a) => rate::run(a),
        AnalyzeCmd::Energy(a) => energy::run(a),
    }
}
