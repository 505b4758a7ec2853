//! HA convergence analysis, §3.3.2-3.3.3: criterion (3.28) on a grid of switching times
//! (τp, τs, τd) and shifts (δτp, δτs, δτd), the region τ* where (3.21) holds, the candidate
//! reference range (3.30) and the adaptation-gain bounds (3.34).
//!
//! Choices where the text is ambiguous (each documented where it is made):
//! - y_d and its uncertainty are the mean over the samples t3..t_N; (3.28)-(3.30) and (3.34)
//!   normalise the sum of uncertainties by 1/(N+1), 1/(N−1) or 1/(Q−1) over other index
//!   ranges, none of which is the mean of the samples that make up y_d.
//! - Every row of (3.28) uses Δ_DT + Δ_IC, as Figure 3.4(b) does for t1 ((3.28) prints only
//!   Δ_DT in the y_p row).
//! - Each row is tested with its own switching time shifted (others unchanged), for every
//!   shift on the shift grid, both signs: (3.21) is an implication for all |δτ| < δτ_max,
//!   and with a negative shift the "right direction" is reversed. The cross conditions of
//!   (3.21) (δy_s/δτp > 0, …) are not evaluated.
//! - The γs denominator of (3.34) is read as |(z_s − z_p)^{k+1} − (z_s − z_p)^k| + CΔ(t2) +
//!   CΔ(t1), the change of the error the τs law feeds back.

use models::joint::JointPreset;
use serde::Serialize;

use crate::bounds::{BoundAnalyzer, BoundModel, Solver};
use crate::{AnalysisError, OnOffSchedule, TimeGrid};

/// The dissertation's reported results for `macro-testbed` (§3.3.3), for δτ limits
/// 100/10/100 µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DissertationHa {
    /// Candidate reference range 0.16 < r < 0.65 (3.30), output units.
    pub r_range: (f64, f64),
    /// γp < 0.011 (s per unit output error).
    pub gamma_p: f64,
    /// γs < 0.0091 (s per unit output error).
    pub gamma_s: f64,
    /// γd < 0.0085·f_d: the coefficient 0.0085 (s per unit output error).
    pub gamma_d_over_fd: f64,
}

/// The figures of §3.3.3.
pub const DISSERTATION_HA: DissertationHa = DissertationHa {
    r_range: (0.16, 0.65),
    gamma_p: 0.011,
    gamma_s: 0.0091,
    gamma_d_over_fd: 0.0085,
};

/// Configuration of the HA analysis. Times in seconds, frequencies in Hz.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaConfig {
    /// Steady-state switching frequency f_d of (3.20). Default 150 Hz.
    pub drive_frequency_hz: f64,
    /// Sample period Ts; t_n = n·Ts. Default 8.3 ms.
    pub sample_period_s: f64,
    /// Step duration t_N; samples t1..t_N with t_N ≤ this. Default 50 ms (6 samples).
    pub step_duration_s: f64,
    /// Grid nodes per sample period (grid step Ts/this). Default 83 (100 µs).
    pub steps_per_sample: usize,
    /// Grid of τp values. Default 6 points inside (0, Ts).
    pub tau_p_s: Vec<f64>,
    /// Grid of τs values. Default 6 points inside (Ts, 2Ts).
    pub tau_s_s: Vec<f64>,
    /// Grid of τd values. Default 5 points inside (0, 1/f_d); the §3.3.3 range 0 < τd < 8.3 ms
    /// exceeds the period 1/f_d = 6.7 ms, past which (3.20) is no longer an on-off pattern.
    pub tau_d_s: Vec<f64>,
    /// δτ_max for (τp, τs, τd). Default 100, 10, 100 µs.
    pub shift_max_s: [f64; 3],
    /// Shifts tested, as fractions of δτ_max (non-zero, in [−1, 1]). Default ±0.5, ±1.
    pub shift_fractions: Vec<f64>,
    /// Worker threads (≥ 1). Default 2.
    pub threads: usize,
}

/// `n` points spread inside (lo, hi): lo + (i + ½)(hi − lo)/n.
pub fn interior_points(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (i as f64 + 0.5) * (hi - lo) / n as f64)
        .collect()
}

impl Default for HaConfig {
    fn default() -> Self {
        let ts = models::defaults::HA_SAMPLE_PERIOD_S;
        let fd = 150.0;
        Self {
            drive_frequency_hz: fd,
            sample_period_s: ts,
            step_duration_s: 0.05,
            steps_per_sample: 83,
            tau_p_s: interior_points(0.0, ts, 6),
            tau_s_s: interior_points(ts, 2.0 * ts, 6),
            tau_d_s: interior_points(0.0, 1.0 / fd, 5),
            shift_max_s: [100e-6, 10e-6, 100e-6],
            shift_fractions: vec![-1.0, -0.5, 0.5, 1.0],
            threads: 2,
        }
    }
}

impl HaConfig {
    fn validate(&self) -> Result<(), AnalysisError> {
        let pos = |v: f64| v > 0.0 && v.is_finite();
        if !(pos(self.drive_frequency_hz) && pos(self.sample_period_s) && pos(self.step_duration_s))
        {
            return Err(AnalysisError::Config("f_d, Ts and t_N must be positive"));
        }
        if self.sample_count() < 3 {
            return Err(AnalysisError::Config(
                "need at least 3 samples (t1, t2, y_d)",
            ));
        }
        if self.steps_per_sample == 0 || self.threads == 0 {
            return Err(AnalysisError::Config(
                "steps_per_sample and threads must be >= 1",
            ));
        }
        if !self.shift_max_s.iter().all(|v| pos(*v)) {
            return Err(AnalysisError::Config("shift_max_s must be positive"));
        }
        if self.shift_fractions.is_empty()
            || !self
                .shift_fractions
                .iter()
                .all(|f| *f != 0.0 && f.abs() <= 1.0)
        {
            return Err(AnalysisError::Config(
                "shift_fractions must be non-zero, in [-1, 1]",
            ));
        }
        Ok(())
    }

    /// Number of samples N = floor(t_N / Ts).
    pub fn sample_count(&self) -> usize {
        (self.step_duration_s / self.sample_period_s + 1e-9).floor() as usize
    }

    /// The grid: step Ts/steps_per_sample, to t_N-sample + max shift + 2 steps.
    fn grid(&self) -> Result<TimeGrid, AnalysisError> {
        let h = self.sample_period_s / self.steps_per_sample as f64;
        let t_last = self.sample_count() as f64 * self.sample_period_s;
        let margin = self.shift_max_s.iter().fold(0.0_f64, |a, b| a.max(*b));
        TimeGrid::new(h, t_last + margin + 2.0 * h)
    }

    /// Sample times t_1..t_N (s).
    pub fn sample_times(&self) -> Vec<f64> {
        (1..=self.sample_count())
            .map(|n| n as f64 * self.sample_period_s)
            .collect()
    }
}

/// The switching instants of (3.20): on on [0, τp), off to τs, then on for τd at the start of
/// every period 1/f_d: τp, τs, τs + τd, τs + 1/f_d, τs + 1/f_d + τd, … Instant i is the same
/// formula for every τ, so two schedules with the same `count` pair instant by instant.
/// The first `count` instants (s).
pub fn ha_instants(tau: [f64; 3], f_d: f64, count: usize) -> Vec<f64> {
    let [tp, ts, td] = tau;
    (0..count)
        .map(|i| match i {
            0 => tp,
            _ => {
                let k = (i - 1) / 2;
                ts + k as f64 / f_d + if (i - 1) % 2 == 1 { td } else { 0.0 }
            }
        })
        .collect()
}

/// The analysis of one grid point (τp, τs, τd).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaPoint {
    /// (τp, τs, τd) (s).
    pub tau_s: [f64; 3],
    /// Nominal (z_p, z_s, z_d): z(t1), z(t2), mean z(t3..t_N) (output units).
    pub z: [f64; 3],
    /// (CΔ(t1), CΔ(t2), mean CΔ(t3..t_N)) of (3.25b) (output units).
    pub c_delta: [f64; 3],
    /// Whether (3.28) holds for row (p, s, d) at every shift of that row.
    pub rows_ok: [bool; 3],
    /// Per row, min over shifts of |Δz| / (C Δ_DT + C Δ_IC): > 1 where (3.28)'s size test
    /// passes (∞ with zero uncertainty).
    pub min_ratio: [f64; 3],
    /// Per row, max over shifts of the (3.34) denominator (output units).
    pub gain_denominator: [f64; 3],
    /// False if a shifted schedule was not a valid on-off schedule (point left out).
    pub valid: bool,
}

impl HaPoint {
    /// In τ*: all three rows of (3.28) hold (so (3.21) holds at this point).
    pub fn in_region(&self) -> bool {
        self.valid && self.rows_ok.iter().all(|b| *b)
    }
}

/// Gain bounds (3.34), s per unit output error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HaGains {
    /// γp < this.
    pub gamma_p: f64,
    /// γs < this.
    pub gamma_s: f64,
    /// γd < this·f_d (this is the bound on the effective gain γd/f_d of (3.18)).
    pub gamma_d_over_fd: f64,
}

/// The result of [`analyze_ha`]: every point, the region and what (3.30)/(3.34) give, next to
/// the dissertation's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HaRegion {
    /// The configuration used.
    pub config: HaConfig,
    /// Every grid point, τp-major, then τs, then τd.
    pub points: Vec<HaPoint>,
    /// Points satisfying rows (p, s, d) of (3.28) separately.
    pub row_counts: [usize; 3],
    /// Points in τ* (all rows).
    pub region_count: usize,
    /// (3.30) over τ*: (lower, upper) = (min max(z + CΔ), max min(z − CΔ)); a candidate r
    /// exists iff lower < upper. `None` if τ* is empty.
    pub r_bounds: Option<(f64, f64)>,
    /// (3.34) over τ*; `None` if τ* is empty.
    pub gains: Option<HaGains>,
    /// What the dissertation reports.
    pub dissertation: DissertationHa,
}

impl HaRegion {
    /// Whether (3.30) leaves a non-empty range of r.
    pub fn r_range_nonempty(&self) -> bool {
        self.r_bounds.is_some_and(|(lo, hi)| lo < hi)
    }

    /// A side-by-side table of computed and reported figures.
    pub fn summary(&self) -> String {
        let d = &self.dissertation;
        let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
        let (lo, hi) = self
            .r_bounds
            .map_or((None, None), |(a, b)| (Some(a), Some(b)));
        format!(
            "points {} | region {} | rows p/s/d {}/{}/{}\n\
             quantity        computed   dissertation\n\
             r lower         {:>8}   {:.4}\n\
             r upper         {:>8}   {:.4}\n\
             gamma_p <       {:>8}   {:.4}\n\
             gamma_s <       {:>8}   {:.4}\n\
             gamma_d/f_d <   {:>8}   {:.4}",
            self.points.len(),
            self.region_count,
            self.row_counts[0],
            self.row_counts[1],
            self.row_counts[2],
            fmt(lo),
            d.r_range.0,
            fmt(hi),
            d.r_range.1,
            fmt(self.gains.map(|g| g.gamma_p)),
            d.gamma_p,
            fmt(self.gains.map(|g| g.gamma_s)),
            d.gamma_s,
            fmt(self.gains.map(|g| g.gamma_d_over_fd)),
            d.gamma_d_over_fd,
        )
    }
}

/// Shared, immutable inputs of the per-point work.
struct Ctx<'a> {
    an: BoundAnalyzer,
    cfg: &'a HaConfig,
    samples: Vec<f64>,
    nodes: Vec<usize>,
    count_cutoff_s: f64,
}

/// Per-schedule nominal outputs and bound at the samples.
struct Eval {
    schedule: OnOffSchedule,
    traj: crate::Trajectory,
    delta: crate::ErrorBound,
    /// z(t_n) and |C|Δ(t_n), n = 1..N.
    z: Vec<f64>,
    cd: Vec<f64>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

impl Ctx<'_> {
    fn eval(&self, tau: [f64; 3], count: usize) -> Result<Eval, AnalysisError> {
        let schedule = OnOffSchedule {
            initial_on: true,
            instants_s: ha_instants(tau, self.cfg.drive_frequency_hz, count),
        };
        let traj = self.an.trajectory(&schedule)?;
        let delta = self.an.error_bound(&traj, Solver::March);
        let c = self.an.model().model.c.as_slice().to_vec();
        let z = self.nodes.iter().map(|&j| traj.output(&c, j)).collect();
        let cd = self
            .nodes
            .iter()
            .map(|&j| self.an.output_bound(delta.at(j)))
            .collect();
        Ok(Eval {
            schedule,
            traj,
            delta,
            z,
            cd,
        })
    }

    /// (z_p, z_s, z_d) from samples.
    fn outputs(z: &[f64]) -> [f64; 3] {
        [z[0], z[1], mean(&z[2..])]
    }

    fn point(&self, tau: [f64; 3]) -> HaPoint {
        self.try_point(tau).unwrap_or(HaPoint {
            tau_s: tau,
            z: [f64::NAN; 3],
            c_delta: [f64::NAN; 3],
            rows_ok: [false; 3],
            min_ratio: [0.0; 3],
            gain_denominator: [f64::NAN; 3],
            valid: false,
        })
    }

    fn try_point(&self, tau: [f64; 3]) -> Result<HaPoint, AnalysisError> {
        let fd = self.cfg.drive_frequency_hz;
        // Instants up to the cutoff in iteration k; the same count in every shifted schedule.
        let count = (0..)
            .take_while(|&n| {
                let all = ha_instants(tau, fd, n + 1);
                all[n] <= self.count_cutoff_s
            })
            .count();
        let k = self.eval(tau, count)?;
        let zk = Self::outputs(&k.z);
        let cdk = [k.cd[0], k.cd[1], mean(&k.cd[2..])];
        let mut rows_ok = [true; 3];
        let mut min_ratio = [f64::INFINITY; 3];
        let mut gain_den = [0.0_f64; 3];
        for row in 0..3 {
            for &f in &self.cfg.shift_fractions {
                let d = f * self.cfg.shift_max_s[row];
                let mut tau1 = tau;
                tau1[row] += d;
                let k1 = self.eval(tau1, count)?;
                let cb = self.an.change_bound(
                    &k.schedule,
                    &k.traj,
                    &k1.schedule,
                    &k1.traj,
                    &k1.delta,
                )?;
                let unc: Vec<f64> = self
                    .samples
                    .iter()
                    .map(|&t| cb.at_sample(&self.an, t).map(|s| s.dt + s.ic))
                    .collect::<Result<_, _>>()?;
                let z1 = Self::outputs(&k1.z);
                let dz = z1[row] - zk[row];
                let (u, den) = match row {
                    0 => (unc[0], dz.abs() + k1.cd[0]),
                    1 => (
                        unc[1],
                        ((z1[1] - z1[0]) - (zk[1] - zk[0])).abs() + k1.cd[1] + k1.cd[0],
                    ),
                    _ => (mean(&unc[2..]), dz.abs() + mean(&k1.cd[2..])),
                };
                // Right direction: y_p, y_d rise with their times; y_s falls as τs grows.
                let sign = if row == 1 { -1.0 } else { 1.0 };
                let direction = sign * dz / d > 0.0;
                rows_ok[row] &= direction && dz.abs() > u;
                min_ratio[row] = min_ratio[row].min(dz.abs() / u);
                gain_den[row] = gain_den[row].max(den);
            }
        }
        Ok(HaPoint {
            tau_s: tau,
            z: zk,
            c_delta: cdk,
            rows_ok,
            min_ratio,
            gain_denominator: gain_den,
            valid: true,
        })
    }
}

/// Runs the HA convergence analysis of §3.3.3 for `preset` (nominal model and (3.4) bounds)
/// under the input law (3.20), y_p = y(t1), y_s = y(t2), y_d = mean y(t3..t_N):
///
/// 1. at every (τp, τs, τd) of the grid, x^k and Δ^k (3.25b); for every row and shift, x^{k+1},
///    Δ^{k+1}, and Δ_DT, Δ_IC (3.27); criterion (3.28) → τ* where (3.21) holds;
/// 2. (3.30): r lower = min over τ* of max(z_p + CΔ(t1), z_s + CΔ(t2), z_d + CΔ_d),
///    r upper = max over τ* of min(z_p − CΔ(t1), z_s − CΔ(t2), z_d − CΔ_d);
/// 3. (3.34): γ < δτ_max / max over τ* and shifts of the row's denominator (×f_d for γd).
///
/// Work is shared by `config.threads` scoped threads, one grid point at a time; the result
/// does not depend on the thread count.
pub fn analyze_ha(preset: &JointPreset, config: &HaConfig) -> Result<HaRegion, AnalysisError> {
    analyze_ha_with_progress(preset, config, &|_, _| {})
}

/// [`analyze_ha`], calling `progress(done, total)` from the workers after every grid point.
pub fn analyze_ha_with_progress(
    preset: &JointPreset,
    config: &HaConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<HaRegion, AnalysisError> {
    config.validate()?;
    let grid = config.grid()?;
    let an = BoundAnalyzer::new(BoundModel::from_preset(preset), grid);
    let samples = config.sample_times();
    let nodes = samples
        .iter()
        .map(|&t| grid.node_of(t))
        .collect::<Result<Vec<_>, _>>()?;
    let ctx = Ctx {
        an,
        cfg: config,
        count_cutoff_s: grid.end() - 1e-12,
        samples,
        nodes,
    };
    let taus: Vec<[f64; 3]> = config
        .tau_p_s
        .iter()
        .flat_map(|&p| {
            config
                .tau_s_s
                .iter()
                .flat_map(move |&s| config.tau_d_s.iter().map(move |&d| [p, s, d]))
        })
        .collect();
    let points = run_points(&ctx, &taus, config.threads, progress);
    let region: Vec<&HaPoint> = points.iter().filter(|p| p.in_region()).collect();
    let row_counts = [0, 1, 2].map(|r| points.iter().filter(|p| p.valid && p.rows_ok[r]).count());
    let r_bounds = (!region.is_empty()).then(|| {
        let lo = region
            .iter()
            .map(|p| {
                (0..3)
                    .map(|i| p.z[i] + p.c_delta[i])
                    .fold(f64::MIN, f64::max)
            })
            .fold(f64::INFINITY, f64::min);
        let hi = region
            .iter()
            .map(|p| {
                (0..3)
                    .map(|i| p.z[i] - p.c_delta[i])
                    .fold(f64::MAX, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    });
    let gains = (!region.is_empty()).then(|| {
        let den = |r: usize| {
            region
                .iter()
                .map(|p| p.gain_denominator[r])
                .fold(0.0, f64::max)
        };
        HaGains {
            gamma_p: config.shift_max_s[0] / den(0),
            gamma_s: config.shift_max_s[1] / den(1),
            gamma_d_over_fd: config.shift_max_s[2] / den(2),
        }
    });
    Ok(HaRegion {
        config: config.clone(),
        region_count: region.len(),
        points,
        row_counts,
        r_bounds,
        gains,
        dissertation: DISSERTATION_HA,
    })
}

/// Every point of `taus` on `threads` workers that take the next point as they finish one
/// (points cost very different amounts: invalid ones stop early), back in `taus` order.
fn run_points(
    ctx: &Ctx<'_>,
    taus: &[[f64; 3]],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<HaPoint> {
    crate::par::map_in_order(taus, threads, progress, |t| ctx.point(*t))
}
