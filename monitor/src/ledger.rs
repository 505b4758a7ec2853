//! Energy ledger in simulation time, per leg × joint × component.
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

use serde::{Deserialize, Serialize};

use crate::config::PowerConfig;
use models::power::actuator::{AnalogActuatorModel, step_energy_j, switch_energy_j};
use models::power::battery;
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

/// One row of the `power.csv` time series: cumulative energy of one leg's component up to
/// `time_s`, and the average power over [0, time_s].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerRow {
    /// Simulation time, s.
    pub time_s: f64,
    pub leg: usize,
    pub component: Component,
    /// Cumulative energy, J.
    pub energy_j: f64,
    /// energy_j / time_s, W (0 at time 0).
    pub avg_power_w: f64,
}

/// Values per component; µW or µJ depending on the field holding it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Components {
    pub actuator: f64,
    pub driving: f64,
    pub sensing: f64,
    pub total: f64,
}

impl Components {
    fn from_parts(e: [f64; 3], scale: f64) -> Self {
        Self {
            actuator: e[A] * scale,
            driving: e[D] * scale,
            sensing: e[S] * scale,
            total: (e[A] + e[D] + e[S]) * scale,
        }
    }
}

/// A leg's cumulative energy at the end of one iteration, µJ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationEnergy {
    pub iteration: u64,
    /// Simulation time of the iteration end, s.
    pub time_s: f64,
    pub total: f64,
    pub actuator: f64,
    pub driving: f64,
    pub sensing: f64,
}

/// Per-leg part of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegPower {
    pub leg: usize,
    /// Average power over the run, µW.
    pub components_uw: Components,
    /// Energy over the run, µJ.
    pub energy_uj: Components,
    /// Cumulative energy at each iteration end (µJ), non-decreasing.
    pub energy_through_iteration_uj: Vec<IterationEnergy>,
}

/// Budget and battery check of the whole robot (all legs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatteryReport {
    /// µW.
    pub budget_uw: f64,
    /// J.
    pub battery_j: f64,
    /// µW.
    pub average_power_uw: f64,
    /// budget − average power, µW.
    pub margin_uw: f64,
    pub within_budget: bool,
    /// battery / average power, s; null when nothing consumed power.
    pub projected_runtime_s: Option<f64>,
}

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

/// The `power` section of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PowerReport {
    /// s.
    pub sim_time_s: f64,
    /// Average power of all legs, µW.
    pub components_uw: Components,
    /// Energy of all legs, µJ.
    pub energy_uj: Components,
    pub legs: Vec<LegPower>,
    pub battery: BatteryReport,
    pub counts: Counts,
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

#[derive(Debug, Clone)]
struct Leg {
    last_iteration_s: f64,
    through: Vec<(u64, f64, [f64; 3])>,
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
                    through: Vec::new()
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

    /// Closes iteration `iteration` of `leg` at `time_s` (s): records the leg's cumulative
    /// energy at that time. Times must not decrease per leg.
    pub fn on_iteration_end(&mut self, leg: usize, iteration: u64, time_s: f64) {
        if leg >= self.legs.len() || !time_s.is_finite() || time_s < self.legs[leg].last_iteration_s
        {
            self.counts.rejected_events += 1;
            return;
        }
        let e = self.leg_energy_j(leg, time_s);
        let l = &mut self.legs[leg];
        l.last_iteration_s = time_s;
        l.through.push((iteration, time_s, e));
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

    /// Rows for `power.csv` at `time_s` (s): per leg, the three parts and the total.
    pub fn snapshot(&self, time_s: f64) -> Vec<PowerRow> {
        let mut rows = Vec::with_capacity(self.legs.len() * 4);
        for leg in 0..self.legs.len() {
            let e = self.leg_energy_j(leg, time_s);
            for (component, energy_j) in
                Component::ALL
                    .into_iter()
                    .zip([e[A], e[D], e[S], e[A] + e[D] + e[S]])
            {
                let avg_power_w = if time_s > 0.0 { energy_j / time_s } else { 0.0 };
                rows.push(PowerRow {
                    time_s,
                    leg,
                    component,
                    energy_j,
                    avg_power_w,
                });
            }
        }
        rows
    }

    /// The report at the end of the run, `end_time_s` (s).
    pub fn finish(&self, end_time_s: f64) -> PowerReport {
        let per_s = if end_time_s > 0.0 {
            1.0 / end_time_s
        } else {
            0.0
        };
        let mut all = [0.0; 3];
        let legs = (0..self.legs.len())
            .map(|leg| {
                let e = self.leg_energy_j(leg, end_time_s);
                (0..3).for_each(|k| all[k] += e[k]);
                let through = self.legs[leg]
                    .through
                    .iter()
                    .map(|&(iteration, time_s, e)| {
                        let c = Components::from_parts(e, 1e6);
                        IterationEnergy {
                            iteration,
                            time_s,
                            total: c.total,
                            actuator: c.actuator,
                            driving: c.driving,
                            sensing: c.sensing,
                        }
                    });
                LegPower {
                    leg,
                    components_uw: Components::from_parts(e, 1e6 * per_s),
                    energy_uj: Components::from_parts(e, 1e6),
                    energy_through_iteration_uj: through.collect(),
                }
            })
            .collect();
        let avg_w = (all[A] + all[D] + all[S]) * per_s;
        let b = battery::check(avg_w, self.cfg.budget_w, self.cfg.battery_j);
        PowerReport {
            sim_time_s: end_time_s,
            components_uw: Components::from_parts(all, 1e6 * per_s),
            energy_uj: Components::from_parts(all, 1e6),
            legs,
            battery: BatteryReport {
                budget_uw: b.budget_w * 1e6,
                battery_j: b.battery_j,
                average_power_uw: b.average_power_w * 1e6,
                margin_uw: b.margin_w * 1e6,
                within_budget: b.within_budget,
                projected_runtime_s: b.projected_runtime_s,
            },
            counts: self.counts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SensingKind;

    const C: f64 = 1e-9;
    const V: f64 = 20.0;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    /// `switches` evenly spaced level changes per iteration at `rate` iterations/s for `secs`.
    fn drive_switches(switches: u32, rate: f64, secs: f64) -> PowerReport {
        let mut l = Ledger::new(PowerConfig::default(), 1, 1);
        let (period, n_iter) = (1.0 / rate, (secs * rate).round() as u64);
        let mut on = false;
        for k in 0..n_iter {
            for s in 0..switches {
                on = !on;
                l.on_edge(
                    0,
                    0,
                    k as f64 * period + (s as f64 + 0.5) * period / switches as f64,
                    on,
                );
            }
            l.on_iteration_end(0, k + 1, (k + 1) as f64 * period);
        }
        l.finish(secs)
    }

    #[test]
    fn table_5_1_pwm_500_switches() {
        let r = drive_switches(500, 5.0, 4.0);
        let f_d = 500.0 * 5.0;
        assert!(rel(r.components_uw.actuator, 0.5 * C * V * V * f_d * 1e6) < 1e-9);
        assert!(rel(r.components_uw.driving, 0.15e-6 * f_d * 1e6) < 1e-9);
        assert!(
            rel(r.components_uw.actuator, 500.0) < 1e-9,
            "{}",
            r.components_uw.actuator
        );
        assert!(
            rel(r.components_uw.driving, 375.0) < 1e-9,
            "{}",
            r.components_uw.driving
        );
        assert_eq!(r.counts.edges, 500 * 20);
        assert_eq!(r.components_uw.sensing, 0.0);
    }

    #[test]
    fn table_5_1_ha_15_switches() {
        let r = drive_switches(15, 5.0, 4.0);
        assert!(
            rel(r.components_uw.actuator, 15.0) < 1e-9,
            "{}",
            r.components_uw.actuator
        );
        assert!(
            rel(r.components_uw.driving, 11.25) < 1e-9,
            "{}",
            r.components_uw.driving
        );
    }

    #[test]
    fn eq2_1b_doubles_actuator_and_repeats_are_free() {
        let cfg = PowerConfig {
            actuator_model: models::power::actuator::ActuatorSwitchingModel::Eq2_1b,
            ..Default::default()
        };
        let mut l = Ledger::new(cfg, 1, 1);
        l.on_edge(0, 0, 0.1, true);
        l.on_edge(0, 0, 0.2, true); // not a switch
        l.on_edge(0, 0, 0.3, false);
        let r = l.finish(1.0);
        assert!(rel(r.energy_uj.actuator, 2.0 * C * V * V * 1e6) < 1e-12);
        assert_eq!((r.counts.edges, r.counts.ignored_edges), (2, 1));
    }

    #[test]
    fn sensing_through_ledger_matches_chapter5() {
        for (ts, uw) in [(1e-3, 2400.0), (2e-3, 1600.0), (6.7e-3, 1100.0)] {
            let mut l = Ledger::new(PowerConfig::default(), 1, 1);
            let n = 1000;
            (0..n).for_each(|k| l.on_sample(0, 0, k as f64 * ts, ts));
            let r = l.finish(n as f64 * ts);
            let expected = (15.0 * 47.6e-6 + 1.6e-6 / ts + 1.06e-4) * 1e6;
            assert!(rel(r.components_uw.sensing, expected) < 1e-9);
            assert!(
                rel(r.components_uw.sensing, uw) < 0.05,
                "Ts {ts}: {}",
                r.components_uw.sensing
            );
        }
        let cfg = PowerConfig {
            sensing: SensingKind::StateOfTheArt,
            ..Default::default()
        };
        let mut l = Ledger::new(cfg, 1, 1);
        (0..1000).for_each(|k| l.on_sample(0, 0, k as f64 * 1e-3, 1e-3));
        assert!(
            rel(
                l.finish(1.0).components_uw.sensing,
                1.6 * 1000f64.powf(0.65)
            ) < 1e-9
        );
    }

    #[test]
    fn analog_dc_hold_gives_400_uw_driving() {
        let mut l = Ledger::new(PowerConfig::default(), 1, 2);
        l.on_analog(0, 0, 2.0, V);
        let r = l.finish(12.0);
        // (2.4) 2·20 V·10 µA for 10 s of 12; (2.1a) C·V²/(2·1 s) for 10 s.
        assert!(rel(r.energy_uj.driving, 2.0 * 20.0 * 10e-6 * 10.0 * 1e6) < 1e-12);
        assert!(rel(r.energy_uj.actuator, C * V * V / 2.0 * 10.0 * 1e6) < 1e-12);
        let mut l = Ledger::new(PowerConfig::default(), 1, 2);
        l.on_analog(0, 0, 0.0, V);
        let r = l.finish(10.0);
        assert!(
            rel(r.components_uw.driving, 400.0) < 1e-9,
            "{}",
            r.components_uw.driving
        );
        assert!(
            rel(r.components_uw.actuator, 0.2) < 1e-9,
            "{}",
            r.components_uw.actuator
        );
    }

    #[test]
    fn analog_eq2_1a_integrates_the_history() {
        let mut l = Ledger::new(PowerConfig::default(), 1, 1);
        l.on_analog(0, 0, 0.0, 10.0);
        l.on_analog(0, 0, 0.5, 20.0);
        l.on_analog(0, 0, 0.75, 0.0);
        let e = l.finish(1.0).energy_uj.actuator;
        let integral = 100.0 * 0.5 + 400.0 * 0.25;
        assert!(rel(e, C / 2.0 * integral * 1e6) < 1e-12);
    }

    #[test]
    fn analog_step_charge_square_wave_equals_switching() {
        let cfg = PowerConfig {
            analog_actuator_model: AnalogActuatorModel::StepCharge,
            ..Default::default()
        };
        let (mut a, mut s) = (Ledger::new(cfg, 1, 1), Ledger::new(cfg, 1, 1));
        for k in 0..10 {
            let on = k % 2 == 0;
            a.on_analog(0, 0, k as f64 * 0.01, if on { V } else { 0.0 });
            s.on_edge(0, 0, k as f64 * 0.01, on);
        }
        let (ra, rs) = (a.finish(1.0), s.finish(1.0));
        assert!(rel(ra.energy_uj.actuator, rs.energy_uj.actuator) < 1e-12);
    }

    #[test]
    fn totals_are_sums_and_iterations_monotone() {
        let mut l = Ledger::new(PowerConfig::default(), 3, 2);
        for k in 0..200u64 {
            let t = k as f64 * 1e-3;
            let leg = (k % 3) as usize;
            l.on_edge(leg, (k % 2) as usize, t, k % 4 < 2);
            l.on_sample(leg, 1, t, 2e-3);
            if leg == 2 {
                l.on_analog(2, 0, t, (k % 7) as f64);
            }
            if k % 20 == 19 {
                (0..3).for_each(|g| l.on_iteration_end(g, k / 20 + 1, t));
            }
        }
        let r = l.finish(0.25);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        for c in [r.energy_uj, r.components_uw]
            .iter()
            .chain(r.legs.iter().flat_map(|g| [&g.energy_uj, &g.components_uw]))
        {
            assert!(close(c.total, c.actuator + c.driving + c.sensing));
        }
        let sum = |f: fn(&Components) -> f64| r.legs.iter().map(|g| f(&g.energy_uj)).sum::<f64>();
        assert!(close(r.energy_uj.total, sum(|c| c.total)));
        assert!(close(r.energy_uj.actuator, sum(|c| c.actuator)));
        assert!(close(r.energy_uj.driving, sum(|c| c.driving)));
        assert!(close(r.energy_uj.sensing, sum(|c| c.sensing)));
        for g in &r.legs {
            assert_eq!(g.energy_through_iteration_uj.len(), 10);
            for w in g.energy_through_iteration_uj.windows(2) {
                let (a, b) = (w[0], w[1]);
                assert!(
                    b.total >= a.total
                        && b.actuator >= a.actuator
                        && b.driving >= a.driving
                        && b.sensing >= a.sensing
                );
            }
            assert!(g.energy_through_iteration_uj.last().unwrap().total <= g.energy_uj.total);
        }
        assert!(r.legs[2].energy_uj.driving > r.legs[1].energy_uj.driving); // the amplifier
        let snap = l.snapshot(0.25);
        assert_eq!(snap.len(), 12);
        let leg2_total = snap
            .iter()
            .find(|p| p.leg == 2 && p.component == Component::Total)
            .unwrap();
        assert!(close(leg2_total.energy_j * 1e6, r.legs[2].energy_uj.total));
    }

    #[test]
    fn invalid_events_are_rejected_not_charged() {
        let mut l = Ledger::new(PowerConfig::default(), 1, 1);
        l.on_edge(1, 0, 0.0, true);
        l.on_edge(0, 1, 0.0, true);
        l.on_sample(0, 0, f64::NAN, 1e-3);
        l.on_sample(0, 0, 0.0, 0.0);
        l.on_analog(0, 0, 1.0, 5.0);
        l.on_analog(0, 0, 0.5, 5.0); // earlier than the previous update
        l.on_analog(0, 0, 2.0, f64::INFINITY);
        l.on_iteration_end(0, 1, 1.0);
        l.on_iteration_end(0, 2, 0.5);
        let r = l.finish(1.0);
        assert_eq!(r.counts.rejected_events, 7);
        assert_eq!(
            (r.counts.edges, r.counts.samples, r.counts.analog_updates),
            (0, 0, 1)
        );
        assert_eq!(r.energy_uj.sensing, 0.0);
    }

    #[test]
    fn report_json_field_names() {
        let mut l = Ledger::new(PowerConfig::default(), 1, 1);
        l.on_edge(0, 0, 0.1, true);
        l.on_iteration_end(0, 1, 0.2);
        let v = serde_json::to_value(l.finish(0.2)).unwrap();
        for k in ["actuator", "driving", "sensing", "total"] {
            assert!(v["components_uw"][k].is_f64() && v["energy_uj"][k].is_f64());
            assert!(v["legs"][0]["components_uw"][k].is_f64());
            assert!(v["legs"][0]["energy_through_iteration_uj"][0][k].is_f64());
        }
        assert_eq!(
            v["legs"][0]["energy_through_iteration_uj"][0]["iteration"],
            1
        );
        for k in [
            "budget_uw",
            "battery_j",
            "average_power_uw",
            "margin_uw",
            "projected_runtime_s",
        ] {
            assert!(v["battery"][k].is_f64(), "{k}");
        }
        assert_eq!(v["battery"]["within_budget"], true);
        assert_eq!(v["counts"]["edges"], 1);
        assert!(v["counts"]["samples"].is_u64() && v["counts"]["analog_updates"].is_u64());
        assert!(v["sim_time_s"].is_f64() && v["legs"][0]["leg"] == 0);
    }
}
