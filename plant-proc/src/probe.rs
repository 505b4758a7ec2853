//! One-shot probe of a preset's response: a schedule in, noise-free samples out.

use thiserror::Error;

use models::joint::{
    ModelError, PRESET_NAMES, ScheduleError, TruePlant, UncertaintySpec, preset, simulate_on_off,
    validate_schedule,
};
use models::seed::{PLANT_DRAW_STREAM, stream_rng};

/// Why [`probe`] refused its arguments.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProbeError {
    /// `preset` is not one of [`PRESET_NAMES`].
    #[error("preset `{name}` is unknown; allowed: {}", PRESET_NAMES.join(", "))]
    UnknownPreset {
        /// The name given.
        name: String,
    },
    /// `instants` or `samples` out of range.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// `uncertainty` is not allowed for this preset.
    #[error("uncertainty: {0}")]
    Uncertainty(#[from] ModelError),
}

/// Simulates one motion of `preset` from rest: input `initial_on` until `instants[0]`, toggled
/// at each instant (seconds, finite, ≥ 0, nondecreasing), and returns `(t, z(t))` for each
/// sample time t (seconds, finite, ≥ 0, any order), noise-free, in the order given.
///
/// The plant is chosen by `uncertainty`; a `Draw` uses the stream
/// `stream_rng(seed, "plant-draw", 0, 0)`, so the same seed gives the same plant.
pub fn probe(
    preset_name: &str,
    instants: &[f64],
    initial_on: bool,
    samples: &[f64],
    uncertainty: &UncertaintySpec,
    seed: u64,
) -> Result<Vec<(f64, f64)>, ProbeError> {
    let p = preset(preset_name).ok_or_else(|| ProbeError::UnknownPreset {
        name: preset_name.to_owned(),
    })?;
    validate_schedule(instants, samples)?;
    let mut rng = stream_rng(seed, PLANT_DRAW_STREAM, 0, 0);
    let plant = TruePlant::from_spec(&p, uncertainty, &mut rng)?;
    let z = simulate_on_off(&plant, initial_on, instants, samples);
    Ok(samples.iter().copied().zip(z).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_arguments_naming_them() {
        let none = UncertaintySpec::None;
        let e = probe("nope", &[], false, &[], &none, 0).unwrap_err();
        assert!(e.to_string().contains("mems-leg"), "{e}");
        let e = probe("mems-leg", &[1e-3, f64::NAN], false, &[], &none, 0).unwrap_err();
        assert!(e.to_string().contains("instants[1]"), "{e}");
        let e = probe("mems-leg", &[2e-3, 1e-3], false, &[], &none, 0).unwrap_err();
        assert!(e.to_string().contains("nondecreasing"), "{e}");
        let e = probe("mems-leg", &[-1e-3], false, &[], &none, 0).unwrap_err();
        assert!(e.to_string().contains(">= 0"), "{e}");
        let e = probe("mems-leg", &[], false, &[1e-3, -1.0], &none, 0).unwrap_err();
        assert!(e.to_string().contains("samples[1]"), "{e}");
        let e = probe("mems-leg", &[], false, &[], &UncertaintySpec::Corner(8), 0).unwrap_err();
        assert!(e.to_string().contains("corner index 8"), "{e}");
    }

    #[test]
    fn returns_samples_in_given_order() {
        let s = [2e-3, 1e-3, 0.0];
        let r = probe("mems-leg", &[0.5e-3], false, &s, &UncertaintySpec::None, 0).unwrap();
        assert_eq!(r.iter().map(|p| p.0).collect::<Vec<_>>(), s);
        assert_eq!(r[2].1, 0.0);
        assert!(r[0].1 > 0.0 && r[1].1 > 0.0);
    }

    #[test]
    fn same_seed_same_draw() {
        let run = |seed| {
            probe(
                "mems-leg",
                &[0.5e-3, 0.89e-3],
                false,
                &[2e-3],
                &UncertaintySpec::Draw,
                seed,
            )
            .unwrap()[0]
                .1
        };
        assert_eq!(run(7).to_bits(), run(7).to_bits());
        assert_ne!(run(7).to_bits(), run(8).to_bits());
    }
}
