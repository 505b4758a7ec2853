//! What a controller process is started with, how it builds its joint controllers, and what
//! it writes.

use std::io::Write;
use std::path::Path;

use ipc_types::run::RunParams;
use nalgebra::{DMatrix, DVector, RowDVector};
use serde::{Deserialize, Serialize};

use crate::shell::LegOutcome;
use controllers::api::JointController;
use controllers::config::ControllerConfig;
use controllers::lqg::NominalModel;

/// The nominal joint model as plain numbers (rows of A, B, C, u_max).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalWire {
    pub a: Vec<Vec<f64>>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub u_max_v: f64,
}

impl NominalWire {
    pub fn to_model(&self) -> NominalModel {
        let m = self.b.len();
        NominalModel {
            a: DMatrix::from_row_iterator(m, m, self.a.iter().flatten().copied()),
            b: DVector::from_vec(self.b.clone()),
            c: RowDVector::from_vec(self.c.clone()),
            u_max_v: self.u_max_v,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerHost {
    /// The scenario's `[controller]` table, as TOML text.
    pub controller_toml: String,
    /// Per-joint overrides (`[[joint_controller]]`, joint j = entry j), as TOML text.
    #[serde(default)]
    pub joint_controller_toml: Vec<String>,
    pub nominal: NominalWire,
    pub run: RunParams,
    pub proc_index: usize,
}

/// Parses a `[controller]` table given as TOML text.
pub fn parse_controller(text: &str) -> Result<ControllerConfig, String> {
    let cfg: ControllerConfig = toml::from_str(text).map_err(|e| format!("controller: {e}"))?;
    cfg.validate().map_err(|e| e.to_string())?;
    Ok(cfg)
}

/// Why a joint controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("leg {leg} joint {joint}: {detail}")]
pub struct BuildError {
    pub leg: usize,
    pub joint: usize,
    pub detail: String,
}

/// The joint controllers of `leg`. Each joint's random stream (SAA perturbations) is the
/// named stream "controller" of that (leg, joint).
pub fn build_leg(
    host: &ControllerHost,
    leg: usize,
) -> Result<Vec<Box<dyn JointController>>, BuildError> {
    let model = host.nominal.to_model();
    (0..host.run.joints_per_leg)
        .map(|joint| {
            let error = |detail: String| BuildError { leg, joint, detail };
            let text = host
                .joint_controller_toml
                .get(joint)
                .unwrap_or(&host.controller_toml);
            let cfg = parse_controller(text).map_err(error)?;
            let seed = models::seed::controller_seed(host.run.seed, leg as u32, joint as u32);
            cfg.build(Some(&model), seed)
                .map_err(|e| error(e.to_string()))
        })
        .collect()
}

/// Per-leg results of one controller host (`controller-<p>.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LegResult {
    pub leg: usize,
    pub controller: String,
    pub iterations: u64,
    /// Error of the last iteration that measured (null if none did).
    pub final_error: Option<f64>,
    /// First iteration (1-based) after which the controller reported convergence; null if never.
    pub iterations_to_converge: Option<u64>,
    /// Switching instants of the last iteration's schedule (the summary replaces this with
    /// the switches the plant applied per iteration).
    pub switches_per_iteration: usize,
    pub samples_per_iteration: u32,
    pub measurements_used: u64,
    pub compute_ns: ComputeNs,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lqr_gain: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kalman_gain: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ComputeNs {
    pub p50: u64,
    pub max: u64,
}

pub fn leg_result(o: &LegOutcome) -> LegResult {
    let joint0 = o.iterations.iter().filter(|r| r.joint == 0);
    let last = joint0.clone().next_back();
    LegResult {
        leg: o.leg,
        controller: o.controllers.first().copied().unwrap_or("none").to_owned(),
        iterations: joint0.clone().count() as u64,
        final_error: joint0
            .clone()
            .rev()
            .map(|r| r.report.error)
            .find(|e| e.is_finite()),
        iterations_to_converge: joint0
            .clone()
            .find(|r| r.report.converged)
            .map(|r| r.report.iteration),
        switches_per_iteration: last.map_or(0, |r| r.schedule_s.len()),
        samples_per_iteration: o.samples_last_iteration,
        measurements_used: o
            .iterations
            .iter()
            .map(|r| u64::from(r.report.measurements))
            .sum(),
        lqr_gain: o.gains.as_ref().map(|g| g.lqr.clone()),
        kalman_gain: o.gains.as_ref().map(|g| g.kalman.clone()),
        compute_ns: ComputeNs {
            p50: o.compute_ns.value_at_quantile(0.5),
            max: o.compute_ns.max(),
        },
    }
}

/// Writes `controller-<p>.json` and `iterations-<p>.csv`.
pub fn write_outcomes(dir: &Path, p: usize, outcomes: &[LegOutcome]) -> std::io::Result<()> {
    let results: Vec<LegResult> = outcomes.iter().map(leg_result).collect();
    let json = serde_json::to_vec_pretty(&results).map_err(std::io::Error::other)?;
    std::fs::write(dir.join(format!("controller-{p}.json")), json)?;
    let mut f = std::io::BufWriter::new(std::fs::File::create(
        dir.join(format!("iterations-{p}.csv")),
    )?);
    write_iterations(&mut f, outcomes, p == 0)?;
    f.flush()
}

/// `iterations.csv` rows: leg, joint, controller, iteration, cost, error, sensing_on,
/// converged, measurements, switching instants (s, ';'-separated), measured values.
pub fn write_iterations(
    f: &mut impl Write,
    outcomes: &[LegOutcome],
    header: bool,
) -> std::io::Result<()> {
    if header {
        writeln!(
            f,
            "leg,joint,controller,iteration,cost,error,sensing_on,converged,measurements,switching_instants_s,measured"
        )?;
    }
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.9e}"))
            .collect::<Vec<_>>()
            .join(";")
    };
    for o in outcomes {
        for r in &o.iterations {
            let p = &r.report;
            writeln!(
                f,
                "{},{},{},{},{:.9e},{:.9e},{},{},{},{},{}",
                r.leg,
                r.joint,
                r.controller,
                p.iteration,
                p.cost,
                p.error,
                u8::from(p.sensing_on),
                u8::from(p.converged),
                p.measurements,
                join(&r.schedule_s),
                join(&r.measurements)
            )?;
        }
    }
    Ok(())
}
