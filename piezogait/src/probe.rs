//! `piezogait probe`: the noise-free output of a joint preset under an on-off schedule
//! ([`plant_proc::probe::probe`]), printed as JSON.

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use models::joint::UncertaintySpec;
use serde_json::json;

/// The input level on [0, T1).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Level {
    Off,
    On,
}

/// Which member of the plant family is probed.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Uncertainty {
    None,
    Draw,
    Corners,
}

/// The flags of `piezogait probe`.
#[derive(Debug, Args)]
#[command(
    after_help = "Prints {\"samples\": [{\"t\": .., \"y\": ..}, ...]} (seconds, output \
units: rad for mems-leg, normalised for macro-testbed). The joint starts at rest, holds the \
--initial level on [0, T1), and every instant toggles the level.\n\nExample (the SAA optimum \
reported in §3.4.3):\n  piezogait probe --preset mems-leg --instants 0.0005,0.00089,0.00127 \
--initial off --samples 0.001,0.002"
)]
pub struct ProbeArgs {
    /// Joint preset: macro-testbed or mems-leg.
    #[arg(long)]
    pub preset: String,
    /// Switching instants in seconds, comma-separated, non-decreasing.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub instants: Vec<f64>,
    /// Input level on [0, first instant).
    #[arg(long, value_enum, default_value = "off")]
    pub initial: Level,
    /// Sample times in seconds, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub samples: Vec<f64>,
    /// Which member of the plant family: the nominal model, a seeded draw, or corner 0.
    #[arg(long, value_enum, default_value = "none")]
    pub uncertainty: Uncertainty,
    /// Corner index (0..=7) with --uncertainty corners.
    #[arg(long, default_value_t = 0)]
    pub corner: usize,
    /// Seed of the draw with --uncertainty draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `piezogait probe`: prints the samples as JSON.
pub fn command(a: &ProbeArgs) -> Result<()> {
    let spec = match a.uncertainty {
        Uncertainty::None => UncertaintySpec::None,
        Uncertainty::Draw => UncertaintySpec::Draw,
        Uncertainty::Corners => {
            if a.corner >= models::joint::CORNER_COUNT {
                bail!(
                    "--corner {}: allowed 0..={}",
                    a.corner,
                    models::joint::CORNER_COUNT - 1
                );
            }
            UncertaintySpec::Corner(a.corner)
        }
    };
    let initial_on = matches!(a.initial, Level::On);
    let out = plant_proc::probe::probe(
        &a.preset,
        &a.instants,
        initial_on,
        &a.samples,
        &spec,
        a.seed,
    )?;
    let samples: Vec<_> = out.iter().map(|(t, y)| json!({"t": t, "y": y})).collect();
    crate::say::sayln!(
        "{}",
        serde_json::to_string_pretty(&json!({ "samples": samples }))?
    );
    Ok(())
}
