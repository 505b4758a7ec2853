//! The aggregate of a sweep's runs: medians, nearest-rank percentiles and fractions.

use super::{Aggregate, SeedResult};

pub(super) fn percentile(sorted: &[u64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    // Nearest-rank percentile.
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1] as f64)
}

pub(super) fn median(sorted: &[u64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2] as f64),
        // Each half in f64: the two counts' sum may not fit a u64.
        _ => Some(sorted[n / 2 - 1] as f64 / 2.0 + sorted[n / 2] as f64 / 2.0),
    }
}

pub(super) fn aggregate(rs: &[SeedResult]) -> Aggregate {
    let n = rs.len().max(1) as f64;
    let sorted = |f: &dyn Fn(&SeedResult) -> Option<u64>| {
        let mut v: Vec<u64> = rs.iter().filter_map(f).collect();
        v.sort_unstable();
        v
    };
    let conv = sorted(&|r| r.iterations_to_converge);
    let first = sorted(&|r| r.first_within);
    let applied = sorted(&|r| r.first_within_applied);
    let meas = sorted(&|r| Some(r.measurements_used));
    Aggregate {
        median: median(&conv),
        p90: percentile(&conv, 0.9),
        fraction_converged: conv.len() as f64 / n,
        fraction_end_within: rs.iter().filter(|r| r.end_within).count() as f64 / n,
        first_within_median: median(&first),
        first_within_p90: percentile(&first, 0.9),
        fraction_reached: first.len() as f64 / n,
        first_within_applied_median: median(&applied),
        first_within_applied_p90: percentile(&applied, 0.9),
        fraction_reached_applied: applied.len() as f64 / n,
        measurements_median: median(&meas),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<u64> = (1..=10).collect();
        assert_eq!(median(&v), Some(5.5));
        assert_eq!(percentile(&v, 0.9), Some(9.0));
        assert_eq!(percentile(&v, 1.0), Some(10.0));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3]), Some(3.0));
        // The sum of the middle two overflows a u64 (it wrapped to a median of 4).
        assert!(median(&[10, u64::MAX]).unwrap() > 9.2e18);
    }
}
