//! The one worker pool: batches of co-simulations (sweep seeds, energy-planning grid points)
//! run on [`analysis::par::map_in_order`], the map the grid analyses use, with a progress bar
//! and the `--jobs` default.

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
