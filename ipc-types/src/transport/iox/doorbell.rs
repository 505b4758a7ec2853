//! [`IoxDoorbell`]: where a process sleeps until a peer rings its iceoryx2 event service. The
//! only `unsafe` of the transports: a WaitSet's guard borrows the WaitSet and the listener.

use std::mem::ManuallyDrop;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;

use super::{EventFactory, io};
use crate::transport::{Doorbell, TransportError};

/// A process's wake-up point: its event listener attached to a WaitSet for the life of the
/// doorbell.
///
/// The WaitSet's guard borrows both the WaitSet and the listener, so the three must live
/// together: they are boxed (their addresses never move) and torn down in order in `Drop`.
/// A WaitSet built per wait instead costs a reactor set-up on every rendezvous (measured:
/// blocking round trip 40 µs instead of 24 µs).
pub struct IoxDoorbell {
    guard: ManuallyDrop<WaitSetGuard<'static, 'static, ipc::Service>>,
    waitset: *mut WaitSet<ipc::Service>,
    listener: *mut Listener<ipc::Service>,
}

impl IoxDoorbell {
    pub fn new(factory: &EventFactory<ipc::Service>, name: &str) -> Result<Self, TransportError> {
        let listener = factory
            .listener_builder()
            .create()
            .map_err(|e| io(name, e))?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| io(name, e))?;
        let listener = Box::into_raw(Box::new(listener));
        let waitset = Box::into_raw(Box::new(waitset));
        // SAFETY: both boxes stay allocated, unmoved, until `drop`, which drops the guard
        // first; nothing else borrows them.
        let attached = unsafe { (*waitset).attach_notification(&*listener) };
        match attached {
            Ok(guard) => Ok(IoxDoorbell {
                guard: ManuallyDrop::new(guard),
                waitset,
                listener,
            }),
            Err(e) => {
                // SAFETY: no guard exists; the boxes are reclaimed exactly once.
                unsafe {
                    drop(Box::from_raw(waitset));
                    drop(Box::from_raw(listener));
                }
                Err(io(name, e))
            }
        }
    }
}

impl Drop for IoxDoorbell {
    fn drop(&mut self) {
        // SAFETY: the guard (which borrows both boxes) goes first, then the boxes, once.
        unsafe {
            ManuallyDrop::drop(&mut self.guard);
            drop(Box::from_raw(self.waitset));
            drop(Box::from_raw(self.listener));
        }
    }
}

impl Doorbell for IoxDoorbell {
    fn wait(&mut self, timeout: Duration) -> Result<bool, String> {
        // SAFETY: the boxes live as long as `self` (see `new` and `drop`).
        let (waitset, listener) = unsafe { (&*self.waitset, &*self.listener) };
        // Sleeps in the kernel until a notifier rings. The listener is drained inside the
        // callback, or the WaitSet would report the same ring again at once.
        let mut rung = false;
        waitset
            .wait_and_process_once_with_timeout(
                |_| {
                    rung |= listener.try_wait(|_| {}).is_ok_and(|n| n > 0);
                    CallbackProgression::Continue
                },
                timeout,
            )
            .map_err(|e| format!("wait failed: {e:?}"))?;
        Ok(rung)
    }
}
