//! Issue 16, defect 2: a blocking wait must never miss a ring. Several notifiers ring one
//! iceoryx2 doorbell concurrently (as the controllers ring the plant's); the sleeper acks every
//! ring it has seen after each wait. A wait that starts while a completed ring is unacked has a
//! ring pending and must return `true`: one that times out instead is a lost wake-up (before the
//! fix, iceoryx2's notification state could stay NOTIFIED with an empty socket, and every later
//! wait timed out while notifiers skipped sending). Counted, not timed. The race's window is
//! narrow (a few hundred ns per wake-up), so this regular-size run rarely hits it on the old
//! code; the deterministic reproduction is the doorbell's unit test
//! (`a_swallowed_datagram_does_not_make_later_rings_time_out`), the long run the ignored soak.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use iceoryx2::prelude::ipc;
use ipc_types::transport::iox;

/// Ringing threads (the plant's doorbell is rung by every controller process).
const NOTIFIERS: usize = 3;

/// Per notifier: rings requested (set before ringing), rings completed (set after), and the
/// requests the sleeper acknowledged.
#[derive(Default)]
struct Slot {
    requested: AtomicU64,
    completed: AtomicU64,
    acked: AtomicU64,
}

/// Runs `rounds` acked rings per notifier; returns (waits, lost wake-ups).
fn hammer(rounds: u64) -> (u64, u64) {
    iox::quiet_logs();
    let name = format!(
        "piezogait/doorbell-test-{}-{rounds}/wake",
        std::process::id()
    );
    let node = iox::create_node::<ipc::Service>("doorbell-test-sleeper").unwrap();
    let (_event, mut door) = iox::doorbell(&node, &name).unwrap();
    let slots: Arc<Vec<Slot>> = Arc::new((0..NOTIFIERS).map(|_| Slot::default()).collect());
    let stop = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(std::sync::Barrier::new(NOTIFIERS + 1));
    let threads: Vec<_> = (0..NOTIFIERS)
        .map(|i| {
            let (slots, stop, ready, name) =
                (slots.clone(), stop.clone(), ready.clone(), name.clone());
            std::thread::spawn(move || {
                let node = iox::create_node::<ipc::Service>(&format!("doorbell-test-{i}")).unwrap();
                let (_event, mut bell) = iox::bell(&node, &name).unwrap();
                ready.wait();
                let s = &slots[i];
                let mut x = 0x9e37_79b9_7f4a_7c15u64 ^ (i as u64 + 1);
                for k in 1..=rounds {
                    // A random pause (0–20 µs), so rings land anywhere in the sleeper's wake-up
                    // and drain, as the controllers' answers do.
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let until = std::time::Instant::now() + Duration::from_nanos(x % 20_000);
                    while std::time::Instant::now() < until {
                        std::hint::spin_loop();
                    }
                    s.requested.store(k, Ordering::SeqCst);
                    bell.ring().unwrap();
                    s.completed.store(k, Ordering::SeqCst);
                    while s.acked.load(Ordering::SeqCst) < k {
                        if stop.load(Ordering::SeqCst) {
                            return;
                        }
                        std::hint::spin_loop();
                    }
                }
            })
        })
        .collect();
    ready.wait();
    let (mut waits, mut lost) = (0, 0);
    let done = |s: &Slot| s.acked.load(Ordering::SeqCst) >= rounds;
    while !slots.iter().all(done) {
        // A completed, unacked ring was not drained by an earlier wait (every ring drained
        // there was requested before the drain, so acked below): it is pending now.
        let pending = slots
            .iter()
            .any(|s| s.completed.load(Ordering::SeqCst) > s.acked.load(Ordering::SeqCst));
        let rung = door.wait(Duration::from_millis(200)).unwrap();
        waits += 1;
        if pending && !rung {
            lost += 1;
            if lost >= 3 {
                break;
            }
        }
        for s in slots.iter() {
            let r = s.requested.load(Ordering::SeqCst);
            s.acked.fetch_max(r, Ordering::SeqCst);
        }
    }
    stop.store(true, Ordering::SeqCst);
    for t in threads {
        t.join().unwrap();
    }
    (waits, lost)
}

#[test]
fn concurrent_rings_never_leave_a_wait_to_time_out() {
    let (waits, lost) = hammer(20_000);
    println!("{waits} waits, {lost} lost wake-ups");
    assert_eq!(
        lost, 0,
        "{lost} waits timed out with a ring pending ({waits} waits)"
    );
}

/// The soak of the same (`cargo test --release -p ipc-types --test doorbell -- --ignored`):
/// `DOORBELL_SOAK_ROUNDS` rings per notifier (default 2 000 000, about 3 minutes).
#[test]
#[ignore]
fn soak_concurrent_rings() {
    let rounds = std::env::var("DOORBELL_SOAK_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2_000_000);
    let (waits, lost) = hammer(rounds);
    println!(
        "{rounds} rings per notifier, {NOTIFIERS} notifiers: {waits} waits, {lost} lost wake-ups"
    );
    assert_eq!(
        lost, 0,
        "{lost} waits timed out with a ring pending ({waits} waits)"
    );
}
