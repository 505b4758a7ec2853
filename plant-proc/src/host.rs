//! What the plant process is started with ([`PlantHost`]), and how the plant of a run is built
//! from it: the joints or the robot body, the noise streams and the [`Lockstep`].

use ipc_types::run::RunParams;
use serde::{Deserialize, Serialize};

use crate::bank::JointBank;
use crate::barrier::Lockstep;
use crate::config::{NoiseModel, PlantConfig};
use crate::fields::{FieldError, field_error};
use crate::timeline::Timeline;
use models::joint::TruePlant;
use models::noise::NoiseScale;
use models::noise::{NoiseSpec, SensorNoise};
use models::seed::{PLANT_DRAW_STREAM, stream_rng};

/// What the plant process is started with.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantHost {
    pub plant: PlantConfig,
    pub run: RunParams,
    /// Controller latency per joint slot (`controller.latency_s`, or the joint's
    /// `[[joint_controller]]`); missing slots have none.
    #[serde(default)]
    pub latency: Vec<crate::barrier::latency::LatencySpec>,
}

/// The joint plant of every leg, drawn from the run seed (stream "plant-draw", per leg/joint).
pub fn build_plants(plant: &PlantConfig, run: &RunParams) -> Result<Vec<TruePlant>, FieldError> {
    let preset = plant.preset()?;
    let mut out = Vec::with_capacity(run.legs * run.joints_per_leg);
    for leg in 0..run.legs {
        for j in 0..run.joints_per_leg {
            let mut rng = stream_rng(run.seed, PLANT_DRAW_STREAM, leg as u32, j as u32);
            let p = if plant.uncertainty == crate::config::UncertaintyKind::ParametricCorners {
                TruePlant::from_model(plant.parametric_corner(leg)?, preset.u_max_v)
            } else {
                TruePlant::from_spec(&preset, &plant.spec_for(leg), &mut rng)
            }
            .map_err(|e| field_error("plant.uncertainty", e.to_string()))?;
            out.push(p);
        }
    }
    Ok(out)
}

/// The plant's physics: independent joints, or the rapier robot.
pub type AnyBody = dyn crate::bank::PlantBody + Send;

/// The lockstep of a run: its physics, noise streams and timeline, from the validated
/// configuration.
pub fn build_lockstep(
    plant: &PlantConfig,
    run: &RunParams,
) -> Result<Lockstep<AnyBody>, FieldError> {
    plant.validate()?;
    let period_ns = (plant.step_period_s * 1e9).round() as u64;
    let (bank, offsets, reset): (Box<AnyBody>, Vec<u64>, bool) = if plant.is_robot() {
        let preset = plant.preset()?;
        let mut body = crate::robot::RobotBody::new(&plant.robot_params(), &preset, run.seed)
            .map_err(|e| field_error("plant.robot", e.to_string()))?;
        body.enable_frames(run.frames_hz);
        let offsets = crate::robot::gait::phase_offsets(plant.gait, run.legs)
            .iter()
            .map(|f| (f * period_ns as f64).round() as u64)
            .collect();
        // Robot legs are never teleported back to rest: (3.8) does not apply.
        (Box::new(body), offsets, false)
    } else {
        let plants = build_plants(plant, run)?;
        let bank = JointBank::new(run.legs, run.joints_per_leg, plants);
        (
            Box::new(bank),
            vec![0; run.legs],
            plant.reset_each_iteration,
        )
    };
    let (spec, scale) = match (plant.noise_model, plant.sensor_circuit) {
        (NoiseModel::Circuit, Some(c)) => (
            NoiseSpec::Sigma(1.0),
            NoiseScale::Circuit {
                vn_op_v_per_rthz: c.vn_op_v_per_rthz,
                sensitivity_v_per_unit: c.sensitivity_v_per_unit,
            },
        ),
        _ if plant.noise_sigma > 0.0 => (NoiseSpec::Sigma(plant.noise_sigma), NoiseScale::Fixed),
        _ => (NoiseSpec::None, NoiseScale::Fixed),
    };
    let noise = (0..run.legs * run.joints_per_leg)
        .map(|i| {
            let (leg, j) = (i / run.joints_per_leg, i % run.joints_per_leg);
            SensorNoise::new(run.seed, leg as u32, j as u32, spec)
        })
        .collect();
    let timeline = Timeline {
        iterations: plant.iterations,
        period_ns,
        leg_offset_ns: offsets,
        reset_each_iteration: reset,
        truth_probe_ns: plant.truth_probe_s.map(|s| (s * 1e9).round() as u64),
        disturbances: plant.disturbances.clone(),
    };
    Ok(
        Lockstep::new(bank, noise, timeline, run.wait, run.timeout())
            .with_noise_scale(scale)
            .with_pacing(run.realtime),
    )
}
