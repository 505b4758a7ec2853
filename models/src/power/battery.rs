//! Power budget and battery check, §1.1: 0.4–4 mW available power and 0.8–8 mW·h of energy for
//! a 5–50 mg micro-robot. Units: W, J, s.

use serde::{Deserialize, Serialize};

/// Default power budget, W: 1 mW (within §1.1's 0.4–4 mW).
pub const DEFAULT_BUDGET_W: f64 = 1e-3;
/// Default battery energy, J: 0.8 mW·h = 0.8e-3 W × 3600 s = 2.88 J (low end of §1.1).
pub const DEFAULT_BATTERY_J: f64 = 2.88;

/// Result of checking an average power against the budget and the battery.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatteryCheck {
    /// Power budget, W.
    pub budget_w: f64,
    /// Battery energy, J.
    pub battery_j: f64,
    /// Average total power, W.
    pub average_power_w: f64,
    /// budget − average power, W (negative when over budget).
    pub margin_w: f64,
    /// average power ≤ budget.
    pub within_budget: bool,
    /// battery energy / average power, s; `None` when the average power is zero.
    pub projected_runtime_s: Option<f64>,
}

/// Checks `average_power_w` (W) against `budget_w` (W) and `battery_j` (J).
pub fn check(average_power_w: f64, budget_w: f64, battery_j: f64) -> BatteryCheck {
    BatteryCheck {
        budget_w,
        battery_j,
        average_power_w,
        margin_w: budget_w - average_power_w,
        within_budget: average_power_w <= budget_w,
        projected_runtime_s: (average_power_w > 0.0).then(|| battery_j / average_power_w),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ha_case_is_over_a_1_mw_budget() {
        // Table 5.1 HA total 1126 µW.
        let c = check(1126e-6, DEFAULT_BUDGET_W, DEFAULT_BATTERY_J);
        assert!(!c.within_budget);
        assert!((c.margin_w + 126e-6).abs() < 1e-12);
        assert!((c.projected_runtime_s.unwrap() - 2.88 / 1126e-6).abs() < 1e-6);
        assert!((DEFAULT_BATTERY_J - 0.8e-3 * 3600.0).abs() < 1e-12);
    }

    #[test]
    fn zero_power_has_no_runtime() {
        let c = check(0.0, 1e-3, 2.88);
        assert!(c.within_budget);
        assert_eq!(c.projected_runtime_s, None);
    }
}
