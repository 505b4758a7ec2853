//! What the grid's runs say per setting: convergence, energy to convergence and over the
//! horizon, energy per iteration before and after sensing turns off, and Chapter 4's
//! predictions beside them; the minimum that is recommended.

use analysis::rate::Reading;
use serde::Serialize;

use crate::analyze::args::Planned;
use crate::analyze::energy::grid::{GridPoint, SeedRun};

/// One grid point.
#[derive(Debug, Clone, Serialize)]
pub struct Setting {
    /// Sample rate (Hz) for HA, switching-instant count for SAA.
    pub value: f64,
    pub label: String,
    pub runs: Vec<SeedRun>,
    pub fraction_converged: f64,
    /// Means over the seeds that converged.
    pub mean_iterations_to_converge: Option<f64>,
    pub mean_energy_to_converge_uj: Option<f64>,
    pub mean_horizon_energy_uj: f64,
    /// Energy of one iteration before / after sensing turned off (µJ, first seed).
    pub energy_per_adapting_iteration_uj: Option<f64>,
    pub energy_per_replay_iteration_uj: Option<f64>,
    /// Chapter 4's predicted iterations to the tolerance (None: the estimate never gets there
    /// within 1000 iterations), with the estimator's default (dimensionally consistent)
    /// reading of (4.14).
    pub predicted_iterations: Option<u64>,
    /// HA: the same with (4.14) as printed (the t_n factor kept, exact first error); HA's
    /// energy prediction uses this one.
    pub predicted_iterations_as_printed: Option<u64>,
    pub predicted_energy_to_converge_uj: Option<f64>,
}

/// Chapter 4's prediction of iterations to the tolerance, for the grid's settings.
pub struct Predictor<'a> {
    pub controller: Planned,
    pub preset: &'a models::joint::JointPreset,
    /// HA: the duty square wave runs at the sample rate.
    pub drive_at_sample_rate: bool,
    pub tol: f64,
}

impl Predictor<'_> {
    /// Iterations to the tolerance at grid point `p` (None: never within 1000 iterations).
    pub fn iterations(&self, p: &GridPoint, reading: Reading) -> Option<u64> {
        let (s, value, preset, tol) = (&p.scenario, p.value, self.preset, self.tol);
        match self.controller {
            Planned::Ha => {
                let mut cfg = analysis::rate_ha::HaRateConfig::new(s.controller.ha.clone());
                cfg.iterations = 1000;
                cfg.reading = reading;
                if reading == Reading::AsPrinted {
                    cfg.initial = analysis::rate_ha::HaInitial::Exact;
                }
                let ts = 1.0 / value;
                let drive = self.drive_at_sample_rate;
                analysis::rate_ha::ha_iterations_to_target(preset, &cfg, ts, drive, tol)
                    .ok()
                    .flatten()
            }
            Planned::Saa => {
                let cfg = analysis::rate_saa::SaaRateConfig::new(s.controller.saa.clone());
                analysis::rate_saa::saa_iterations_to_target(preset, &cfg, value as usize, tol)
                    .ok()
                    .flatten()
            }
        }
    }

    /// Every grid point's setting from its runs, with the predictions beside them.
    pub fn settings(&self, grid: &[GridPoint], runs: Vec<Vec<SeedRun>>) -> Vec<Setting> {
        grid.iter()
            .zip(runs)
            .map(|(p, seeds)| {
                let predicted = self.iterations(p, Reading::Consistent);
                let mut st = setting(p.value, p.label.clone(), seeds, predicted);
                if self.controller == Planned::Ha {
                    // The consistent reading of (4.14) never reaches a small error for HA (see
                    // analysis::rate_ha), so the energy prediction uses the printed one.
                    let k = self.iterations(p, Reading::AsPrinted);
                    st.predicted_iterations_as_printed = k;
                    st.predicted_energy_to_converge_uj = k
                        .zip(st.energy_per_adapting_iteration_uj)
                        .map(|(k, e)| k as f64 * e);
                }
                st
            })
            .collect()
    }
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, s) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| s / n as f64)
}

/// A setting from its runs (energy per iteration from the first seed).
pub fn setting(value: f64, label: String, runs: Vec<SeedRun>, predicted: Option<u64>) -> Setting {
    let converged: Vec<&SeedRun> = runs
        .iter()
        .filter(|r| r.iterations_to_converge.is_some())
        .collect();
    let first = runs.first();
    let per_iter = |range: std::ops::Range<usize>| {
        let c = &first?.energy_through_iteration_uj;
        let (a, b) = (range.start, range.end.min(c.len()));
        (b > a + 1).then(|| (c[b - 1] - c[a]) / (b - a - 1) as f64)
    };
    let k0 = first
        .and_then(|r| r.iterations_to_converge)
        .map(|k| k as usize);
    let adapting = k0
        .and_then(|k| if k >= 2 { per_iter(0..k) } else { None })
        .or_else(|| first.and_then(|r| r.energy_through_iteration_uj.first().copied()));
    let replay = k0.and_then(|k| per_iter(k..usize::MAX));
    Setting {
        value,
        label,
        fraction_converged: converged.len() as f64 / runs.len().max(1) as f64,
        mean_iterations_to_converge: mean(
            converged
                .iter()
                .filter_map(|r| r.iterations_to_converge.map(|k| k as f64)),
        ),
        mean_energy_to_converge_uj: if converged.len() == runs.len() {
            mean(converged.iter().filter_map(|r| r.energy_to_converge_uj))
        } else {
            None
        },
        mean_horizon_energy_uj: mean(runs.iter().map(|r| r.horizon_energy_uj)).unwrap_or(f64::NAN),
        energy_per_adapting_iteration_uj: adapting,
        energy_per_replay_iteration_uj: replay,
        predicted_iterations: predicted,
        predicted_iterations_as_printed: None,
        predicted_energy_to_converge_uj: predicted.zip(adapting).map(|(k, e)| k as f64 * e),
        runs,
    }
}

/// The setting minimising `f` (finite values only).
pub fn argmin(settings: &[Setting], f: impl Fn(&Setting) -> Option<f64>) -> Option<&Setting> {
    settings
        .iter()
        .filter_map(|s| f(s).filter(|v| v.is_finite()).map(|v| (s, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, _)| s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recommendation_is_the_measured_minimum() {
        let run = |k: u64, e: f64| SeedRun {
            seed: 1,
            iterations_to_converge: Some(k),
            energy_to_converge_uj: Some(e),
            horizon_energy_uj: 2.0 * e,
            energy_through_iteration_uj: (1..=10).map(|i| i as f64 * e / k as f64).collect(),
        };
        let s = vec![
            setting(60.0, "60 Hz".into(), vec![run(5, 50.0)], Some(3)),
            setting(120.0, "120 Hz".into(), vec![run(4, 30.0)], Some(30)),
        ];
        let best = argmin(&s, |s| s.mean_energy_to_converge_uj).unwrap();
        assert_eq!(best.label, "120 Hz");
        let predicted = argmin(&s, |s| s.predicted_energy_to_converge_uj).unwrap();
        assert_eq!(predicted.label, "60 Hz");
    }
}
