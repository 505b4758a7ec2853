//! What is computed from the models and from runs: the `piezogait analyze …` subcommands
//! (the offline analyses of the `analysis` crate, Chapter 4's rate and energy planning),
//! Monte Carlo sweeps and the Table 5.1/5.2 comparison.
//!
//! Each analysis module has the same shape: its flags (`…Args`, the subcommand's clap
//! struct, usable from Rust), `analyze(&Args) -> Result<Report>` returning what was computed,
//! and `command(&Args)`, the subcommand: it checks the flags, prints the model's figures
//! next to the dissertation's and writes `<sub>.json` and its plots (PNG and SVG) through a
//! [`Staging`](crate::staging::Staging) that becomes `--out` only when everything was written.
//!
//! * [`bounds`], [`ha_region`], [`saa_minima`]: the offline analyses (Chapter 3).
//! * [`rate`], [`energy`]: Chapter 4's estimates against co-simulations.
//! * [`latency`]: controller latency tolerance and budget verdict (issue 15).
//! * [`sweep`], [`compare`]: batches of co-simulations (`piezogait sweep`, `compare`).
//! * [`args`], [`comparison`], [`report`]: the flags they share, the model-vs-dissertation
//!   table, and how the offline analyses print and write their reports.

pub mod args;
pub mod bounds;
pub mod compare;
pub mod comparison;
pub mod energy;
pub mod ha_region;
pub mod latency;
pub mod rate;
pub mod report;
pub mod saa_minima;
pub mod sweep;
#[cfg(test)]
mod tests;

use anyhow::Result;
use clap::Subcommand;

/// The `analyze` subcommands.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCmd {
    /// Δ(t) of (3.25b) for one schedule, and Δ_DT/Δ_IC of (3.26)/(3.27) for a change of it.
    #[command(long_about = bounds::LONG_ABOUT, after_help = bounds::AFTER_HELP)]
    Bounds(bounds::BoundsArgs),
    /// HA convergence region (3.21)/(3.28), reference range (3.30), gain bounds (3.34) and the
    /// closed set (3.29), next to the dissertation's §3.3.3 figures.
    #[command(long_about = ha_region::LONG_ABOUT, after_help = ha_region::AFTER_HELP)]
    HaRegion(ha_region::HaRegionArgs),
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
    /// Controller latency: co-simulations over controller.latency_s; iterations (or RMS error)
    /// and energy to converge, the tolerated latency, and whether the implementation's compute
    /// and round-trip tail fit it.
    Latency(latency::LatencyArgs),
}

/// What `analyze --help` says after the subcommands.
pub const AFTER_HELP: &str = "Each subcommand prints its figures next to the dissertation's \
and writes <sub>.json and PNG/SVG plots into --out; `piezogait analyze <sub> --help` explains \
the equations and outputs.\n\n\
Examples:\n  piezogait analyze bounds --preset mems-leg\n  \
piezogait analyze rate --controller ha\n  piezogait analyze energy --controller saa";

/// `piezogait analyze SUB`.
pub fn command(cmd: &AnalyzeCmd) -> Result<()> {
    match cmd {
        AnalyzeCmd::Bounds(a) => bounds::command(a),
        AnalyzeCmd::HaRegion(a) => ha_region::command(a),
        AnalyzeCmd::SaaMinima(a) => saa_minima::command(a),
        AnalyzeCmd::Rate(a) => rate::command(a),
        AnalyzeCmd::Energy(a) => energy::command(a),
        AnalyzeCmd::Latency(a) => latency::command(a),
    }
}
