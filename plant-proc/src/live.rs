//! The plant's end of the live view's frame stream ([`ipc_types::frames`]): a [`FrameTap`]
//! that offers each robot frame to the forwarder process and never waits. The service has safe
//! overflow on and the publisher discards on backpressure, so a forwarder that stops reading
//! costs the view its frames, never the lockstep a wait; failures are counted, not returned.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use ipc_types::frames::{FrameMsg, open_frames};

use crate::robot::frames::FrameTap;

/// The thread-safe flavour of iceoryx2's ipc service: the tap lives in the plant's records,
/// which are `Send` (`--in-process` runs them on a thread); the other end is a plain
/// `ipc::Service` process, over the same shared memory.
type S = ipc_threadsafe::Service;

/// The publisher of a run's frame stream, and the node and service it needs kept open.
pub struct IoxFrameTap {
    publisher: Publisher<S, FrameMsg, ()>,
    _service: PortFactory<S, FrameMsg, ()>,
    _node: Node<S>,
    legs: usize,
    seq: u64,
    dropped: u64,
}

impl IoxFrameTap {
    /// Opens (or creates) the lossy service `name` and its one publisher, on a node of its own.
    pub fn open(name: &str, legs: usize) -> Result<Self, String> {
        let fail = |e: &dyn std::fmt::Debug| format!("{name}: {e:?}");
        let node = NodeBuilder::new().create::<S>().map_err(|e| fail(&e))?;
        let service = open_frames(&node, name)?;
        let publisher = service
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| fail(&e))?;
        Ok(IoxFrameTap {
            publisher,
            _service: service,
            _node: node,
            legs,
            seq: 0,
            dropped: 0,
        })
    }

    /// Frames that could not even be offered (no sample to loan).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    fn offer(&mut self, msg: FrameMsg) {
        // Connections are updated by send; a failure only costs this frame.
        if self.publisher.send_copy(msg).is_err() {
            self.dropped += 1;
        }
        self.seq += 1;
    }
}

impl FrameTap for IoxFrameTap {
    fn frame(&mut self, row: &[f64]) {
        let msg = FrameMsg::new(self.seq, self.legs, row);
        self.offer(msg);
    }

    fn end(&mut self) {
        let msg = FrameMsg::end(self.seq);
        self.offer(msg);
    }
}
