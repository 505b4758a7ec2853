//! [`IoxDoorbell`]: where a process sleeps until a peer rings its iceoryx2 event service.
//!
//! # Why the listener waits itself (issue 16, defect 2)
//!
//! iceoryx2-cal 0.10's event (`src/event/common.rs`) keeps a shared `notification_state`
//! (IDLE → PENDING → NOTIFIED) so that a notifier sends a datagram only when the listener is
//! not already notified: `Notifier::notify` sends nothing while the state is NOTIFIED. The
//! listener's `drain_events` sets NOTIFIED → IDLE *before* it empties the socket, so a notify
//! landing between the two leaves the state NOTIFIED with its datagram swallowed. From then on
//! no notifier sends anything. A WaitSet sleeps in `epoll_wait` on the socket and only calls
//! the listener when the socket is readable, which it never is again: every wait became a full
//! timeout slice (50 ms per rendezvous, never recovering). The listener's own `timed_wait`
//! starts by taking a NOTIFIED state back to IDLE before it sleeps, so a swallowed datagram
//! costs at most one early return. Waiting on the listener directly also needs no WaitSet,
//! no self-referential struct and no `unsafe` (and the WaitSet allocated a `Vec` per wait).

use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;

use super::{EventFactory, io};
use crate::transport::{Doorbell, TransportError};

/// A process's wake-up point: its event listener.
pub struct IoxDoorbell {
    listener: Listener<ipc::Service>,
}

impl IoxDoorbell {
    pub fn new(factory: &EventFactory<ipc::Service>, name: &str) -> Result<Self, TransportError> {
        let listener = factory
            .listener_builder()
            .create()
            .map_err(|e| io(name, e))?;
        Ok(IoxDoorbell { listener })
    }
}

impl Doorbell for IoxDoorbell {
    fn wait(&mut self, timeout: Duration) -> Result<bool, String> {
        // iceoryx2 0.10 sleeps in `recvfrom` with SO_RCVTIMEO set to the timeout cut to whole
        // microseconds, and a zero SO_RCVTIMEO means "no timeout": a wait of less than 1 µs
        // (`Duration::ZERO`, or a deadline's last remainder) would sleep until the next ring,
        // for ever if none comes. Those only look.
        let waited = if timeout < Duration::from_micros(1) {
            self.listener.try_wait(|_| {})
        } else {
            // Returns at once with what is pending (also after a swallowed datagram: see the
            // module doc), else sleeps in the kernel until a notifier rings or `timeout` passes.
            self.listener.timed_wait(|_| {}, timeout)
        };
        waited
            .map(|n| n > 0)
            .map_err(|e| format!("wait failed: {e:?}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::Bell;
    use crate::transport::iox::{IoxBell, create_node, open_event};

    /// Reads the datagram waiting on the listener's socket behind iceoryx2's back, as the
    /// listener's own `empty_buffer` does when a notify lands between its state reset and the
    /// read (the race of the module doc): the state stays NOTIFIED, the socket is empty.
    fn swallow_datagram(door: &IoxDoorbell) -> bool {
        let mut buf = [0u8; 32];
        // SAFETY: the descriptor belongs to the listener, which outlives this call; recv only
        // writes into `buf`, within its length.
        let n = unsafe {
            let fd = door.listener.file_descriptor().native_handle();
            libc::recv(fd, buf.as_mut_ptr().cast(), buf.len(), libc::MSG_DONTWAIT)
        };
        n > 0
    }

    /// Issue 16, defect 2, made deterministic: after a swallowed datagram every notifier skips
    /// sending (the state is NOTIFIED), and the doorbell must still wake for the next ring.
    /// A doorbell that sleeps on the socket (the WaitSet) timed out here for ever after.
    #[test]
    fn a_swallowed_datagram_does_not_make_later_rings_time_out() {
        crate::transport::iox::quiet_logs();
        let name = format!("piezogait/doorbell-unit-{}/wake", std::process::id());
        let node = create_node::<ipc::Service>("doorbell-unit").unwrap();
        let event = open_event(&node, &name).unwrap();
        let mut door = IoxDoorbell::new(&event, &name).unwrap();
        let mut bell = IoxBell::new(&event, &name).unwrap();
        bell.ring().unwrap();
        assert!(swallow_datagram(&door), "the ring sent a datagram");
        let wait = Duration::from_millis(500);
        for round in 0..3 {
            bell.ring().unwrap();
            // Count the waits until one reports the ring; each healthy wait returns at once.
            let waits = (1..=3).find(|_| door.wait(wait).unwrap());
            assert!(waits.is_some(), "round {round}: the ring was never seen");
        }
        // Healthy again: nothing pending, a wait times out without a ring.
        assert!(!door.wait(Duration::from_millis(20)).unwrap());
    }

    /// A wait shorter than iceoryx2's microsecond timeout (zero, or a deadline's last
    /// nanoseconds) only looks: with nothing pending it reports no ring instead of sleeping
    /// until one comes (`piezogait inject` hung here for good when its ack came late).
    #[test]
    fn a_wait_of_less_than_a_microsecond_never_sleeps_for_ever() {
        crate::transport::iox::quiet_logs();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let name = format!("piezogait/doorbell-unit-{}/zero", std::process::id());
            let node = create_node::<ipc::Service>("doorbell-zero").unwrap();
            let event = open_event(&node, &name).unwrap();
            let mut door = IoxDoorbell::new(&event, &name).unwrap();
            let mut bell = IoxBell::new(&event, &name).unwrap();
            let idle = [Duration::ZERO, Duration::from_nanos(999)].map(|t| door.wait(t).unwrap());
            bell.ring().unwrap();
            let rung = door.wait(Duration::ZERO).unwrap();
            tx.send((idle, rung)).unwrap();
        });
        // A hang guard, not a timing: the waits either return or never do.
        let (idle, rung) = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("a zero-length wait slept until a ring that never came");
        assert_eq!(idle, [false, false]);
        assert!(
            rung,
            "a pending ring was not reported by a zero-length wait"
        );
    }
}
