//! Test driver: runs one iteration of a controller against a plant, integrating the returned
//! programs piecewise (split at toggles and sample instants) from rest.
#![allow(dead_code)]

use controllers::api::{JointController, Program};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// What the driver needs from a plant.
pub trait Plant {
    type State: Clone;
    fn rest(&self) -> Self::State;
    /// Advance `dt_s` with constant normalized input `u` (0..1).
    fn step(&self, s: &mut Self::State, u: f64, dt_s: f64);
    fn y(&self, s: &Self::State) -> f64;
}

impl Plant for models::joint::TruePlant {
    type State = models::joint::JointState;
    fn rest(&self) -> Self::State {
        self.rest_state()
    }
    fn step(&self, s: &mut Self::State, u: f64, dt_s: f64) {
        self.advance(s, u, dt_s);
    }
    fn y(&self, s: &Self::State) -> f64 {
        self.output(s)
    }
}

/// The preset's nominal plant.
pub fn nominal(name: &str) -> models::joint::TruePlant {
    models::joint::TruePlant::nominal(&models::joint::preset(name).expect("preset"))
}

/// A linear plant-proc plant with the preset's model scaled: stiffness a1·(1 + ds), damping
/// a2·(1 + dd), gain b·(1 + dg).
pub fn scaled(name: &str, ds: f64, dd: f64, dg: f64) -> models::joint::TruePlant {
    let p = models::joint::preset(name).expect("preset");
    let mut a = p.model.a.clone();
    let mut b = p.model.b.clone();
    a[(1, 0)] *= 1.0 + ds;
    a[(1, 1)] *= 1.0 + dd;
    b[1] *= 1.0 + dg;
    let m = models::joint::LinearModel::new(a, b, p.model.c.clone()).expect("model");
    models::joint::TruePlant::from_model(m, p.u_max_v).expect("plant")
}

/// The nominal model of a preset as the controller library takes it.
pub fn nominal_model(name: &str) -> controllers::lqg::NominalModel {
    let p = models::joint::preset(name).expect("preset");
    controllers::lqg::NominalModel {
        a: p.model.a.clone(),
        b: p.model.b.clone(),
        c: p.model.c.clone(),
        u_max_v: p.u_max_v,
    }
}

/// The 8 sign corners of (stiffness ±s, damping ±d, gain ±g).
pub fn sign_corners(s: f64, d: f64, g: f64) -> Vec<(f64, f64, f64)> {
    let mut v = Vec::new();
    for i in 0..8 {
        let sg = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
        v.push((sg(0) * s, sg(2) * d, sg(1) * g));
    }
    v
}

/// Exact linear 2nd-order plant `ẍ = −k x − d ẋ + b u`, `y = x`, advanced with the matrix
/// exponential (independent of plant-proc).
#[derive(Debug, Clone)]
pub struct LinearPlant {
    pub a: Matrix2<f64>,
    pub b: Vector2<f64>,
}

impl LinearPlant {
    /// (3.31): macro testbed.
    pub fn macro_testbed() -> Self {
        Self::new(38590.0, 12.1, 32300.0)
    }
    /// (3.58): MEMS leg.
    pub fn mems_leg() -> Self {
        Self::new(3.06e6, 51.0, 6.9e5)
    }
    pub fn new(k: f64, d: f64, b: f64) -> Self {
        LinearPlant {
            a: Matrix2::new(0.0, 1.0, -k, -d),
            b: Vector2::new(0.0, b),
        }
    }
    /// Scales stiffness, damping and gain by (1 + ds), (1 + dd), (1 + dg).
    pub fn deviated(&self, ds: f64, dd: f64, dg: f64) -> Self {
        let mut p = self.clone();
        p.a[(1, 0)] *= 1.0 + ds;
        p.a[(1, 1)] *= 1.0 + dd;
        p.b[1] *= 1.0 + dg;
        p
    }
    pub fn a_dyn(&self) -> DMatrix<f64> {
        DMatrix::from_iterator(2, 2, self.a.iter().copied())
    }
    pub fn b_dyn(&self) -> DVector<f64> {
        DVector::from_iterator(2, self.b.iter().copied())
    }
}

impl Plant for LinearPlant {
    type State = Vector2<f64>;
    fn rest(&self) -> Vector2<f64> {
        Vector2::zeros()
    }
    fn step(&self, s: &mut Vector2<f64>, u: f64, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(self.a * dt));
        m.fixed_view_mut::<2, 1>(0, 2).copy_from(&(self.b * dt));
        let e = m.exp();
        let phi = e.fixed_view::<2, 2>(0, 0).into_owned();
        let gam = e.fixed_view::<2, 1>(0, 2).into_owned();
        *s = phi * *s + gam * u;
    }
    fn y(&self, s: &Vector2<f64>) -> f64 {
        s[0]
    }
}

/// Gaussian measurement noise from a seeded ChaCha8 stream (Box–Muller).
pub struct Noise {
    rng: ChaCha8Rng,
    pub std: f64,
}

impl Noise {
    pub fn new(seed: u64, std: f64) -> Self {
        Noise {
            rng: ChaCha8Rng::seed_from_u64(seed),
            std,
        }
    }
    pub fn none() -> Self {
        Self::new(0, 0.0)
    }
    pub fn sample(&mut self) -> f64 {
        if self.std == 0.0 {
            return 0.0;
        }
        let u1 = ((self.rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = ((self.rng.next_u64() >> 11) as f64) / (1u64 << 53) as f64;
        self.std * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[derive(Debug, Clone)]
enum Active {
    OnOff {
        start: f64,
        initial_on: bool,
        toggles: Vec<f64>,
    },
    Analog(f64),
}

impl Active {
    /// Level (normalized input) just after `t`, and the next change strictly after `t`.
    fn at(&self, t: f64, u_max: f64) -> (f64, Option<f64>) {
        match self {
            Active::Analog(v) => ((v / u_max).clamp(0.0, 1.0), None),
            Active::OnOff {
                start,
                initial_on,
                toggles,
            } => {
                let mut level = *initial_on;
                let mut next = None;
                for &x in toggles {
                    let abs = start + x;
                    if abs <= t {
                        level = !level;
                    } else {
                        next = Some(abs);
                        break;
                    }
                }
                (if level { 1.0 } else { 0.0 }, next)
            }
        }
    }
}

fn integrate<P: Plant>(p: &P, s: &mut P::State, prog: &Active, t0: f64, t1: f64, u_max: f64) {
    let mut t = t0;
    while t < t1 {
        let (u, next) = prog.at(t, u_max);
        let tn = next.map_or(t1, |n| n.min(t1));
        p.step(s, u, tn - t);
        t = tn;
    }
}

/// What one iteration produced.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// (offset s, noise-free y, measured y).
    pub samples: Vec<(f64, f64, f64)>,
    /// Noise-free output at `end_s`.
    pub y_end: f64,
}

/// Runs iteration `k`: begin_iteration, integrate from rest, on_sample at each sample, up to
/// `end_s` (or the last sample if later).
pub fn run_iteration<P: Plant>(
    plant: &P,
    ctrl: &mut dyn JointController,
    k: u64,
    noise: &mut Noise,
    u_max: f64,
    end_s: f64,
) -> Trace {
    let plan = ctrl.begin_iteration(k);
    let mut prog = match plan.program {
        Program::OnOff {
            initial_on,
            toggles_s,
        } => Active::OnOff {
            start: 0.0,
            initial_on,
            toggles: toggles_s,
        },
        Program::Analog { volts } => Active::Analog(volts),
        Program::Keep => Active::OnOff {
            start: 0.0,
            initial_on: false,
            toggles: vec![],
        },
    };
    let mut s = plant.rest();
    let mut t = 0.0;
    let mut trace = Trace::default();
    for i in 0..plan.samples.count {
        let off = plan.samples.offset_ns(i);
        let ts = off as f64 * 1e-9;
        integrate(plant, &mut s, &prog, t, ts, u_max);
        t = ts;
        let y = plant.y(&s);
        let ym = y + noise.sample();
        trace.samples.push((ts, y, ym));
        match ctrl.on_sample(i, off, ym) {
            Program::Keep => {}
            Program::OnOff {
                initial_on,
                toggles_s,
            } => {
                prog = Active::OnOff {
                    start: ts,
                    initial_on,
                    toggles: toggles_s,
                }
            }
            Program::Analog { volts } => prog = Active::Analog(volts),
        }
    }
    if end_s > t {
        integrate(plant, &mut s, &prog, t, end_s, u_max);
    }
    trace.y_end = plant.y(&s);
    trace
}

/// Noise-free output at `t_s` of an on-off schedule from rest.
pub fn y_at<P: Plant>(plant: &P, initial_on: bool, toggles: &[f64], t_s: f64) -> f64 {
    let prog = Active::OnOff {
        start: 0.0,
        initial_on,
        toggles: toggles.to_vec(),
    };
    let mut s = plant.rest();
    integrate(plant, &mut s, &prog, 0.0, t_s, 1.0);
    plant.y(&s)
}

pub fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let i = ((s.len() - 1) as f64 * p).round() as usize;
    s[i]
}
