//! SIGINT and SIGTERM while runs' processes are supervised (issue 16, defect 4): the handler
//! only records the signal; every supervision loop sees it, stops its children and returns
//! [`Interrupted`]. Outside supervision the previous dispositions are back, so Ctrl-C behaves
//! as usual elsewhere.

use std::sync::Mutex;
use std::sync::atomic::{AtomicI32, Ordering};

/// The signal received during supervision (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// Supervisions running, and the dispositions saved by the first of them.
static ACTIVE: Mutex<(usize, Option<[libc::sigaction; 2]>)> = Mutex::new((0, None));

const SIGNALS: [libc::c_int; 2] = [libc::SIGINT, libc::SIGTERM];

extern "C" fn record(signal: libc::c_int) {
    // Async-signal-safe: one atomic store.
    RECEIVED.store(signal, Ordering::SeqCst);
}

/// The run was stopped by a signal to the launcher: its processes were stopped and what they
/// left in shared memory removed. Callers remove the run's staging directory and exit non-zero
/// (128 + [`Interrupted::signal`] by convention).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("interrupted by {}: stopped the run's processes", signal_name(*.signal))]
pub struct Interrupted {
    /// The signal number (2 SIGINT, 15 SIGTERM).
    pub signal: i32,
}

pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// SIGINT and SIGTERM are recorded while this guard lives (nested guards share the handlers).
pub struct Guard(());

impl Guard {
    pub fn install() -> Guard {
        let mut active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        if active.0 == 0 {
            // SAFETY: sigaction with a handler that only stores to an atomic; the old
            // dispositions are written into zeroed structs we own.
            unsafe {
                let mut new: libc::sigaction = std::mem::zeroed();
                new.sa_sigaction = record as extern "C" fn(libc::c_int) as libc::sighandler_t;
                libc::sigemptyset(&mut new.sa_mask);
                let mut old: [libc::sigaction; 2] = std::mem::zeroed();
                for (s, o) in SIGNALS.iter().zip(old.iter_mut()) {
                    libc::sigaction(*s, &new, o);
                }
                active.1 = Some(old);
            }
        }
        active.0 += 1;
        Guard(())
    }

    /// The signal received so far, if any.
    pub fn received(&self) -> Option<Interrupted> {
        match RECEIVED.load(Ordering::SeqCst) {
            0 => None,
            signal => Some(Interrupted { signal }),
        }
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        let mut active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        active.0 -= 1;
        if active.0 == 0
            && let Some(old) = active.1.take()
        {
            for (s, o) in SIGNALS.iter().zip(old.iter()) {
                // SAFETY: restores the dispositions saved by `install`.
                unsafe { libc::sigaction(*s, o, std::ptr::null_mut()) };
            }
        }
    }
}
