//! The plant's part of `summary.json` (`plant.json`): [`PlantSummary`], made from the
//! lockstep's [`PlantReport`] by [`summarize`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::report::PlantReport;
use crate::truth::TruthTally;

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
    /// The plant process's peak resident memory, KiB (set by [`crate::serve`]).
    #[serde(default)]
    pub peak_rss_kib: Option<u64>,
}

/// ∫ m(t)·|v_h(t)| dt over the body's records at every rendezvous (kg·m), |v_h| the body
/// centre's horizontal (x–z) speed: the mass-weighted path the cost of transport divides
/// by. The mass changes only at a rendezvous (a payload is applied there), so between two
/// records it is the earlier one's; the speed is taken linear between them (trapezoid).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MassPath {
    last: Option<(u64, f64, f64)>,
    kg_m: f64,
}

impl MassPath {
    /// The record of rendezvous `t_ns`: the mass then (kg) and the horizontal speed (m/s).
    pub fn record(&mut self, t_ns: u64, mass_kg: f64, speed_m_s: f64) {
        if let Some((t0, m0, v0)) = self.last {
            let dt_s = t_ns.saturating_sub(t0) as f64 / 1e9;
            self.kg_m += m0 * 0.5 * (v0 + speed_m_s) * dt_s;
        }
        self.last = Some((t_ns, mass_kg, speed_m_s));
    }

    /// The integral so far (kg·m).
    pub fn kg_m(&self) -> f64 {
        self.kg_m
    }
}

/// How the robot body moved (from its pose at every rendezvous).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BodyMotion {
    /// Mass moved at the end of the run (body, legs, payload), kg.
    pub mass_kg: f64,
    /// ∫ m(t)·|v_h(t)| dt over the run ([`MassPath`]), kg·m.
    #[serde(default)]
    pub mass_path_kg_m: f64,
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

fn body_motion(t: &TruthTally, mass_kg: Option<f64>) -> Option<BodyMotion> {
    let (a, b) = (t.body_first.as_ref()?, t.body_last.as_ref()?);
    let (dx, dz) = (b[0] - a[0], b[2] - a[2]);
    Some(BodyMotion {
        mass_kg: mass_kg.unwrap_or(f64::NAN),
        mass_path_kg_m: t.mass_path.kg_m(),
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

/// Integer nanoseconds as seconds, the nearest double to the exact quotient: a scenario's
/// 0.6 s reads back as 0.6 (`× 1e-9` rounds twice and gives 0.6000000000000001).
pub fn seconds(ns: u64) -> f64 {
    ns as f64 / 1e9
}

pub fn summarize(r: &PlantReport, legs: usize) -> PlantSummary {
    let h = &r.round_trip_ns;
    let us = |q: f64| h.value_at_quantile(q) as f64 / 1e3;
    let t = &r.tally;
    let per_leg = (0..legs)
        .map(|l| {
            let tl = t.legs.get(l).copied().unwrap_or_default();
            PlantLeg {
                leg: l,
                iterations: tl.iterations,
                edges: tl.edges as usize,
                samples: tl.samples as usize,
                truth_final: tl.last_probe.map(|p| p.outputs().to_vec()),
                first_start_s: seconds(r.leg_offset_ns.get(l).copied().unwrap_or(0)),
            }
        })
        .collect();
    PlantSummary {
        sim_time_s: seconds(r.sim_time_ns),
        step_period_s: seconds(r.period_ns),
        loop_wall_s: seconds(r.loop_wall_ns),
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
        edges: t.edges as usize,
        samples: t.samples as usize,
        legs: per_leg,
        body: body_motion(t, r.mass_kg),
        peak_rss_kib: None,
        disturbances: (t.disturbances.iter())
            .map(|(t, kind)| (seconds(*t), (*kind).to_owned()))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25: `t_s` of a disturbance at a scenario's 0.6 s printed 0.6000000000000001.
    #[test]
    fn whole_nanoseconds_read_back_as_the_seconds_written() {
        for (ns, text) in [
            (600_000_000, "0.6"),
            (700_000_000, "0.7"),
            (2_300_000_000, "2.3"),
            (1, "1e-9"),
            (3_000_000_000, "3.0"),
        ] {
            assert_eq!(serde_json::to_string(&seconds(ns)).unwrap(), text);
        }
        assert_ne!(600_000_000_f64 * 1e-9, 0.6);
        // Every whole µs up to 10 s prints as written.
        for us in (0..10_000_000u64).step_by(997) {
            let t = seconds(us * 1000);
            assert_eq!(t, format!("{}e-6", us).parse::<f64>().unwrap(), "{us} µs");
        }
    }
}
