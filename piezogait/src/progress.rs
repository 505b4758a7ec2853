//! Progress on long runs: a bar on a terminal, nothing otherwise (logs stay clean).

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps labelled `what` on a terminal; a hidden one otherwise.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {msg} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.set_message(what.to_owned());
    b
}

/// Runs `f`, which reports `(done, total)` grid points to the progress callback it is given,
/// under a "grid points" bar; returns its result and the seconds it took.
pub fn grid<R>(f: impl FnOnce(&(dyn Fn(usize, usize) + Sync)) -> R) -> (R, f64) {
    let bar = bar(0, "grid points");
    let start = std::time::Instant::now();
    let r = f(&|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    let secs = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    (r, secs)
}
