//! The flags of `analyze saa-minima` and the analysis configuration they give.

use std::path::PathBuf;

use analysis::saa_minima::axis;
use analysis::{DerivativeForm, GronwallForm, SaaMinimaConfig};
use anyhow::Result;
use clap::{Args, ValueEnum};
use models::defaults::SAA_FINAL_TIME_S;

use crate::analyze::args::{Level, on_grid, positive_s, require};

/// The joint the analysis is parameterised for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SaaPreset {
    /// (3.58) with Table 3.2's bounds, t_f = 2 ms (§3.4.3).
    MemsLeg,
}

/// How the unknown parts are bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Gronwall {
    /// Appendix C's comparison systems (C.1)/(C.4).
    Printed,
    /// The transition-kernel form of (3.25b).
    Kernel,
}

/// Which identity for ∂y_f/∂τ_q the signs come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Form {
    /// (3.53)/(3.57) as printed.
    Printed,
    /// The jump identity (u₋ − u₊) C Φ(t_f, τ_q)(B + f_u).
    Jump,
    /// Both enclosures intersected.
    Intersection,
}

/// The flags of `piezogait analyze saa-minima`.
#[derive(Debug, Args)]
pub struct SaaMinimaArgs {
    /// Joint preset.
    #[arg(long, value_enum)]
    pub preset: SaaPreset,
    /// Measurement time t_f (s).
    #[arg(value_name = "S", long, default_value_t = SAA_FINAL_TIME_S, value_parser = positive_s)]
    pub t_f: f64,
    /// Grid step of the bounds (s); t_f and --tau-step must be multiples of it.
    #[arg(value_name = "S", long, default_value_t = 10e-6, value_parser = positive_s)]
    pub step: f64,
    /// Spacing of the switching-time axes (s); each runs from it to t_f minus it.
    #[arg(value_name = "S", long, default_value_t = 50e-6, value_parser = positive_s)]
    pub tau_step: f64,
    /// Number of switching instants Q.
    #[arg(value_name = "Q", long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub instants: u32,
    /// Input level on [0, τ_1): off for (3.40).
    #[arg(long, value_enum, default_value = "off")]
    pub initial: Level,
    /// How the unknown parts are bounded.
    #[arg(long, value_enum, default_value = "printed")]
    pub gronwall: Gronwall,
    /// Which identity for ∂y_f/∂τ_q the signs come from.
    #[arg(long, value_enum, default_value = "printed")]
    pub form: Form,
    /// Worker threads.
    #[arg(value_name = "N", long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub threads: u32,
    /// Output directory (default out/analyze-saa-minima).
    #[arg(value_name = "DIR", long)]
    pub out: Option<PathBuf>,
}

impl SaaMinimaArgs {
    /// The command line's defaults (see `--help`).
    pub fn new() -> Self {
        Self {
            preset: SaaPreset::MemsLeg,
            t_f: SAA_FINAL_TIME_S,
            step: 10e-6,
            tau_step: 50e-6,
            instants: 3,
            initial: Level::Off,
            gronwall: Gronwall::Printed,
            form: Form::Printed,
            threads: 2,
            out: None,
        }
    }
}

impl Default for SaaMinimaArgs {
    fn default() -> Self {
        Self::new()
    }
}

const MAX_POINTS: f64 = 100_000.0;

fn choose(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The analysis configuration of the flags, checked (each error names its flag).
pub fn plan(a: &SaaMinimaArgs) -> Result<SaaMinimaConfig> {
    require(
        a.t_f / a.step <= 20_000.0 && on_grid(a.t_f, a.step),
        "--t-f",
        a.t_f,
        "a multiple of --step, at most 20000 steps",
    )?;
    // At least one --step: a finer spacing is no finer grid (and 1e-12 passed the
    // multiple-of test by rounding to zero steps, then sized its axis at 2e9 values).
    require(
        a.tau_step >= a.step && on_grid(a.tau_step, a.step) && 2.0 * a.tau_step < a.t_f,
        "--tau-step",
        a.tau_step,
        "a multiple of --step (at least one) below t_f/2",
    )?;
    let ax = axis(a.tau_step, a.t_f - a.tau_step, a.tau_step);
    let q = a.instants as usize;
    require(
        ax.len() >= q,
        "--instants",
        q,
        &format!("at most the {} values of each τ axis", ax.len()),
    )?;
    let points = choose(ax.len(), q);
    require(
        points <= MAX_POINTS,
        "--tau-step/--instants",
        format!("{}/{q} ({points:.0} points)", a.tau_step),
        "at most 100000 ordered grid points",
    )?;
    Ok(SaaMinimaConfig {
        t_f_s: a.t_f,
        step_s: a.step,
        initial_on: a.initial == Level::On,
        axes_s: vec![ax; q],
        gronwall: match a.gronwall {
            Gronwall::Printed => GronwallForm::Printed,
            Gronwall::Kernel => GronwallForm::Kernel,
        },
        form: match a.form {
            Form::Printed => DerivativeForm::Printed,
            Form::Jump => DerivativeForm::Jump,
            Form::Intersection => DerivativeForm::Intersection,
        },
        threads: a.threads as usize,
    })
}
