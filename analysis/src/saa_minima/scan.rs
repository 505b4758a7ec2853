//! The grid scan over τ: ∂y_f/∂τ_q ranges at every ordered grid point, on both cores.

use serde::Serialize;

use super::linalg::Interval;
use super::model::MinimaModel;
use super::sensitivity::{DerivativeForm, GronwallForm, PointSensitivity, SaaAnalyzer};
use crate::AnalysisError;

/// Configuration of [`super::analyze_saa_minima`]. Times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaaMinimaConfig {
    /// Measurement time t_f. Default 2 ms (§3.4.3).
    pub t_f_s: f64,
    /// Grid step of the bounds; t_f and every axis value must be multiples. Default 10 µs.
    pub step_s: f64,
    /// Input level on [0, τ_1). Default `false`, (3.40).
    pub initial_on: bool,
    /// One axis of candidate values per switching instant (Q = number of axes). Grid points are
    /// the strictly increasing combinations. Default Q = 3, each 50 µs to 1.95 ms by 50 µs.
    pub axes_s: Vec<Vec<f64>>,
    /// How the unknown parts are bounded. Default [`GronwallForm::Printed`] (Appendix C).
    pub gronwall: GronwallForm,
    /// Which identity the sign analysis uses. Default [`DerivativeForm::Printed`] (3.53).
    pub form: DerivativeForm,
    /// Worker threads (≥ 1). Default 2.
    pub threads: usize,
}

/// `lo, lo + step, …` up to `hi` (inclusive within rounding), all s.
pub fn axis(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if !(step > 0.0 && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let n = ((hi - lo) / step + 1e-9).floor();
    if n < 0.0 {
        return Vec::new();
    }
    (0..=n as usize).map(|i| lo + i as f64 * step).collect()
}

impl Default for SaaMinimaConfig {
    fn default() -> Self {
        let a = axis(50e-6, 1.95e-3, 50e-6);
        Self {
            t_f_s: 2e-3,
            step_s: 10e-6,
            initial_on: false,
            axes_s: vec![a.clone(), a.clone(), a],
            gronwall: GronwallForm::Printed,
            form: DerivativeForm::Printed,
            threads: 2,
        }
    }
}

/// Sign of one ∂y_f/∂τ_q over the whole family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Sign {
    /// Certainly > 0.
    Positive,
    /// Certainly < 0.
    Negative,
    /// The range contains 0.
    MaybeZero,
}

impl Sign {
    fn of(r: &Interval) -> Self {
        if r.lo > 0.0 {
            Sign::Positive
        } else if r.hi < 0.0 {
            Sign::Negative
        } else {
            Sign::MaybeZero
        }
    }
}

/// One grid point of the scan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridPoint {
    /// Index on each axis.
    pub index: Vec<usize>,
    /// Ranges at this τ.
    pub sensitivity: PointSensitivity,
    /// Sign of each ∂y_f/∂τ_q from its own range (the configured form).
    pub signs: Vec<Sign>,
    /// Whether ∂y_f/∂τ_q may vanish here: its range contains 0, or a grid neighbour along any
    /// axis has the opposite certain sign (a zero between two grid points is not missed).
    pub possibly_zero: Vec<bool>,
}

impl GridPoint {
    /// Every ∂y_f/∂τ_q may vanish: a possible stationary point of y_f, so a possible minimum of
    /// J (3.41) other than y_f = r, (3.50).
    pub fn possibly_stationary(&self) -> bool {
        self.possibly_zero.iter().all(|b| *b)
    }

    /// The sign pattern if every sign is certain.
    pub fn certain_pattern(&self) -> Option<u32> {
        self.signs
            .iter()
            .enumerate()
            .try_fold(0u32, |acc, (q, s)| match s {
                Sign::Positive => Some(acc | 1 << q),
                Sign::Negative => Some(acc),
                Sign::MaybeZero => None,
            })
    }
}

/// The dense Q-dimensional layout of the axes.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub dims: Vec<usize>,
    pub strides: Vec<usize>,
}

impl Layout {
    fn new(dims: Vec<usize>) -> Self {
        let mut strides = vec![1; dims.len()];
        for q in (0..dims.len().saturating_sub(1)).rev() {
            strides[q] = strides[q + 1] * dims[q + 1];
        }
        Self { dims, strides }
    }

    pub fn size(&self) -> usize {
        self.dims.iter().product()
    }

    pub fn flat(&self, idx: &[usize]) -> usize {
        idx.iter().zip(&self.strides).map(|(i, s)| i * s).sum()
    }

    fn unflat(&self, mut k: usize) -> Vec<usize> {
        self.strides
            .iter()
            .map(|s| {
                let i = k / s;
                k %= s;
                i
            })
            .collect()
    }
}

impl SaaMinimaConfig {
    pub(crate) fn validate(&self) -> Result<(), AnalysisError> {
        let pos = |v: f64| v > 0.0 && v.is_finite();
        if !pos(self.t_f_s) {
            return Err(out_of_range("t_f_s", self.t_f_s, "positive and finite"));
        }
        if !pos(self.step_s) || self.step_s > self.t_f_s {
            return Err(out_of_range("step_s", self.step_s, "in (0, t_f_s]"));
        }
        if self.threads == 0 {
            return Err(out_of_range("threads", 0.0, ">= 1"));
        }
        if self.axes_s.is_empty() || self.axes_s.len() > 16 {
            let n = self.axes_s.len() as f64;
            return Err(out_of_range("axes_s (Q)", n, "between 1 and 16 axes"));
        }
        for a in &self.axes_s {
            if a.is_empty() || !a.windows(2).all(|w| w[0] < w[1]) {
                return Err(AnalysisError::Config(
                    "every axis of axes_s must be non-empty and strictly increasing",
                ));
            }
        }
        Ok(())
    }
}

fn out_of_range(name: &'static str, value: f64, allowed: &'static str) -> AnalysisError {
    AnalysisError::OutOfRange {
        name,
        value,
        allowed,
    }
}

/// The scanned grid: every strictly ordered point, and where each sits in the dense layout.
pub(crate) struct Scan {
    pub layout: Layout,
    pub points: Vec<GridPoint>,
    /// Dense index → position in `points` (None: not strictly ordered).
    pub dense: Vec<Option<usize>>,
}

/// Runs the scan. `progress(done, total)` is called after every point.
pub(crate) fn scan(
    model: &MinimaModel,
    cfg: &SaaMinimaConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Scan, AnalysisError> {
    cfg.validate()?;
    let an = SaaAnalyzer::new(
        model.clone(),
        cfg.t_f_s,
        cfg.step_s,
        cfg.initial_on,
        cfg.gronwall,
    )?;
    let axis_nodes = cfg
        .axes_s
        .iter()
        .map(|a| an.nodes_of(a))
        .collect::<Result<Vec<_>, _>>()?;
    let layout = Layout::new(cfg.axes_s.iter().map(Vec::len).collect());
    let work: Vec<(Vec<usize>, Vec<usize>)> = (0..layout.size())
        .map(|k| layout.unflat(k))
        .filter_map(|idx| {
            let nodes: Vec<usize> = idx
                .iter()
                .enumerate()
                .map(|(q, &i)| axis_nodes[q][i])
                .collect();
            nodes
                .windows(2)
                .all(|w| w[0] < w[1])
                .then_some((idx, nodes))
        })
        .collect();
    let results = run_parallel(&an, &work, cfg.threads, progress)?;
    let mut dense = vec![None; layout.size()];
    let points: Vec<GridPoint> = work
        .into_iter()
        .zip(results)
        .enumerate()
        .map(|(pos, ((index, _), sensitivity))| {
            dense[layout.flat(&index)] = Some(pos);
            let signs: Vec<Sign> = sensitivity
                .switches
                .iter()
                .map(|s| Sign::of(&s.range(cfg.form)))
                .collect();
            GridPoint {
                possibly_zero: signs.iter().map(|s| *s == Sign::MaybeZero).collect(),
                index,
                sensitivity,
                signs,
            }
        })
        .collect();
    let mut scan = Scan {
        layout,
        points,
        dense,
    };
    mark_sign_changes(&mut scan);
    Ok(scan)
}

fn run_parallel(
    an: &SaaAnalyzer,
    work: &[(Vec<usize>, Vec<usize>)],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<PointSensitivity>, AnalysisError> {
    crate::par::map_in_order(work, threads, progress, |w| an.at_nodes(&w.1))
        .into_iter()
        .collect()
}

/// A certain sign next to the opposite certain sign means a zero lies between: mark both.
fn mark_sign_changes(scan: &mut Scan) {
    let q_count = scan.layout.dims.len();
    let mut marks = Vec::new();
    for (pos, p) in scan.points.iter().enumerate() {
        for axis in 0..q_count {
            if p.index[axis] + 1 >= scan.layout.dims[axis] {
                continue;
            }
            let mut idx = p.index.clone();
            idx[axis] += 1;
            let Some(npos) = scan.dense[scan.layout.flat(&idx)] else {
                continue;
            };
            let n = &scan.points[npos];
            for q in 0..q_count {
                let opposite = matches!(
                    (p.signs[q], n.signs[q]),
                    (Sign::Positive, Sign::Negative) | (Sign::Negative, Sign::Positive)
                );
                if opposite {
                    marks.push((pos, q));
                    marks.push((npos, q));
                }
            }
        }
    }
    for (pos, q) in marks {
        scan.points[pos].possibly_zero[q] = true;
    }
}
