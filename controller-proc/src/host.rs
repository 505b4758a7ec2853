//! What a controller process is started with, how it builds its joint controllers, and what
//! it writes.

use std::path::Path;

use ipc_types::record::WriteError;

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
    /// Per joint (j = entry j): `controller.external.params` as JSON for a joint whose
    /// controller is external, null otherwise. Empty when no joint is external.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub external: Vec<Option<serde_json::Value>>,
    /// With external joints: per hosted leg (in leg order), each joint's seed
    /// (`models::seed::controller_seed`), for programs that cannot derive it themselves.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub external_seeds: Vec<Vec<u64>>,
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
    build_leg_with(host, leg, &|_, _, _, cfg, model, seed| {
        cfg.build(Some(model), seed).map_err(|e| e.to_string())
    })
}

/// Builds one joint's controller: (host, leg, joint, its `[controller]` table, the nominal
/// model, its seed).
pub type JointBuilder<'a> = &'a dyn Fn(
    &ControllerHost,
    usize,
    usize,
    &ControllerConfig,
    &NominalModel,
    u64,
) -> Result<Box<dyn JointController>, String>;

/// The joint controllers of `leg`, each built by `build` from its table and seed (the
/// named stream "controller" of that (leg, joint)).
pub fn build_leg_with(
    host: &ControllerHost,
    leg: usize,
    build: JointBuilder,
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
            build(host, leg, joint, &cfg, &model, seed).map_err(error)
        })
        .collect()
}

/// Per-leg results of one controller host (in `controller-<p>.json`).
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
    /// The 99.9th percentile (the budget verdict of `analyze latency` compares it).
    #[serde(default)]
    pub p999: u64,
    pub max: u64,
}

pub fn leg_result(o: &LegOutcome) -> LegResult {
    let t = &o.tally;
    LegResult {
        leg: o.leg,
        controller: o.controllers.first().copied().unwrap_or("none").to_owned(),
        iterations: t.iterations,
        final_error: t.final_error,
        iterations_to_converge: t.iterations_to_converge,
        switches_per_iteration: t.switches_last_iteration,
        samples_per_iteration: o.samples_last_iteration,
        measurements_used: t.measurements,
        lqr_gain: o.gains.as_ref().map(|g| g.lqr.clone()),
        kalman_gain: o.gains.as_ref().map(|g| g.kalman.clone()),
        compute_ns: ComputeNs {
            p50: o.compute_ns.value_at_quantile(0.5),
            p999: o.compute_ns.value_at_quantile(0.999),
            max: o.compute_ns.max(),
        },
    }
}

/// What one controller process reports (`controller-<p>.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerReport {
    pub legs: Vec<LegResult>,
    /// The process's peak resident memory, KiB.
    pub peak_rss_kib: Option<u64>,
}

/// Writes `controller-<p>.json`.
pub fn write_results(dir: &Path, p: usize, outcomes: &[LegOutcome]) -> Result<(), WriteError> {
    let report = ControllerReport {
        legs: outcomes.iter().map(leg_result).collect(),
        peak_rss_kib: ipc_types::run::peak_rss_kib(),
    };
    let path = dir.join(format!("controller-{p}.json"));
    let json = serde_json::to_vec_pretty(&report).map_err(std::io::Error::other);
    json.and_then(|j| std::fs::write(&path, j))
        .map_err(|cause| WriteError { path, cause })
}
