//! What the ledger reports: the `power.csv` rows ([`Ledger::snapshot`]) and the `power`
//! section of `summary.json` ([`Ledger::finish`]), in µW and µJ as the field names say.

use serde::{Deserialize, Serialize};

use super::{A, Component, Counts, D, Ledger, S};
use models::power::battery;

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

/// Per-leg part of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegPower {
    pub leg: usize,
    /// Average power over the run, µW.
    pub components_uw: Components,
    /// Energy over the run, µJ.
    pub energy_uj: Components,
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

impl Ledger {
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
                LegPower {
                    leg,
                    components_uw: Components::from_parts(e, 1e6 * per_s),
                    energy_uj: Components::from_parts(e, 1e6),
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
