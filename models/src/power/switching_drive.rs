//! Switching (CMOS level-shifter) drive power, §2.2.2, eqs (2.5), (2.15)–(2.17).
//!
//! Units: V, Ω, F, J, W, Hz. Logarithms are natural (consistent with (2.12)'s 2.3026 = ln 10).

/// §2.2.2 energy per switch of the state-of-the-art circuit (MEM relays \[69\]): 0.15 µJ = 1.5e-7 J.
/// The ledger uses this directly (config `e_switch_j`), not [`LevelShifterParams::e_switch_j`].
pub const E_SWITCH_J: f64 = 0.15e-6;

/// Circuit parameters of Figure 2.4 / Figure 2.6. All SI. Defaults: §2.2.2 values where the
/// text gives them; the others are marked "not given" and are our assumptions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelShifterParams {
    /// High (actuator) voltage V_H, V. Default 20 V (§2.4 'ON' voltage).
    pub v_h: f64,
    /// Low (logic) voltage V_L, V. Not given (§2.2.1: "5 V, 3.3 V, or less"); default 5 V.
    pub v_l: f64,
    /// nMOS threshold V_TN, V. §2.2.2: 1 V.
    pub v_tn: f64,
    /// pMOS threshold magnitude |V_TP|, V. §2.2.2: 1 V. (2.15)/(2.16) print "−V_TP" and
    /// "log(…/V_TP)", which only make sense for the magnitude; we use |V_TP| throughout.
    pub v_tp_abs: f64,
    /// MOSFET gain coefficient K_g, dimensionless (i = V/(K_g·R) in (2.8)). §2.2.2: 1.99.
    pub k_g: f64,
    /// Pull-up resistor R of (2.6), Ω. §2.2.2 gives "100 and 1000 Ω, respectively" without
    /// saying which is which; default R = 1000 Ω.
    pub r_ohm: f64,
    /// Buffer equivalent resistance R_i of (2.7), Ω. Default 100 Ω (the other §2.2.2 value).
    pub r_i_ohm: f64,
    /// Buffer equivalent capacitance C_i of (2.7), F. Not given; default 1 pF.
    pub c_i_f: f64,
    /// MOSFET equivalent capacitance C_m, F. §2.2.2: 0.5 fF (the relay capacitance).
    pub c_m_f: f64,
    /// Load capacitance C_l of inverter B, F. Not given separately; default 1 nF, the actuator.
    pub c_l_f: f64,
}

impl Default for LevelShifterParams {
    fn default() -> Self {
        Self {
            v_h: 20.0,
            v_l: 5.0,
            v_tn: 1.0,
            v_tp_abs: 1.0,
            k_g: 1.99,
            r_ohm: 1000.0,
            r_i_ohm: 100.0,
            c_i_f: 1e-12,
            c_m_f: 0.5e-15,
            c_l_f: 1e-9,
        }
    }
}

impl LevelShifterParams {
    /// (2.5) dynamic energy per switch period, J: 2·C_m·V_H² (P_Cm = this · f_d).
    pub fn dynamic_energy_j(&self) -> f64 {
        2.0 * self.c_m_f * self.v_h * self.v_h
    }

    /// Input-driven term shared by (2.15) and (2.16), in coulombs:
    /// −(V_H − 0.9V_L − |V_TP|)·V_L·R_i·C_i·(V_TN/V_L − 0.9) / (K_g·R·(V_L − V_TN)).
    fn input_charge_c(&self) -> f64 {
        let p = self;
        -(p.v_h - 0.9 * p.v_l - p.v_tp_abs) * p.v_l * p.r_i_ohm * p.c_i_f * (p.v_tn / p.v_l - 0.9)
            / (p.k_g * p.r_ohm * (p.v_l - p.v_tn))
    }

    /// Bracket [V_H − 0.9V_L − |V_TP| − |V_TP|·ln((V_H − 0.9V_L)/|V_TP|)] of (2.15)/(2.16), V.
    fn bracket_v(&self) -> f64 {
        let x = self.v_h - 0.9 * self.v_l;
        x - self.v_tp_abs - self.v_tp_abs * (x / self.v_tp_abs).ln()
    }

    /// (2.15) short-circuit energy of inverter A per switch period, J (P_SA = this · f_d).
    pub fn short_circuit_a_j(&self) -> f64 {
        (self.input_charge_c() + self.c_m_f / self.k_g * self.bracket_v()) * self.v_h
    }

    /// (2.16) short-circuit energy of inverter B per switch period, J (P_SB = this · f_d).
    pub fn short_circuit_b_j(&self) -> f64 {
        (self.input_charge_c() + (self.c_m_f + self.c_l_f) / self.k_g * self.bracket_v()) * self.v_h
    }

    /// (2.17) E_switch = (P_SA + P_SB + P_Cm)/f_d, J. With the defaults ≈ 0.118 µJ, dominated
    /// by the C_l term of (2.16); §2.2.2 states 0.15 µJ for its (not fully given) values.
    pub fn e_switch_j(&self) -> f64 {
        self.short_circuit_a_j() + self.short_circuit_b_j() + self.dynamic_energy_j()
    }
}

/// (2.17) P_switch = E_switch · f_d, W, for `e_switch_j` (J) and `switches_per_s` (Hz).
pub fn switching_power_w(e_switch_j: f64, switches_per_s: f64) -> f64 {
    e_switch_j * switches_per_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_5_1_driving_power() {
        // PWM 500 switches × 5 iterations/s → 375 µW; HA 15 × 5 → 11.25 µW.
        assert!((switching_power_w(E_SWITCH_J, 2500.0) - 375e-6).abs() < 1e-12);
        assert!((switching_power_w(E_SWITCH_J, 75.0) - 11.25e-6).abs() < 1e-12);
    }

    #[test]
    fn circuit_terms_follow_the_equations() {
        let p = LevelShifterParams::default();
        assert!((p.dynamic_energy_j() - 2.0 * 0.5e-15 * 400.0).abs() < 1e-25);
        // Hand evaluation of (2.16)'s load term: (C_m + C_l)/K_g·[15.5 − 1 − ln 15.5]·V_H.
        let load = (0.5e-15 + 1e-9) / 1.99 * (15.5 - 1.0 - 15.5f64.ln()) * 20.0;
        let input = 14.5 * 5.0 * 100.0 * 1e-12 * 0.7 / (1.99 * 1000.0 * 4.0) * 20.0;
        assert!((p.short_circuit_b_j() - (load + input)).abs() < 1e-18);
        let e = p.e_switch_j();
        assert!(e > 0.1e-6 && e < 0.15e-6, "E_switch = {e} J");
    }
}
