//! The error of what the controller believes, not of what it applied (issue 17).
//!
//! SAA applies τ̂ + c_k·σ (a probe around its estimate τ̂, (3.42)); the plant's truth probe
//! (`truth.csv`) is the noise-free output of that applied motion, which can land within
//! tolerance by chance while τ̂ is still off. Here the estimate is evaluated instead: the
//! noise-free output y(t) of the motion the controller would apply without a probe, at the
//! truth probe's instant, on the run's own true plant (drawn again from the run seed exactly as
//! the plant drew it, `plant_proc::host::build_plants`), with (3.40)'s schedule of τ̂ from
//! `instants.csv`'s `estimate` rows (τ̂ at the start of each iteration). It is computed
//! offline, so it takes no measurement and costs no sensing energy.

use anyhow::{Context, Result};
use controllers::kind::{Reach, Target};
use models::joint::{TruePlant, simulate_on_off};
use plant_proc::config::PlantModel;

use crate::csv_columns::{Header, MissingColumn, cells};
use crate::run::launch::hosts::{RunOptions, hosts};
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
        // A switching schedule driven to r at t_f (SAA): its estimate τ̂ is not the motion
        // it applies (the perturbed one).
        let Some(Target {
            r,
            reach: Reach::Switching { initial_on, .. },
            ..
        }) = s.controller.target()
        else {
            return Ok(None);
        };
        let applicable =
            p.model == PlantModel::Joint && p.reset_each_iteration && s.joint_configs.is_empty();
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
            initial_on,
            at_s,
            r,
        }))
    }

    /// |y(at) − r| of the motion with switching `toggles_s` on leg `leg`'s joint 0.
    pub fn error(&self, leg: usize, toggles_s: &[f64]) -> Option<f64> {
        let plant = self.plants.get(leg * self.joints_per_leg)?;
        let y = simulate_on_off(plant, self.initial_on, toggles_s, &[self.at_s])[0];
        y.is_finite().then(|| (y - self.r).abs())
    }

    /// Per iteration of `leg` (joint 0), in file order: the iteration and its estimate's
    /// error, from the text of `instants.csv`.
    pub fn errors(&self, instants_csv: &str, leg: u64) -> Result<Vec<(u64, f64)>, MissingColumn> {
        Ok(instants_of(instants_csv, leg, "estimate")?
            .into_iter()
            .filter_map(|(it, tau)| Some((it, self.error(leg as usize, &tau)?)))
            .collect())
    }
}

/// Per iteration of `leg`'s joint 0 (in file order), its instants of `kind` (`applied`,
/// `estimate`) from the text of `instants.csv` (columns found by name). Iterations with
/// none of that kind are absent.
pub fn instants_of(
    instants_csv: &str,
    leg: u64,
    kind: &str,
) -> Result<Vec<(u64, Vec<f64>)>, MissingColumn> {
    let [c_leg, c_joint, c_it, c_kind, c_t] = Header::of(instants_csv).require_all(
        "instants.csv",
        ["leg", "joint_index", "iteration", "kind", "instant_s"],
    )?;
    let mut out: Vec<(u64, Vec<f64>)> = Vec::new();
    for l in instants_csv.lines().skip(1) {
        let f = cells(l);
        let row = || {
            let lg = f.get(c_leg)?.parse::<u64>().ok()?;
            let joint = f.get(c_joint)?.parse::<u64>().ok()?;
            let it = f.get(c_it)?.parse::<u64>().ok()?;
            let t = f.get(c_t)?.parse::<f64>().ok()?;
            (lg == leg && joint == 0 && *f.get(c_kind)? == kind).then_some((it, t))
        };
        let Some((it, t)) = row() else { continue };
        match out.last_mut() {
            Some((last, v)) if *last == it => v.push(t),
            _ => out.push((it, vec![t])),
        }
    }
    Ok(out)
}

/// The first iteration whose error is within `tol`.
pub fn first_within(errors: &[(u64, f64)], tol: f64) -> Option<u64> {
    errors.iter().find(|(_, e)| *e <= tol).map(|(it, _)| *it)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_group_by_iteration_for_one_leg_joint_and_kind() {
        let csv = "leg,joint,joint_index,iteration,kind,k,instant_s\n\
                   0,joint0,0,1,applied,1,1e-3\n0,joint0,0,1,applied,2,2e-3\n\
                   0,joint0,0,1,estimate,1,1.5e-3\n1,joint0,0,1,applied,1,9e-3\n\
                   0,joint0,0,2,applied,1,3e-3\n";
        assert_eq!(
            instants_of(csv, 0, "applied").unwrap(),
            [(1, vec![1e-3, 2e-3]), (2, vec![3e-3])]
        );
        assert_eq!(
            instants_of(csv, 0, "estimate").unwrap(),
            [(1, vec![1.5e-3])]
        );
        assert_eq!(instants_of(csv, 1, "applied").unwrap(), [(1, vec![9e-3])]);
        let e = instants_of("leg,joint\n0,0\n", 0, "applied").unwrap_err();
        assert_eq!(
            (e.file.as_str(), e.column.as_str()),
            ("instants.csv", "joint_index")
        );
    }

    #[test]
    fn first_within_takes_the_first_iteration_at_or_under_tolerance() {
        let e = [(1, 0.2), (2, 0.011), (3, 0.01), (4, 0.001)];
        assert_eq!(first_within(&e, 0.01), Some(3));
        assert_eq!(first_within(&e, 0.001), Some(4));
        assert_eq!(first_within(&e, 1e-4), None);
    }

    /// The offline evaluation is the plant's own: evaluated on the applied instants
    /// (`applied` rows of `instants.csv`) it reproduces the plant's truth probe of every iteration, and
    /// the estimate it is used on differs from the applied probe while SAA adapts.
    #[test]
    fn offline_evaluation_reproduces_the_plants_truth_probe() {
        let dir = crate::staging::scratch_dir("estimate-test");
        let s = crate::run::scenario::load(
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
        let instants = std::fs::read_to_string(dir.join("instants.csv")).unwrap();
        let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
        let col = Header::of(&truth).at("truth_rad").unwrap();
        let truth: Vec<f64> = truth
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        let applied = instants_of(&instants, 0, "applied").unwrap();
        let estimate = instants_of(&instants, 0, "estimate").unwrap();
        let (mut checked, mut differ) = (0, 0);
        for (((it, applied), (_, tau)), y) in applied.iter().zip(&estimate).zip(&truth) {
            let e = probe.error(0, applied).unwrap();
            assert!(
                (e - (y - 0.3).abs()).abs() < 1e-9,
                "iteration {it}: {e} vs truth {y}"
            );
            differ += usize::from(tau != applied);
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
