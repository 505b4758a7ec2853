//! What the latency grid says about a controller: its tolerated latency (the largest latency
//! of the grid up to which it still converges within 10 % of its zero-latency effort and ends
//! within its tolerance as often as at zero latency) and the budget verdict (does its
//! implementation's tail fit that latency?). Pure functions of the measured cells.

use serde::Serialize;

/// How much worse than at zero latency a controller may converge and still "tolerate" a
/// latency: 10 % (issue 15).
pub const TOLERATED_RATIO: f64 = 1.1;

/// What a line's convergence effort is measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Measure {
    /// Iterations to converge by the controller's own criterion (HA, SAA, the robot's slowest
    /// joint): an iterative controller converges over iterations.
    Iterations,
    /// RMS error of the noise-free output over the closed-loop iteration (LQG, PWM): a
    /// per-sample feedback converges within one iteration and reports no iteration count.
    RmsError,
}

/// One latency of one line, aggregated over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub latency_s: f64,
    pub seeds: usize,
    /// Share of seeds that converged (Iterations: the controller's criterion; RmsError: every
    /// run has a finite RMS error).
    pub fraction_converged: f64,
    /// Mean over converged seeds (Iterations only).
    pub mean_iterations_to_converge: Option<f64>,
    /// Mean RMS error of the noise-free output in the closed-loop iteration (RmsError only).
    pub mean_rms_error: Option<f64>,
    /// Mean energy through the iteration of convergence (µJ) over converged seeds.
    pub mean_energy_to_converge_uj: Option<f64>,
    /// Mean final error (noise-free where the plant probes it).
    pub mean_final_error: Option<f64>,
    /// Share of seeds whose final error is within the controller's tolerance; `None` when
    /// the controller has no tolerance (LQG, PWM).
    pub fraction_within_tolerance: Option<f64>,
    /// Robot only: mean forward speed (mm/s).
    pub mean_speed_mm_s: Option<f64>,
}

impl Cell {
    /// The effort the tolerance compares.
    pub fn effort(&self, m: Measure) -> Option<f64> {
        match m {
            Measure::Iterations => self.mean_iterations_to_converge,
            Measure::RmsError => self.mean_rms_error,
        }
    }
}

/// The tolerated latency of a line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerated {
    /// The largest grid latency (s) up to which every cell converges as often as at zero
    /// latency with an effort within [`TOLERATED_RATIO`] of zero latency's, and ends within
    /// the tolerance as often as at zero latency; `None` if the zero-latency cell itself did
    /// not converge or no seed of it ended within the tolerance.
    pub latency_s: Option<f64>,
    /// The first grid latency past it (s): the tolerated latency lies in
    /// [`latency_s`, `first_failing_s`). `None`: the whole grid was tolerated (a lower bound).
    pub first_failing_s: Option<f64>,
}

/// The tolerated latency over `cells` (sorted by latency, the first at zero).
pub fn tolerated(cells: &[Cell], m: Measure) -> Tolerated {
    let none = Tolerated {
        latency_s: None,
        first_failing_s: None,
    };
    let Some(zero) = cells.first().filter(|c| c.latency_s == 0.0) else {
        return none;
    };
    let (Some(base), f0) = (zero.effort(m), zero.fraction_converged) else {
        return none;
    };
    // Converging fast to the wrong place is no tolerance (issue 25: SAA converged at 198.5 ms
    // but ended 7× the tolerance away).
    let w0 = zero.fraction_within_tolerance;
    if f0 == 0.0 || w0 == Some(0.0) {
        return none;
    }
    let ok = |c: &Cell| {
        c.fraction_converged >= f0
            && c.effort(m).is_some_and(|e| e <= TOLERATED_RATIO * base)
            && w0.is_none_or(|w0| c.fraction_within_tolerance.is_some_and(|w| w >= w0))
    };
    let mut last = zero.latency_s;
    for c in &cells[1..] {
        if !ok(c) {
            return Tolerated {
                latency_s: Some(last),
                first_failing_s: Some(c.latency_s),
            };
        }
        last = c.latency_s;
    }
    Tolerated {
        latency_s: Some(last),
        first_failing_s: None,
    }
}

/// One row of the budget table.
#[derive(Debug, Clone, Serialize)]
pub struct Budget {
    pub line: String,
    /// Largest p99.9 of the controller's compute time over the zero-latency runs (ns).
    pub compute_p999_ns: Option<u64>,
    /// Largest compute time seen (ns).
    pub compute_max_ns: Option<u64>,
    /// Largest p99.9 of the lockstep round trip over the same runs (ns).
    pub round_trip_p999_ns: Option<u64>,
    pub tolerated: Tolerated,
    /// compute p99.9 + round trip p99.9 ≤ tolerated latency; `None` if nothing was
    /// tolerated or nothing measured.
    pub fits: Option<bool>,
}

impl Budget {
    pub fn new(
        line: &str,
        compute_p999_ns: Option<u64>,
        compute_max_ns: Option<u64>,
        round_trip_p999_ns: Option<u64>,
        tolerated: Tolerated,
    ) -> Self {
        let need = compute_p999_ns.zip(round_trip_p999_ns).map(|(c, r)| c + r);
        let fits = need
            .zip(tolerated.latency_s)
            .map(|(n, l)| n as f64 * 1e-9 <= l);
        Budget {
            line: line.to_owned(),
            compute_p999_ns,
            compute_max_ns,
            round_trip_p999_ns,
            tolerated,
            fits,
        }
    }
}

/// Whether the effort never decreases with latency over the cells (the monotonicity the
/// issue expects; a measured exception is reported, not hidden).
pub fn non_decreasing(cells: &[Cell], m: Measure) -> bool {
    let e: Vec<f64> = cells
        .iter()
        .map(|c| {
            if c.fraction_converged > 0.0 {
                c.effort(m).unwrap_or(f64::INFINITY)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    e.windows(2).all(|w| w[1] >= w[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(l: f64, f: f64, it: Option<f64>) -> Cell {
        Cell {
            latency_s: l,
            seeds: 2,
            fraction_converged: f,
            mean_iterations_to_converge: it,
            mean_rms_error: it,
            mean_energy_to_converge_uj: None,
            mean_final_error: None,
            fraction_within_tolerance: None,
            mean_speed_mm_s: None,
        }
    }

    fn ending(c: Cell, within: f64) -> Cell {
        Cell {
            fraction_within_tolerance: Some(within),
            ..c
        }
    }

    #[test]
    fn tolerated_is_the_last_latency_within_ten_percent() {
        let cells = [
            cell(0.0, 1.0, Some(10.0)),
            cell(0.1, 1.0, Some(10.0)),
            cell(0.2, 1.0, Some(11.0)),
            cell(0.3, 1.0, Some(11.5)),
            cell(0.4, 1.0, Some(10.0)),
        ];
        let t = tolerated(&cells, Measure::Iterations);
        assert_eq!((t.latency_s, t.first_failing_s), (Some(0.2), Some(0.3)));
        // A lost seed fails the cell, whatever its mean.
        let cells = [cell(0.0, 1.0, Some(10.0)), cell(0.1, 0.5, Some(9.0))];
        let t = tolerated(&cells, Measure::Iterations);
        assert_eq!((t.latency_s, t.first_failing_s), (Some(0.0), Some(0.1)));
        // The whole grid tolerated: a lower bound.
        let t = tolerated(&cells[..1], Measure::RmsError);
        assert_eq!((t.latency_s, t.first_failing_s), (Some(0.0), None));
        // Nothing converged at zero latency: nothing to compare with.
        let t = tolerated(&[cell(0.0, 0.0, None)], Measure::Iterations);
        assert_eq!(t.latency_s, None);
    }

    /// Issue 25: SAA at 198.5 ms converged in every seed within 10 % of zero latency's
    /// iterations but ended 7× the tolerance away; that is not tolerated.
    #[test]
    fn converging_but_ending_outside_the_tolerance_is_not_tolerated() {
        let cells = [
            ending(cell(0.0, 1.0, Some(13.0)), 1.0),
            ending(cell(0.1982, 1.0, Some(13.0)), 1.0),
            ending(cell(0.1985, 1.0, Some(13.3)), 0.0),
            ending(cell(0.199, 0.0, None), 0.0),
        ];
        let t = tolerated(&cells, Measure::Iterations);
        assert_eq!(
            (t.latency_s, t.first_failing_s),
            (Some(0.1982), Some(0.1985))
        );
        // As often as at zero latency: a seed that misses there may miss everywhere.
        let cells = [
            ending(cell(0.0, 1.0, Some(13.0)), 2.0 / 3.0),
            ending(cell(0.1, 1.0, Some(13.0)), 2.0 / 3.0),
            ending(cell(0.2, 1.0, Some(13.0)), 1.0 / 3.0),
        ];
        let t = tolerated(&cells, Measure::Iterations);
        assert_eq!((t.latency_s, t.first_failing_s), (Some(0.1), Some(0.2)));
        // No seed ends within the tolerance even at zero latency: nothing is tolerated.
        let t = tolerated(
            &[ending(cell(0.0, 1.0, Some(13.0)), 0.0)],
            Measure::Iterations,
        );
        assert_eq!(t.latency_s, None);
    }

    #[test]
    fn the_budget_fits_when_the_tail_is_below_the_tolerated_latency() {
        let t = Tolerated {
            latency_s: Some(100e-6),
            first_failing_s: Some(200e-6),
        };
        let b = Budget::new("x", Some(40_000), Some(90_000), Some(50_000), t);
        assert_eq!(b.fits, Some(true));
        let b = Budget::new("x", Some(60_000), None, Some(50_000), t);
        assert_eq!(b.fits, Some(false));
        let none = Tolerated {
            latency_s: None,
            first_failing_s: None,
        };
        assert_eq!(Budget::new("x", Some(1), None, Some(1), none).fits, None);
    }

    #[test]
    fn monotonicity_counts_never_converging_as_infinite_effort() {
        let up = [
            cell(0.0, 1.0, Some(3.0)),
            cell(0.1, 1.0, Some(4.0)),
            cell(0.2, 0.0, None),
        ];
        assert!(non_decreasing(&up, Measure::Iterations));
        let down = [
            cell(0.0, 1.0, Some(3.0)),
            cell(0.1, 0.0, None),
            cell(0.2, 1.0, Some(4.0)),
        ];
        assert!(!non_decreasing(&down, Measure::Iterations));
    }
}
