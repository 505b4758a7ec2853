//! Energy ledger in simulation time, per leg × joint × component: this module does the
//! accounting (what each event costs, and when); `report` builds the `power.csv` rows and the
//! `power` report of `summary.json` from it.
//!
//! Internally everything is SI (J, W, s). The [`PowerReport`] (the `power` section of
//! `summary.json`) is in µW and µJ, as its field names say; [`PowerRow`] stays in J and W.
//!
//! Bookkeeping (who is charged what, and when):
//! - [`Ledger::on_edge`]: one level change of the switching drive costs the actuator
//!   [`switch_energy_j`] (default ½·C·V², Tables 5.1/5.2) and the drive E_switch ((2.17)).
//!   A repeated level is not a switch: it costs nothing and is counted in `ignored_edges`.
//! - [`Ledger::on_analog`]: the amplifier of that joint (one per joint, Figure 2.3) draws the
//!   (2.4) quiescent power 2·V_s·I_q continuously from the joint's first `on_analog` to the end.
//!   Actuator: by default (2.1a) as an energy rate C·u(t)²/(2·T_act) over the held voltage
//!   (integrating to (2.1a) per motion period); or ½·C·ΔV² per step ([`AnalogActuatorModel`]).
//! - [`Ledger::on_sample`]: one sample runs the sensing circuit for one sample period:
//!   P_sen(T_s)·T_s, charged at the sample instant. Sensing is counted only while a controller
//!   samples.
//! - Continuous terms (quiescent power, the held (2.1a) segment) are evaluated at the time
//!   asked for, so energies never decrease as time and events advance.
//! - Events with an unknown leg/joint, a non-finite value, or a time earlier than that joint's
//!   (or leg's) previous analog update (iteration end) are dropped and counted in
//!   `rejected_events`; the ledger never panics.

mod report;
#[cfg(test)]
mod tests;

pub use report::{BatteryReport, Components, LegPower, PowerReport, PowerRow};

use serde::{Deserialize, Serialize};

use crate::config::PowerConfig;
use models::power::actuator::{AnalogActuatorModel, step_energy_j, switch_energy_j};
use models::power::sensing::SensingModel;

/// An energy consumer; `Total` appears only in reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    Actuator,
    Driving,
    Sensing,
    Total,
}

impl Component {
    /// The three charged components, in storage order.
    pub const PARTS: [Component; 3] = [Component::Actuator, Component::Driving, Component::Sensing];
    /// The parts and the total, in report order.
    pub const ALL: [Component; 4] = [
        Component::Actuator,
        Component::Driving,
        Component::Sensing,
        Component::Total,
    ];

    /// Lower-case name as used in CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Component::Actuator => "actuator",
            Component::Driving => "driving",
            Component::Sensing => "sensing",
            Component::Total => "total",
        }
    }
}

const A: usize = 0;
const D: usize = 1;
const S: usize = 2;

/// Event counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Switches charged.
    pub edges: u64,
    pub samples: u64,
    pub analog_updates: u64,
    /// `on_edge` calls that repeated the current level (not charged).
    pub ignored_edges: u64,
    /// Events dropped as invalid (see the module doc).
    pub rejected_events: u64,
}

#[derive(Debug, Clone, Copy)]
struct Analog {
    t_first: f64,
    t_last: f64,
    volts: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Joint {
    energy: [f64; 3],
    level_on: bool,
    analog: Option<Analog>,
}

/// Per leg: when its last iteration closed (the energy at each iteration end goes to
/// `power.csv` through [`Ledger::snapshot`], not into memory).
#[derive(Debug, Clone, Copy)]
struct Leg {
    last_iteration_s: f64,
}

/// Energy ledger; see the module doc for what each event costs.
#[derive(Debug, Clone)]
pub struct Ledger {
    cfg: PowerConfig,
    joints_per_leg: usize,
    e_act_switch_j: f64,
    p_quiescent_w: f64,
    /// (2.1a) energy rate per V², W/V²: C/(2·T_act).
    analog_rate_w_per_v2: f64,
    sensing: SensingModel,
    joints: Vec<Joint>,
    legs: Vec<Leg>,
    counts: Counts,
}

impl Ledger {
    /// A ledger for `legs` × `joints_per_leg` joints. `cfg` should have passed
    /// [`PowerConfig::validate`]; nothing here panics if it did not.
    pub fn new(cfg: PowerConfig, legs: usize, joints_per_leg: usize) -> Self {
        Self {
            e_act_switch_j: switch_energy_j(
                cfg.actuator_model,
                cfg.actuator_capacitance_f,
                cfg.drive_voltage_v,
            ),
            p_quiescent_w: cfg.analog.quiescent_power_w(),
            analog_rate_w_per_v2: cfg.actuator_capacitance_f / (2.0 * cfg.analog_motion_period_s),
            sensing: cfg.sensing_model(),
            joints: vec![Joint::default(); legs * joints_per_leg],
            legs: vec![
                Leg {
                    last_iteration_s: f64::NEG_INFINITY,
                };
                legs
            ],
            counts: Counts::default(),
            joints_per_leg,
            cfg,
        }
    }

    /// The configuration this ledger charges with.
    pub fn config(&self) -> &PowerConfig {
        &self.cfg
    }

    /// Event counts so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    fn joint_index(&mut self, leg: usize, joint: usize, time_s: f64) -> Option<usize> {
        if leg < self.legs.len() && joint < self.joints_per_leg && time_s.is_finite() {
            Some(leg * self.joints_per_leg + joint)
        } else {
            self.counts.rejected_events += 1;
            None
        }
    }

    /// One call per switching-drive level change of (`leg`, `joint`) at `time_s` (s) to level
    /// `level_on`. Joints start off. Charges actuator [`switch_energy_j`] and driving E_switch.
    pub fn on_edge(&mut self, leg: usize, joint: usize, time_s: f64, level_on: bool) {
        let Some(i) = self.joint_index(leg, joint, time_s) else {
            return;
        };
        let j = &mut self.joints[i];
        if j.level_on == level_on {
            self.counts.ignored_edges += 1;
            return;
        }
        j.level_on = level_on;
        j.energy[A] += self.e_act_switch_j;
        j.energy[D] += self.cfg.e_switch_j;
        self.counts.edges += 1;
    }

    /// The analog drive of (`leg`, `joint`) holds `volts` (V) from `time_s` (s) until the next
    /// call for that joint (0 V before the first). See the module doc for the charges.
    pub fn on_analog(&mut self, leg: usize, joint: usize, time_s: f64, volts: f64) {
        let Some(i) = self.joint_index(leg, joint, time_s) else {
            return;
        };
        let (c, rate, model) = (
            self.cfg.actuator_capacitance_f,
            self.analog_rate_w_per_v2,
            self.cfg.analog_actuator_model,
        );
        let j = &mut self.joints[i];
        let prev = j.analog.unwrap_or(Analog {
            t_first: time_s,
            t_last: time_s,
            volts: 0.0,
        });
        if !volts.is_finite() || time_s < prev.t_last {
            self.counts.rejected_events += 1;
            return;
        }
        j.energy[A] += match model {
            AnalogActuatorModel::Eq2_1a => rate * prev.volts * prev.volts * (time_s - prev.t_last),
            AnalogActuatorModel::StepCharge => step_energy_j(c, volts - prev.volts),
        };
        j.analog = Some(Analog {
            t_first: prev.t_first,
            t_last: time_s,
            volts,
        });
        self.counts.analog_updates += 1;
    }

    /// One sensor sample of (`leg`, `joint`) at `time_s` (s) by a controller sampling with
    /// period `sample_period_s` (s): charges P_sen(T_s)·T_s ((2.31) or §6.1.1).
    pub fn on_sample(&mut self, leg: usize, joint: usize, time_s: f64, sample_period_s: f64) {
        let Some(i) = self.joint_index(leg, joint, time_s) else {
            return;
        };
        if !(sample_period_s.is_finite() && sample_period_s > 0.0) {
            self.counts.rejected_events += 1;
            return;
        }
        self.joints[i].energy[S] += self.sensing.sample_energy_j(sample_period_s);
        self.counts.samples += 1;
    }

    /// Closes iteration `iteration` of `leg` at `time_s` (s); the energies at that time are
    /// [`Ledger::snapshot`]'s (`power.csv`). Times must not decrease per leg.
    pub fn on_iteration_end(&mut self, leg: usize, _iteration: u64, time_s: f64) {
        if leg >= self.legs.len() || !time_s.is_finite() || time_s < self.legs[leg].last_iteration_s
        {
            self.counts.rejected_events += 1;
            return;
        }
        self.legs[leg].last_iteration_s = time_s;
    }

    /// Joint energy (J) per part at `time_s`, including the continuous analog terms.
    fn joint_energy_j(&self, j: &Joint, time_s: f64) -> [f64; 3] {
        let mut e = j.energy;
        if let Some(a) = j.analog {
            e[D] += self.p_quiescent_w * (time_s - a.t_first).max(0.0);
            if self.cfg.analog_actuator_model == AnalogActuatorModel::Eq2_1a {
                e[A] +=
                    self.analog_rate_w_per_v2 * a.volts * a.volts * (time_s - a.t_last).max(0.0);
            }
        }
        e
    }

    fn leg_energy_j(&self, leg: usize, time_s: f64) -> [f64; 3] {
        let joints = &self.joints[leg * self.joints_per_leg..(leg + 1) * self.joints_per_leg];
        joints.iter().fold([0.0; 3], |mut acc, j| {
            let e = self.joint_energy_j(j, time_s);
            (0..3).for_each(|k| acc[k] += e[k]);
            acc
        })
    }
}
