//! On-off input schedules: the switching vector τ of (3.13)/(3.14) and the sample times t_n.

use thiserror::Error;

use super::TruePlant;

/// Why a schedule was rejected by [`validate_schedule`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScheduleError {
    /// A switching instant is NaN or infinite.
    #[error("instants[{index}] = {value} s: switching instants must be finite")]
    InstantNotFinite {
        /// Position in the instants slice.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// A switching instant is before t0 = 0 (3.8), (3.13).
    #[error("instants[{index}] = {value} s: switching instants must be >= 0 s")]
    InstantNegative {
        /// Position in the instants slice.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// Instants must be nondecreasing, (3.13).
    #[error("instants[{index}] = {value} s is before instants[{}] = {previous} s: instants must be nondecreasing", index - 1)]
    InstantDecreasing {
        /// Position in the instants slice.
        index: usize,
        /// Offending value.
        value: f64,
        /// The instant before it.
        previous: f64,
    },
    /// A sample time is NaN, infinite or negative.
    #[error("samples[{index}] = {value} s: sample times must be finite and >= 0 s")]
    SampleOutOfRange {
        /// Position in the samples slice.
        index: usize,
        /// Offending value.
        value: f64,
    },
}

/// Checks a schedule at an API boundary: instants finite, ≥ 0 and nondecreasing (3.13); sample
/// times finite and ≥ 0 (in any order).
pub fn validate_schedule(instants_s: &[f64], sample_times_s: &[f64]) -> Result<(), ScheduleError> {
    let mut previous = 0.0;
    for (index, &value) in instants_s.iter().enumerate() {
        if !value.is_finite() {
            return Err(ScheduleError::InstantNotFinite { index, value });
        }
        if value < 0.0 {
            return Err(ScheduleError::InstantNegative { index, value });
        }
        if value < previous {
            return Err(ScheduleError::InstantDecreasing {
                index,
                value,
                previous,
            });
        }
        previous = value;
    }
    match sample_times_s
        .iter()
        .enumerate()
        .find(|(_, t)| !(t.is_finite() && **t >= 0.0))
    {
        Some((index, &value)) => Err(ScheduleError::SampleOutOfRange { index, value }),
        None => Ok(()),
    }
}

/// Runs one motion from the rest state (3.8): the input is `initial_on` on `[0, instants[0])` and
/// every instant toggles it (so `initial_on = false` is the SAA input of (3.40) and `true` the
/// HA input of (3.14)). Returns the noise-free output C x_b at each sample time, in the order
/// given; the integration is split exactly at every instant and sample time.
///
/// Panic-free on bad input, which [`validate_schedule`] reports: an instant earlier than the
/// previous one toggles at the previous one's time; a NaN instant is never reached (it and all
/// later instants are ignored); a sample time that is NaN, infinite or negative yields NaN.
pub fn simulate_on_off(
    plant: &TruePlant,
    initial_on: bool,
    instants_s: &[f64],
    sample_times_s: &[f64],
) -> Vec<f64> {
    let mut out = vec![f64::NAN; sample_times_s.len()];
    let mut order: Vec<usize> = (0..sample_times_s.len())
        .filter(|&i| sample_times_s[i].is_finite() && sample_times_s[i] >= 0.0)
        .collect();
    order.sort_by(|&i, &j| sample_times_s[i].total_cmp(&sample_times_s[j]));

    let mut state = plant.rest_state();
    let (mut t, mut on, mut next) = (0.0_f64, initial_on, 0);
    let level = |on: bool| if on { 1.0 } else { 0.0 };
    for i in order {
        let ts = sample_times_s[i];
        while next < instants_s.len() && instants_s[next] <= ts {
            let tau = instants_s[next].max(t);
            plant.advance(&mut state, level(on), tau - t);
            t = tau;
            on = !on;
            next += 1;
        }
        plant.advance(&mut state, level(on), ts - t);
        t = ts;
        out[i] = plant.output(&state);
    }
    out
}
