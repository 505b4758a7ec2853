//! The grid analyses' work sharing: `threads` workers take the next item as they finish one
//! (items cost very different amounts: invalid grid points stop early) and the results come
//! back in item order, so the output does not depend on the thread count. The launcher runs
//! its batches of co-simulations (sweeps, energy planning) on the same map.

use std::sync::atomic::{AtomicUsize, Ordering};

/// `f` over `items` on up to `threads` workers, in `items` order; `progress(done, total)`
/// after each item.
pub fn map_in_order<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let total = items.len();
    let (next, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let mut parts: Vec<(usize, R)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads.clamp(1, total.max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= total {
                            break out;
                        }
                        out.push((i, f(&items[i])));
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("analysis worker panicked"))
            .collect()
    });
    parts.sort_by_key(|(i, _)| *i);
    parts.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_item_order_for_any_thread_count() {
        let items: Vec<u64> = (0..100).collect();
        let seen = AtomicUsize::new(0);
        let progress = |_: usize, _: usize| {
            seen.fetch_add(1, Ordering::Relaxed);
        };
        for threads in [1, 2, 5] {
            let out = map_in_order(&items, threads, &progress, |x| x * x);
            assert_eq!(out, items.iter().map(|x| x * x).collect::<Vec<_>>());
        }
        assert_eq!(seen.load(Ordering::Relaxed), 300);
        assert!(map_in_order(&[] as &[u64], 2, &progress, |x| *x).is_empty());
    }
}
