//! LQG analog baseline, §5.1 (5.1)–(5.4), designed in discrete time at the sample period.
//!
//! From the NOMINAL model `ẋ = A x + B u`, `y = C x` (u normalized, 0..1 = V/u_max, so
//! u_max is folded into B) the design
//! 1. discretizes exactly with a zero-order hold: `exp([[A, B], [0, 0]]·Ts) = [[A_d, B_d], [0, 1]]`;
//! 2. solves the control DARE with `(A_d, B_d, Qx, Ru)` for the LQR gain `K`
//!    (the weights act on the normalized input; scaling both by Ts, as a sampled version of
//!    the integral (5.4) would, leaves `K` unchanged);
//! 3. solves the filter DARE for the steady-state Kalman gain. Process noise enters through
//!    the input (`G = B`, as Matlab's `kalman` default): `Q_d = B_d Q_k B_dᵀ`, measurement
//!    variance `R_k` per sample. With `q_dist > 0` the estimator also carries a constant
//!    input disturbance `d` (random walk of variance `q_dist` per sample) for offset-free
//!    tracking under model error; `q_dist = 0` is the plain LQG of §5.1.
//!
//! Control law at each tick (filter/"current estimator" form):
//! `x̂ = x̂⁻ + L (y − C x̂⁻)`, `u = u_ss − d̂ − K (x̂ − x_ss)`, clamp to [0, 1],
//! `x̂⁻ ← A_d x̂ + B_d (u + d̂)` with the applied (clamped) u. `x_ss, u_ss` from the DC gain:
//! `x_ss = (I − A_d)⁻¹ B_d u_ss`, `C x_ss = r`. Output voltage `u · u_max`.

use nalgebra::{DMatrix, DVector, RowDVector};
use serde::{Deserialize, Serialize};

use crate::api::{IterationPlan, IterationReport, JointController, Program, SamplePlan};
use crate::fields::{ConfigError, Fields, ns_to_s, s_to_ns};
use crate::kind::{ControllerParams, KindDef, KindTable, Reach, Target};
use crate::riccati::{self, RiccatiError};

pub use crate::api::NominalModel;

/// Named weight sets (§5.2.1, §5.3.1, and the tuned ones). In SI units the paper's weights
/// give a nearly open-loop, extremely slow closed loop (see the crate's test report): with
/// diag[200, 400] the velocity weight dominates and K cancels most of the stiffness
/// (closed-loop radius 0.9993 at 1 ms for (3.31), 0.99994 for (3.58)), so the output barely
/// moves within a step window. With Ru this small relative to Qx the gains are in the
/// cheap-control regime and depend on the ratio Qx11/Qx22 only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LqgPreset {
    /// §5.2.1 for (3.31): Qx diag[200, 400], Ru 0.2, Qk 1e-4, Rk 1e-4.
    PaperMacroTestbed,
    /// §5.3.1 for (3.58): Qx diag[0, 1], Ru 1e-4, Qk 0, Rk 1e-4.
    PaperMemsLeg,
    /// Tuned for (3.31) at 1 ms: Qx diag[1e4, 0.1], Ru 0.01, Qk 1e-4, Rk 1e-4, q_dist 1e-3.
    /// Rises in ≈ 10 ms with ≈ 8 % overshoot; offset-free within ±10 % stiffness/gain and
    /// ±20 % damping (§5.2.1's uncertainty), error ≲ 0.015 with N(0, 0.01²) sensor noise.
    TunedMacroTestbed,
    /// Tuned for (3.58) at 1 ms: Qx diag[1e4, 1e-2], Ru 1e-4, Qk 1e-6, Rk 1e-4, q_dist 3e-4.
    /// No overshoot nominally, settles in ≈ 3 samples. A held step needs r ≤ the DC gain at
    /// u = 1, 0.2255 rad for (3.58): r = 0.3 rad cannot be held (SAA only passes through it
    /// at t_f), so use e.g. r = 0.15–0.2 rad.
    TunedMemsLeg,
}

/// Resolved design weights.
#[derive(Debug, Clone, PartialEq)]
pub struct LqgWeights {
    /// Diagonal of Qx (state weight on x − x_ss).
    pub q_x: Vec<f64>,
    /// Ru (normalized input).
    pub r_u: f64,
    /// Qk: input-channel process noise variance.
    pub q_k: f64,
    /// Rk: measurement noise variance (output units²).
    pub r_k: f64,
    /// Input-disturbance random-walk variance per sample (0 = no disturbance state).
    pub q_dist: f64,
}

impl LqgWeights {
    pub fn preset(p: LqgPreset) -> Self {
        let w = |q_x: Vec<f64>, r_u, q_k, r_k, q_dist| LqgWeights {
            q_x,
            r_u,
            q_k,
            r_k,
            q_dist,
        };
        match p {
            LqgPreset::PaperMacroTestbed => w(vec![200.0, 400.0], 0.2, 1e-4, 1e-4, 0.0),
            LqgPreset::PaperMemsLeg => w(vec![0.0, 1.0], 1e-4, 0.0, 1e-4, 0.0),
            LqgPreset::TunedMacroTestbed => w(vec![1e4, 0.1], 0.01, 1e-4, 1e-4, 1e-3),
            LqgPreset::TunedMemsLeg => w(vec![1e4, 1e-2], 1e-4, 1e-6, 1e-4, 3e-4),
        }
    }
}

/// `[controller.lqg]`. Weight fields override the preset's.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqgParams {
    /// Weight preset. Default `tuned-macro-testbed`.
    pub preset: Option<LqgPreset>,
    /// Diagonal of Qx, one entry per state, each in [0, 1e12].
    pub q_x: Option<Vec<f64>>,
    /// Ru, (0, 1e12].
    pub r_u: Option<f64>,
    /// Qk, [0, 1e12].
    pub q_k: Option<f64>,
    /// Rk, (0, 1e12].
    pub r_k: Option<f64>,
    /// Disturbance random-walk variance, [0, 1e12].
    pub q_dist: Option<f64>,
    /// Reference r (output units), finite. Default 0.4 (§5.2.1).
    pub r: f64,
    /// Sample (and command) period Ts (ns), [1000, 1e9]. Default 1 000 000 (1 ms).
    pub sample_period_ns: u64,
    /// Step window (s): samples at 0, Ts, … ≤ window; the input is off from the last one.
    /// (0, 10], at least one period. Default 0.05.
    pub window_s: f64,
    /// Sensing off after the first iteration (§5.1): replay the recorded command sequence
    /// open-loop in later iterations. Default `false`.
    pub replay_after_first: bool,
}

impl Default for LqgParams {
    fn default() -> Self {
        LqgParams {
            preset: Some(LqgPreset::TunedMacroTestbed),
            q_x: None,
            r_u: None,
            q_k: None,
            r_k: None,
            q_dist: None,
            r: 0.4,
            sample_period_ns: 1_000_000,
            window_s: 0.05,
            replay_after_first: false,
        }
    }
}

impl LqgParams {
    /// Defaults with the given preset.
    pub fn with_preset(p: LqgPreset) -> Self {
        LqgParams {
            preset: Some(p),
            ..LqgParams::default()
        }
    }

    /// The weights: explicit fields over the preset.
    pub fn weights(&self) -> Result<LqgWeights, ConfigError> {
        let f = Fields("controller.lqg");
        let base = self.preset.map(LqgWeights::preset);
        let need = |name: &str| {
            ConfigError::invalid(f.name(name), "required (or set controller.lqg.preset)")
        };
        let w = LqgWeights {
            q_x: match (&self.q_x, &base) {
                (Some(q), _) => q.clone(),
                (None, Some(b)) => b.q_x.clone(),
                _ => return Err(need("q_x")),
            },
            r_u: self
                .r_u
                .or(base.as_ref().map(|b| b.r_u))
                .ok_or_else(|| need("r_u"))?,
            q_k: self
                .q_k
                .or(base.as_ref().map(|b| b.q_k))
                .ok_or_else(|| need("q_k"))?,
            r_k: self
                .r_k
                .or(base.as_ref().map(|b| b.r_k))
                .ok_or_else(|| need("r_k"))?,
            q_dist: self
                .q_dist
                .or(base.as_ref().map(|b| b.q_dist))
                .unwrap_or(0.0),
        };
        for &q in &w.q_x {
            f.closed("q_x", q, 0.0, 1e12)?;
        }
        let t = crate::keys::LQG;
        f.fixed(t, "r_u", w.r_u)?;
        f.fixed(t, "q_k", w.q_k)?;
        f.fixed(t, "r_k", w.r_k)?;
        f.fixed(t, "q_dist", w.q_dist)?;
        Ok(w)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = Fields("controller.lqg");
        self.weights()?;
        let t = crate::keys::LQG;
        f.fixed(t, "r", self.r)?;
        f.fixed(t, "sample_period_ns", self.sample_period_ns as f64)?;
        f.fixed(t, "window_s", self.window_s)?;
        let ts = ns_to_s(self.sample_period_ns);
        if self.window_s <= ts {
            // The window holds at least one period; which of the two to change is the user's
            // call, so the error names both.
            return Err(ConfigError::invalid(
                f.name("sample_period_ns"),
                format!(
                    "is {} ns ({} s), not shorter than controller.lqg.window_s = {} s; allowed: \
                     a sample period shorter than the window",
                    self.sample_period_ns,
                    crate::fields::num(ts),
                    crate::fields::num(self.window_s)
                ),
            ));
        }
        Ok(())
    }

    /// Samples per iteration: at 0, Ts, … ≤ window.
    pub fn sample_count(&self) -> u32 {
        (s_to_ns(self.window_s) / self.sample_period_ns.max(1) + 1).min(u64::from(u32::MAX)) as u32
    }
}

/// Why an LQG design failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("model dimensions: {0}; allowed: A n×n, B n, C 1×n, len(q_x) = n")]
    Dimension(String),
    #[error("the DC gain C (I − A_d)⁻¹ B_d is zero or undefined: no feedforward to r")]
    DcGain,
    #[error("LQR Riccati: {0}")]
    Lqr(RiccatiError),
    #[error("Kalman Riccati: {0}")]
    Kalman(RiccatiError),
}

impl From<DesignError> for ConfigError {
    fn from(e: DesignError) -> Self {
        ConfigError::invalid("controller.lqg".into(), e.to_string())
    }
}

/// Exact ZOH discretization `(A_d, B_d)` of `(A, B)` over `ts` seconds.
pub fn zoh(a: &DMatrix<f64>, b: &DVector<f64>, ts: f64) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    m.view_mut((0, n), (n, 1)).copy_from(&(b * ts));
    let e = m.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).column(0).into_owned(),
    )
}

/// The computed design: discrete model, gains, set point.
#[derive(Debug, Clone, PartialEq)]
pub struct LqgDesign {
    pub ad: DMatrix<f64>,
    pub bd: DVector<f64>,
    pub c: RowDVector<f64>,
    /// LQR gain (1 × n).
    pub k: RowDVector<f64>,
    /// Kalman filter-form gain for the estimator state (n, or n + 1 with the disturbance).
    pub l: DVector<f64>,
    /// Estimator matrices (augmented when `q_dist > 0`).
    pub ae: DMatrix<f64>,
    pub be: DVector<f64>,
    pub ce: RowDVector<f64>,
    pub x_ss: DVector<f64>,
    pub u_ss: f64,
    pub dc_gain: f64,
    pub weights: LqgWeights,
    pub ts_s: f64,
}

impl LqgDesign {
    pub fn new(
        model: &NominalModel,
        w: &LqgWeights,
        ts_s: f64,
        r: f64,
    ) -> Result<Self, DesignError> {
        let n = model.a.nrows();
        let sizes = [
            ("A (its columns)", model.a.ncols()),
            ("B", model.b.len()),
            ("C", model.c.len()),
            ("q_x", w.q_x.len()),
        ];
        if let Some((what, len)) = sizes.iter().find(|(_, len)| *len != n) {
            return Err(DesignError::Dimension(format!(
                "{what} has length {len}, not n = {n} (the rows of A)"
            )));
        }
        let (ad, bd) = zoh(&model.a, &model.b, ts_s);
        let bm = DMatrix::from_column_slice(n, 1, bd.as_slice());
        let lqr = riccati::solve_dare(
            &ad,
            &bm,
            &DMatrix::from_diagonal(&DVector::from_vec(w.q_x.clone())),
            &DMatrix::from_element(1, 1, w.r_u),
        )
        .map_err(DesignError::Lqr)?;
        let k = RowDVector::from_row_slice(lqr.k.as_slice());
        let aug = w.q_dist > 0.0;
        let ne = if aug { n + 1 } else { n };
        let mut ae = DMatrix::<f64>::zeros(ne, ne);
        ae.view_mut((0, 0), (n, n)).copy_from(&ad);
        let mut be = DVector::<f64>::zeros(ne);
        be.rows_mut(0, n).copy_from(&bd);
        let mut ce = RowDVector::<f64>::zeros(ne);
        ce.columns_mut(0, n).copy_from(&model.c);
        let mut qe = DMatrix::<f64>::zeros(ne, ne);
        qe.view_mut((0, 0), (n, n))
            .copy_from(&(&bd * bd.transpose() * w.q_k));
        if aug {
            ae.view_mut((0, n), (n, 1)).copy_from(&bd);
            ae[(n, n)] = 1.0;
            qe[(n, n)] = w.q_dist;
        }
        let kal = riccati::solve_dare(
            &ae.transpose(),
            &DMatrix::from_column_slice(ne, 1, ce.as_slice()),
            &qe,
            &DMatrix::from_element(1, 1, w.r_k),
        )
        .map_err(DesignError::Kalman)?;
        let p = &kal.x;
        let pct = p * ce.transpose();
        let l = &pct / ((&ce * &pct)[(0, 0)] + w.r_k);
        let i_ad = DMatrix::<f64>::identity(n, n) - &ad;
        let x_unit = i_ad.lu().solve(&bd).ok_or(DesignError::DcGain)?;
        let dc_gain = model.c.dot(&x_unit.transpose());
        if !dc_gain.is_finite() || dc_gain.abs() < 1e-300 {
            return Err(DesignError::DcGain);
        }
        let u_ss = r / dc_gain;
        Ok(LqgDesign {
            x_ss: x_unit * u_ss,
            u_ss,
            dc_gain,
            c: model.c.clone(),
            k,
            l: l.column(0).into_owned(),
            ae,
            be,
            ce,
            ad,
            bd,
            weights: w.clone(),
            ts_s,
        })
    }

    /// Spectral radii of the discrete closed loops `A_d − B_d K` and `(I − L C_e) A_e`
    /// (the filter-form estimator error dynamics).
    pub fn closed_loop_radii(&self) -> (f64, f64) {
        let ctrl = &self.ad - &self.bd * &self.k;
        let ne = self.ae.nrows();
        let est = (DMatrix::<f64>::identity(ne, ne) - &self.l * &self.ce) * &self.ae;
        (
            riccati::spectral_radius(&ctrl),
            riccati::spectral_radius(&est),
        )
    }
}

/// Estimator + feedback state of one run (shared by LQG and PWM).
#[derive(Debug, Clone)]
pub struct LqgCore {
    pub design: LqgDesign,
    z_pred: DVector<f64>,
}

impl LqgCore {
    pub fn new(design: LqgDesign) -> Self {
        let ne = design.ae.nrows();
        LqgCore {
            design,
            z_pred: DVector::zeros(ne),
        }
    }

    /// Iteration start: the joint is at rest. The disturbance estimate (if any) is kept.
    pub fn reset(&mut self) {
        let n = self.design.ad.nrows();
        self.z_pred.rows_mut(0, n).fill(0.0);
    }

    /// One tick: measurement `y`, returns the applied normalized input in [0, 1].
    pub fn step(&mut self, y: f64) -> f64 {
        let d = &self.design;
        let n = d.ad.nrows();
        let innovation = if y.is_finite() {
            y - d.ce.dot(&self.z_pred.transpose())
        } else {
            0.0
        };
        let z = &self.z_pred + &d.l * innovation;
        let dist = if z.len() > n { z[n] } else { 0.0 };
        let dx = z.rows(0, n) - &d.x_ss;
        let u = (d.u_ss - dist - d.k.dot(&dx.transpose())).clamp(0.0, 1.0);
        self.z_pred = &d.ae * &z + &d.be * u;
        u
    }
}

/// The LQG controller (analog command, ZOH between ticks).
#[derive(Debug, Clone)]
pub struct LqgController {
    params: LqgParams,
    core: LqgCore,
    u_max_v: f64,
    recorded: Vec<f64>,
    replaying: bool,
    sq_err: f64,
    report: IterationReport,
}

impl LqgController {
    pub fn new(params: LqgParams, model: &NominalModel) -> Result<Self, ConfigError> {
        params.validate()?;
        Fields("controller.lqg").open_closed("u_max_v (model)", model.u_max_v, 0.0, 1e6)?;
        let design = LqgDesign::new(
            model,
            &params.weights()?,
            ns_to_s(params.sample_period_ns),
            params.r,
        )?;
        Ok(LqgController {
            core: LqgCore::new(design),
            u_max_v: model.u_max_v,
            recorded: Vec::new(),
            replaying: false,
            sq_err: 0.0,
            report: IterationReport::default(),
            params,
        })
    }

    pub fn params(&self) -> &LqgParams {
        &self.params
    }

    pub fn design(&self) -> &LqgDesign {
        &self.core.design
    }

    /// LQR gain, convention `u = u_ss − K (x̂ − x_ss)` (normalized input).
    pub fn lqr_gain(&self) -> Vec<f64> {
        self.core.design.k.iter().copied().collect()
    }

    /// Steady-state Kalman gain in filter ("current estimator") form:
    /// `x̂ = x̂⁻ + L (y − C x̂⁻)`; the predictor-form gain is `A_e L`.
    pub fn kalman_gain(&self) -> Vec<f64> {
        self.core.design.l.iter().copied().collect()
    }

    /// Commands (V) of the first iteration, one per tick.
    pub fn recorded_volts(&self) -> &[f64] {
        &self.recorded
    }
}

impl JointController for LqgController {
    fn kind(&self) -> &'static str {
        "lqg"
    }

    fn begin_iteration(&mut self, k: u64) -> IterationPlan {
        self.core.reset();
        self.replaying = self.params.replay_after_first && k > 1 && !self.recorded.is_empty();
        if k == 1 {
            self.recorded.clear();
        }
        self.sq_err = 0.0;
        self.report = IterationReport {
            iteration: k,
            cost: f64::NAN,
            error: f64::NAN,
            sensing_on: !self.replaying,
            converged: false,
            measurements: 0,
        };
        let ts = self.params.sample_period_ns;
        IterationPlan {
            program: Program::Analog { volts: 0.0 },
            // Replay still needs a rendezvous per tick to change the analog level, but
            // takes no measurement there.
            samples: SamplePlan {
                first_ns: 0,
                period_ns: ts,
                count: self.params.sample_count(),
                measure: !self.replaying,
            },
        }
    }

    fn on_sample(&mut self, index: u32, _offset_ns: u64, y: f64) -> Program {
        let last = index + 1 >= self.params.sample_count();
        let i = index as usize;
        if self.replaying {
            let v = if last {
                0.0
            } else {
                self.recorded.get(i).copied().unwrap_or(0.0)
            };
            return Program::Analog { volts: v };
        }
        self.report.measurements += 1;
        let e = y - self.params.r;
        self.sq_err += e * e;
        self.report.cost = self.sq_err / f64::from(self.report.measurements);
        let u = self.core.step(y);
        if last {
            self.report.error = e.abs();
            return Program::Analog { volts: 0.0 };
        }
        let v = u * self.u_max_v;
        if self.report.iteration == 1 {
            self.recorded.push(v);
        }
        Program::Analog { volts: v }
    }

    fn report(&self) -> IterationReport {
        self.report
    }

    fn schedule_s(&self) -> Vec<f64> {
        Vec::new()
    }

    fn gains(&self) -> Option<crate::api::Gains> {
        Some(crate::api::Gains {
            lqr: self.lqr_gain(),
            kalman: self.kalman_gain(),
        })
    }
}

/// `[controller.lqg]` in the scenario reference.
pub const TABLE: KindTable = KindTable {
    name: "lqg",
    rows: crate::keys::LQG,
    note: "kind = \"lqg\", and PWM's voltage command",
    children: &[],
};

/// The kind `lqg`.
pub const KIND: KindDef = KindDef {
    name: "lqg",
    tables: &[&TABLE],
};

impl ControllerParams for LqgParams {
    fn validate(&self) -> Result<(), ConfigError> {
        LqgParams::validate(self)
    }
    fn reference(&self) -> Option<f64> {
        Some(self.r)
    }
    fn target(&self) -> Option<Target> {
        let reach = Reach::Held;
        Some(Target {
            table: "lqg",
            r: self.r,
            reach,
        })
    }
    fn latest_instants(&self) -> Vec<(&'static str, f64)> {
        vec![("controller.lqg.window_s", self.window_s)]
    }
    fn build(
        &self,
        model: Option<&NominalModel>,
        _: u64,
    ) -> Result<Box<dyn JointController>, ConfigError> {
        let m = model.ok_or(ConfigError::MissingModel { kind: "lqg" })?;
        Ok(Box::new(LqgController::new(self.clone(), m)?))
    }
}
