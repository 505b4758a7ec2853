//! The one worker pool: batches of co-simulations (sweep seeds, energy-planning grid points)
//! run on [`analysis::par::map_in_order`], the map the grid analyses use, with a progress bar
//! and the `--jobs` default.

use anyhow::{Result, bail};
use indicatif::ProgressBar;

/// Workers for `--jobs`: the number given, else the number of cores; at least one.
pub fn jobs(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
        .max(1)
}

/// `f` over `items` on `jobs` workers, results in item order; `bar` counts finished items.
pub fn map<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    bar: &ProgressBar,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    analysis::par::map_in_order(items, jobs, &|done, _| bar.set_position(done as u64), f)
}

/// Every result of a batch of `what` (e.g. "co-simulations"), or one error listing each
/// failed item's message: a batch is reported whole, never by its first failure alone.
pub fn all_ok<R>(outcomes: Vec<std::result::Result<R, String>>, what: &str) -> Result<Vec<R>> {
    let total = outcomes.len();
    let (mut ok, mut failed) = (Vec::with_capacity(total), Vec::new());
    for o in outcomes {
        match o {
            Ok(r) => ok.push(r),
            Err(e) => failed.push(e),
        }
    }
    if !failed.is_empty() {
        bail!(
            "{} of {total} {what} failed:\n{}",
            failed.len(),
            failed.join("\n")
        );
    }
    Ok(ok)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_batch_with_failures_names_each_and_counts_them() {
        let e = super::all_ok(
            vec![Ok(1), Err("seed 2: no".into()), Err("seed 3: no".into())],
            "runs",
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "2 of 3 runs failed:\nseed 2: no\nseed 3: no");
        assert_eq!(
            super::all_ok(vec![Ok::<_, String>(1), Ok(2)], "runs").unwrap(),
            vec![1, 2]
        );
    }
}
