//! Builds the plant of a run from its configuration, and writes what the plant knows.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use ipc_types::run::RunParams;
use serde::{Deserialize, Serialize};

use crate::bank::JointBank;
use crate::barrier::{Lockstep, PlantReport, Timeline};
use crate::config::{NoiseModel, PlantConfig};
use crate::fields::{FieldError, field_error};
use crate::truth::Truth;
use models::joint::TruePlant;
use models::noise::NoiseScale;
use models::noise::{NoiseSpec, SensorNoise};
use models::seed::{PLANT_DRAW_STREAM, stream_rng};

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
pub type AnyBody = Box<dyn crate::bank::PlantBody + Send>;

pub fn build_lockstep(
    plant: &PlantConfig,
    run: &RunParams,
) -> Result<Lockstep<AnyBody>, FieldError> {
    plant.validate()?;
    let period_ns = (plant.step_period_s * 1e9).round() as u64;
    let (bank, offsets, reset): (AnyBody, Vec<u64>, bool) = if plant.is_robot() {
        let preset = plant.preset()?;
        let body = crate::robot::RobotBody::new(&plant.robot_params(), &preset, run.seed)
            .map_err(|e| field_error("plant.robot", e.to_string()))?;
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

/// The plant's part of `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantSummary {
    pub sim_time_s: f64,
    /// Iteration period (s).
    #[serde(default)]
    pub step_period_s: f64,
    /// Wall time of the plant's rendezvous loop (s), and physics steps taken (robot).
    #[serde(default)]
    pub loop_wall_s: f64,
    #[serde(default)]
    pub physics_steps: Option<u64>,
    /// Paced mode (`--realtime`): overruns and lag; None when not paced.
    #[serde(default)]
    pub realtime: Option<crate::pacer::PacingReport>,
    pub rendezvous_count: u64,
    pub trajectory_hash: String,
    pub messages: BTreeMap<String, u64>,
    pub ipc_round_trip_us: RoundTrip,
    pub edges: usize,
    pub samples: usize,
    /// Per leg: iterations completed and final noise-free outputs sampled.
    pub legs: Vec<PlantLeg>,
    /// Disturbances as applied: (rendezvous time s, kind).
    #[serde(default)]
    pub disturbances: Vec<(f64, String)>,
    /// Robot runs: the body's motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<BodyMotion>,
}

/// How the robot body moved (from its pose at every rendezvous).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BodyMotion {
    pub mass_kg: f64,
    pub start_m: [f64; 3],
    pub end_m: [f64; 3],
    /// Horizontal (x–z) displacement, m.
    pub distance_m: f64,
    /// Displacement along the body's initial long axis (x), m: forward is positive.
    pub forward_m: f64,
    /// Change of heading (yaw about the vertical y axis), degrees.
    pub heading_drift_deg: f64,
    /// Height change of the body centre, m.
    pub height_change_m: f64,
}

/// An angle difference in (−180, 180] degrees.
fn wrap_deg(d: f64) -> f64 {
    let w = d.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

fn yaw_deg(q: &[f64]) -> f64 {
    // Rotation about y of the quaternion [x, y, z, w].
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    (2.0 * (w * y + x * z))
        .atan2(1.0 - 2.0 * (y * y + x * x))
        .to_degrees()
}

fn body_motion(t: &Truth, mass_kg: Option<f64>) -> Option<BodyMotion> {
    let (first, last) = (t.body.first()?, t.body.last()?);
    let (a, b) = (&first.1, &last.1);
    let (dx, dz) = (b[0] - a[0], b[2] - a[2]);
    Some(BodyMotion {
        mass_kg: mass_kg.unwrap_or(f64::NAN),
        start_m: [a[0], a[1], a[2]],
        end_m: [b[0], b[1], b[2]],
        distance_m: dx.hypot(dz),
        forward_m: dx,
        heading_drift_deg: wrap_deg(yaw_deg(&b[3..7]) - yaw_deg(&a[3..7])),
        height_change_m: b[1] - a[1],
    })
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
    /// Start of the leg's first iteration (s); iteration k starts `(k − 1)·step_period_s`
    /// later.
    #[serde(default)]
    pub first_start_s: f64,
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
            first_start_s: r.leg_offset_ns.get(l).copied().unwrap_or(0) as f64 * 1e-9,
        })
        .collect();
    PlantSummary {
        sim_time_s: r.sim_time_ns as f64 * 1e-9,
        step_period_s: r.period_ns as f64 * 1e-9,
        loop_wall_s: r.loop_wall_ns as f64 * 1e-9,
        physics_steps: r.physics_steps,
        realtime: r.pacing,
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
        body: body_motion(&r.truth, r.mass_kg),
        disturbances: r
            .truth
            .disturbances
            .iter()
            .map(|(t, d)| (*t as f64 * 1e-9, d.kind().to_owned()))
            .collect(),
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
    if !t.disturbances.is_empty() {
        // The event log: what was applied at which rendezvous (replayable as a schedule).
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("events.csv"))?);
        writeln!(f, "{}", crate::disturbance::csv::HEADER)?;
        for (t, d) in &t.disturbances {
            crate::disturbance::csv::write_row(&mut f, *t, d)?;
        }
        f.flush()?;
    }
    if !t.body.is_empty() {
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("body.csv"))?);
        writeln!(f, "time_s,x_m,y_m,z_m,qx,qy,qz,qw,vx_m_s,vy_m_s,vz_m_s")?;
        for (t_ns, s) in &t.body {
            let cells: Vec<String> = s.iter().map(|v| format!("{v:.9e}")).collect();
            writeln!(f, "{:.9},{}", *t_ns as f64 * 1e-9, cells.join(","))?;
        }
        f.flush()?;
    }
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
