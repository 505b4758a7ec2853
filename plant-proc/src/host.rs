//! Builds the plant of a run from its configuration, and writes what the plant knows.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use ipc_types::run::RunParams;
use serde::{Deserialize, Serialize};

use crate::bank::JointBank;
use crate::barrier::{Lockstep, NoiseScale, PlantReport, Timeline};
use crate::config::{FieldError, NoiseModel, PlantConfig, field_error};
use crate::joint::TruePlant;
use crate::sensing::{NoiseSpec, SensorNoise, stream_rng};
use crate::truth::Truth;

/// What the plant process is started with.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantHost {
    pub plant: PlantConfig,
    pub run: RunParams,
}

/// The joint plant of every leg, drawn from the run seed (stream "plant-draw", per leg/joint).
pub fn build_plants(plant: &PlantConfig, run: &RunParams) -> Result<Vec<TruePlant>, FieldError> {
    let preset = plant.preset()?;
    let mut out = Vec::with_capacity(run.legs * run.joints_per_leg);
    for leg in 0..run.legs {
        for j in 0..run.joints_per_leg {
            let mut rng = stream_rng(run.seed, "plant-draw", leg as u32, j as u32);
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

pub fn build_lockstep(
    plant: &PlantConfig,
    run: &RunParams,
) -> Result<Lockstep<JointBank>, FieldError> {
    plant.validate()?;
    let plants = build_plants(plant, run)?;
    let bank = JointBank::new(run.legs, run.joints_per_leg, plants);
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
        period_ns: (plant.step_period_s * 1e9).round() as u64,
        leg_offset_ns: vec![0; run.legs],
        reset_each_iteration: plant.reset_each_iteration,
        truth_probe_ns: plant.truth_probe_s.map(|s| (s * 1e9).round() as u64),
    };
    Ok(
        Lockstep::new(bank, noise, timeline, run.wait_mode(), run.timeout())
            .with_noise_scale(scale),
    )
}

/// The plant's part of `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantSummary {
    pub sim_time_s: f64,
    pub rendezvous_count: u64,
    pub trajectory_hash: String,
    pub messages: BTreeMap<String, u64>,
    pub ipc_round_trip_us: RoundTrip,
    pub edges: usize,
    pub samples: usize,
    /// Per leg: iterations completed and final noise-free outputs sampled.
    pub legs: Vec<PlantLeg>,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct RoundTrip {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantLeg {
    pub leg: usize,
    pub iterations: u64,
    pub edges: usize,
    pub samples: usize,
    /// Ground-truth probe of the last iteration (joint outputs), if the scenario asked.
    pub truth_final: Option<Vec<f64>>,
}

pub fn summarize(r: &PlantReport, legs: usize) -> PlantSummary {
    let h = &r.round_trip_ns;
    let us = |q: f64| h.value_at_quantile(q) as f64 / 1e3;
    let per_leg = (0..legs)
        .map(|l| PlantLeg {
            leg: l,
            iterations: r
                .truth
                .iteration_ends
                .iter()
                .filter(|e| e.0 as usize == l)
                .count() as u64,
            edges: r.truth.edges.iter().filter(|e| e.leg as usize == l).count(),
            samples: r
                .truth
                .samples
                .iter()
                .filter(|e| e.leg as usize == l)
                .count(),
            truth_final: r
                .truth
                .probes
                .iter()
                .rev()
                .find(|p| p.0 as usize == l)
                .map(|p| p.3.clone()),
        })
        .collect();
    PlantSummary {
        sim_time_s: r.sim_time_ns as f64 * 1e-9,
        rendezvous_count: r.rendezvous,
        trajectory_hash: ipc_types::hash::hex(r.trajectory_hash.0, r.trajectory_hash.1),
        messages: r.messages.clone(),
        ipc_round_trip_us: RoundTrip {
            p50: us(0.5),
            p99: us(0.99),
            p999: us(0.999),
            max: h.max() as f64 / 1e3,
        },
        edges: r.truth.edges.len(),
        samples: r.truth.samples.len(),
        legs: per_leg,
    }
}

/// Writes `edges.csv`, `analog.csv` and `samples.csv`: the truth the monitor was sent.
pub fn write_truth(dir: &Path, t: &Truth) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("edges.csv"))?);
    writeln!(f, "time_s,leg,joint,level")?;
    for e in &t.edges {
        writeln!(
            f,
            "{:.12e},{},{},{}",
            e.time_s,
            e.leg,
            e.joint,
            u8::from(e.on)
        )?;
    }
    f.flush()?;
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("analog.csv"))?);
    writeln!(f, "time_s,leg,joint,volts")?;
    for a in &t.analog {
        writeln!(
            f,
            "{:.12e},{},{},{:.12e}",
            a.time_s, a.leg, a.joint, a.volts
        )?;
    }
    f.flush()?;
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("samples.csv"))?);
    writeln!(f, "time_s,leg,joint,period_s,truth,measured")?;
    for s in &t.samples {
        writeln!(
            f,
            "{:.12e},{},{},{:.12e},{:.12e},{:.12e}",
            s.t_ns as f64 * 1e-9,
            s.leg,
            s.joint,
            s.period_s,
            s.truth,
            s.measured
        )?;
    }
    f.flush()?;
    if t.probes.is_empty() {
        return Ok(());
    }
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("truth.csv"))?);
    writeln!(f, "time_s,leg,iteration,joint,truth")?;
    for (leg, it, t_ns, ys) in &t.probes {
        for (j, y) in ys.iter().enumerate() {
            writeln!(f, "{:.12e},{leg},{it},{j},{y:.12e}", *t_ns as f64 * 1e-9)?;
        }
    }
    f.flush()
}
