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
    /// The scenario's `[controller]`, validated by the launcher.
    pub controller: ControllerConfig,
    /// Per-joint controllers (`[[joint_controller]]`, joint j = entry j; `controller` for
    /// the joints beyond).
    #[serde(default)]
    pub joint_controllers: Vec<ControllerConfig>,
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
            let cfg = (host.joint_controllers.get(joint)).unwrap_or(&host.controller);
            let seed = models::seed::controller_seed(host.run.seed, leg as u32, joint as u32);
            build(host, leg, joint, cfg, &model, seed).map_err(error)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The host file carries the configuration as JSON: floats the shortest decimal form
    /// cannot spell in 17 digits or that sit at the ends of f64's range parse back bit for
    /// bit (serde_json's `float_roundtrip`, in `ipc_types::run::load_host`).
    #[test]
    fn a_configuration_crosses_the_host_file_bit_for_bit() {
        let awkward = [
            0.1 + 0.2,
            1e-300,
            5e-324,
            f64::MAX,
            2.0f64.powi(-1074) * 3.0,
            1.0 / 3.0,
        ];
        let mut c: ControllerConfig = toml::from_str("kind = \"saa\"").unwrap();
        c.saa.r = awkward[0];
        c.saa.tau_init_s = awkward.to_vec();
        c.lqg.r = awkward[1];
        c.lqg.q_x = Some(awkward.to_vec());
        c.open_loop.toggles_s = awkward.to_vec();
        c.latency_s = awkward[2];
        let mut joint = c.clone();
        joint.kind = controllers::config::ControllerKind::OpenLoop;
        joint.ha.gamma_p = awkward[5];
        let host = ControllerHost {
            controller: c,
            joint_controllers: vec![joint],
            nominal: NominalWire {
                a: vec![vec![awkward[3], awkward[4]], vec![-awkward[5], 0.0]],
                b: vec![0.0, awkward[0]],
                c: vec![1.0, awkward[1]],
                u_max_v: awkward[2],
            },
            run: serde_json::from_value(serde_json::json!({
                "run_id": "t", "seed": 1, "wait": "blocking", "timeout_s": 1.0, "legs": 1,
                "joints_per_leg": 1, "leg_host": [0]
            }))
            .unwrap(),
            proc_index: 0,
            external: Vec::new(),
            external_seeds: Vec::new(),
        };
        let dir = std::env::temp_dir().join(format!("pz-host-floats-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("host.json");
        std::fs::write(&path, serde_json::to_string(&host).unwrap()).unwrap();
        let args: Vec<String> = ["bin", "--host", path.to_str().unwrap(), "--out", "o"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let (back, _): (ControllerHost, _) = ipc_types::run::load_host(&args).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(back.controller, host.controller);
        assert_eq!(back.joint_controllers, host.joint_controllers);
        assert_eq!(bits(&back.controller.saa.tau_init_s), bits(&awkward));
        assert_eq!(back.controller.lqg.r.to_bits(), 1e-300f64.to_bits());
        assert_eq!(back.controller.latency_s.to_bits(), 5e-324f64.to_bits());
        assert_eq!(
            back.joint_controllers[0].ha.gamma_p.to_bits(),
            (1.0f64 / 3.0).to_bits()
        );
        assert_eq!(back.nominal, host.nominal);
    }
}
