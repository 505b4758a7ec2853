//! The error of what the controller believes, not of what it applied (issue 17).
//!
//! SAA applies τ̂ + c_k·σ (a probe around its estimate τ̂, (3.42)); the plant's truth probe
//! (`truth.csv`) is the noise-free output of that applied motion, which can land within
//! tolerance by chance while τ̂ is still off. Here the estimate is evaluated instead: the
//! noise-free output y(t) of the motion the controller would apply without a probe, at the
//! truth probe's instant, on the run's own true plant (drawn again from the run seed exactly as
//! the plant drew it, `plant_proc::host::build_plants`), with (3.40)'s schedule of τ̂ from
//! `iterations.csv`'s `estimate_instants_s` (τ̂ at the start of each iteration). It is computed
//! offline, so it takes no measurement and costs no sensing energy.

use anyhow::{Context, Result};
use controllers::config::ControllerKind;
use models::joint::{TruePlant, simulate_on_off};
use plant_proc::config::PlantModel;

use crate::run::hosts::{RunOptions, hosts};
use crate::run::scenario::Scenario;

/// Where the error of each iteration's estimate is judged, and on which plants.
pub struct EstimateProbe {
    /// One true plant per leg and joint, in the plant's order.
    plants: Vec<TruePlant>,
    joints_per_leg: usize,
    /// The level on [0, τ1).
    initial_on: bool,
    /// Seconds after the iteration start (the truth probe's instant).
    at_s: f64,
    /// The reference (output units).
    r: f64,
}

impl EstimateProbe {
    /// For a run of `s` (its seed set): `None` unless the estimate differs from the applied
    /// motion and can be evaluated offline — an SAA controller on independent joints that
    /// start every iteration from rest, with a truth probe to compare with.
    pub fn for_run(s: &Scenario) -> Result<Option<Self>> {
        let p = &s.plant;
        let applicable = s.controller.kind == ControllerKind::Saa
            && p.model == PlantModel::Joint
            && p.reset_each_iteration
            && s.joint_controller_toml.is_empty();
        let (Some(at_s), true) = (p.truth_probe_s, applicable) else {
            return Ok(None);
        };
        let h = hosts(
            s,
            "estimate",
            &RunOptions::into_dir(std::path::PathBuf::new()),
        );
        let plants = plant_proc::host::build_plants(p, &h.plant.run)
            .context("drawing the run's true plants")?;
        Ok(Some(EstimateProbe {
            plants,
            joints_per_leg: p.joints_per_leg(),
            initial_on: s.controller.saa.initial_on,
            at_s,
            r: s.controller.saa.r,
        }))
    }

    /// |y(at) − r| of the motion with switching `toggles_s` on leg `leg`'s joint 0.
    pub fn error(&self, leg: usize, toggles_s: &[f64]) -> Option<f64> {
        let plant = self.plants.get(leg * self.joints_per_leg)?;
        let y = simulate_on_off(plant, self.initial_on, toggles_s, &[self.at_s])[0];
        y.is_finite().then(|| (y - self.r).abs())
    }

    /// Per iteration of `leg` (joint 0), in file order: the iteration and its estimate's
    /// error, from the text of `iterations.csv`.
    pub fn errors(&self, iterations_csv: &str, leg: u64) -> Vec<(u64, f64)> {
        let cols = Columns::of(iterations_csv);
        iterations_csv
            .lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let (lg, joint, it) = (
                    f.get(cols.leg)?.parse::<u64>().ok()?,
                    f.get(cols.joint)?.parse::<u64>().ok()?,
                    f.get(cols.iteration)?.parse::<u64>().ok()?,
                );
                if lg != leg || joint != 0 {
                    return None;
                }
                let tau = instants(f.get(cols.estimate?)?)?;
                Some((it, self.error(leg as usize, &tau)?))
            })
            .collect()
    }
}

/// Column indices of `iterations.csv`, by header name (so columns added later do not move
/// what is read).
struct Columns {
    leg: usize,
    joint: usize,
    iteration: usize,
    estimate: Option<usize>,
}

impl Columns {
    fn of(csv: &str) -> Self {
        let head: Vec<&str> = csv.lines().next().unwrap_or("").split(',').collect();
        let at = |name: &str| head.iter().position(|h| *h == name);
        Columns {
            leg: at("leg").unwrap_or(0),
            joint: at("joint").unwrap_or(1),
            iteration: at("iteration").unwrap_or(3),
            estimate: at("estimate_instants_s"),
        }
    }
}

/// A `;`-separated list of seconds (empty: none).
fn instants(cell: &str) -> Option<Vec<f64>> {
    if cell.is_empty() {
        return Some(Vec::new());
    }
    cell.split(';').map(|x| x.parse::<f64>().ok()).collect()
}

/// The first iteration whose error is within `tol`.
pub fn first_within(errors: &[(u64, f64)], tol: f64) -> Option<u64> {
    errors.iter().find(|(_, e)| *e <= tol).map(|(it, _)| *it)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instant_lists_parse_or_refuse() {
        assert_eq!(instants(""), Some(vec![]));
        assert_eq!(instants("1.0e-3;2.5e-3"), Some(vec![1e-3, 2.5e-3]));
        assert_eq!(instants("1.0e-3;x"), None);
    }

    #[test]
    fn first_within_takes_the_first_iteration_at_or_under_tolerance() {
        let e = [(1, 0.2), (2, 0.011), (3, 0.01), (4, 0.001)];
        assert_eq!(first_within(&e, 0.01), Some(3));
        assert_eq!(first_within(&e, 0.001), Some(4));
        assert_eq!(first_within(&e, 1e-4), None);
    }

    /// The offline evaluation is the plant's own: evaluated on the applied instants
    /// (`switching_instants_s`) it reproduces the plant's truth probe of every iteration, and
    /// the estimate it is used on differs from the applied probe while SAA adapts.
    #[test]
    fn offline_evaluation_reproduces_the_plants_truth_probe() {
        let dir = crate::staging::scratch_dir("estimate-test");
        let s = crate::run::shipped::load(
            "saa-mems",
            &[
                "plant.iterations=12".into(),
                "controller.saa.variant=plain".into(),
            ],
        )
        .unwrap();
        let opts = RunOptions::into_dir(dir.clone()).with_in_process(true);
        crate::run::launch::run(&s, &opts).unwrap();
        let probe = EstimateProbe::for_run(&s)
            .unwrap()
            .expect("SAA on a joint with a probe");
        let iters = std::fs::read_to_string(dir.join("iterations.csv")).unwrap();
        let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
        let truth: Vec<f64> = truth
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
            .collect();
        let (mut checked, mut differ) = (0, 0);
        for (row, y) in iters.lines().skip(1).zip(&truth) {
            let f: Vec<&str> = row.split(',').collect();
            let applied = instants(f[9]).unwrap();
            let e = probe.error(0, &applied).unwrap();
            assert!(
                (e - (y - 0.3).abs()).abs() < 1e-9,
                "{row}: {e} vs truth {y}"
            );
            differ += usize::from(f[11] != f[9]);
            checked += 1;
        }
        assert_eq!(checked, 12);
        assert!(
            differ >= 10,
            "the estimate differs from the probe while adapting: {differ}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
