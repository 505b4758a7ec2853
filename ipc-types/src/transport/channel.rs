//! The in-process transport: crossbeam channels between threads, carrying the same message
//! types through the same streams as [`super::iox`]. Bounded channels make a full buffer wait.

use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError, bounded};

use super::{Bell, Doorbell, RawReceiver, RawSender};

/// A bounded channel pair as raw stream halves.
pub fn pair<M: Send + 'static>(capacity: usize) -> (ChannelSender<M>, ChannelReceiver<M>) {
    let (tx, rx) = bounded(capacity);
    (ChannelSender(tx), ChannelReceiver(rx))
}

pub struct ChannelSender<M>(Sender<M>);
pub struct ChannelReceiver<M>(Receiver<M>);

impl<M: Copy> RawSender<M> for ChannelSender<M> {
    fn send(&mut self, m: &M) -> Result<(), String> {
        // Blocks while the receiver's buffer is full: nothing is ever dropped.
        self.0
            .send(*m)
            .map_err(|_| "the receiving thread has gone away".to_owned())
    }

    /// A channel moves the message anyway: built on the stack, then sent.
    fn send_with(
        &mut self,
        base: &M,
        fill: &mut dyn FnMut(&mut M) -> bool,
    ) -> Result<bool, String> {
        let mut m = *base;
        if !fill(&mut m) {
            return Ok(false);
        }
        self.send(&m).map(|()| true)
    }
}

impl<M> RawReceiver<M> for ChannelReceiver<M> {
    fn try_recv(&mut self) -> Result<Option<M>, String> {
        match self.0.try_recv() {
            Ok(m) => Ok(Some(m)),
            // A finished sender is not an error: its messages were all delivered first. A
            // failed peer is caught by its own error and by the waiters' timeouts.
            Err(TryRecvError::Empty | TryRecvError::Disconnected) => Ok(None),
        }
    }
}

/// A doorbell and a factory of bells that ring it.
pub fn doorbell() -> (ChannelBell, ChannelDoorbell) {
    let (tx, rx) = bounded(1);
    (ChannelBell(tx), ChannelDoorbell(rx))
}

#[derive(Clone)]
pub struct ChannelBell(Sender<()>);
pub struct ChannelDoorbell(Receiver<()>);

impl Bell for ChannelBell {
    fn ring(&mut self) -> Result<(), String> {
        match self.0.try_send(()) {
            // A full doorbell already holds a pending ring.
            Ok(()) | Err(TrySendError::Full(())) => Ok(()),
            // The sleeper has finished; nobody needs waking.
            Err(TrySendError::Disconnected(())) => Ok(()),
        }
    }
}

impl Doorbell for ChannelDoorbell {
    fn wait(&mut self, timeout: Duration) -> Result<bool, String> {
        let rung = self.0.recv_timeout(timeout).is_ok();
        while self.0.try_recv().is_ok() {}
        Ok(rung)
    }
}
