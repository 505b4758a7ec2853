//! The multi-process transport: iceoryx2 publish-subscribe and event services.
//!
//! iceoryx2's default *safe overflow* overwrites the oldest sample when a subscriber's buffer
//! is full: silent loss. Every service here is created with safe overflow disabled and every
//! publisher with `RetryUntilDelivered`, so a full buffer makes the sender wait. A send that
//! reaches no subscriber is an error, and [`wait_for_subscribers`] makes every process wait
//! until its peers are connected before the first send (history is 0, so a sample sent
//! earlier would be lost).
//!
//! The adapters are generic over the iceoryx2 service type: `ipc::Service` between processes,
//! `local::Service` for tests of the same code in one process. A process's wake-up point,
//! [`IoxDoorbell`], is an event listener waited on directly, not through a WaitSet (why:
//! `doorbell.rs`).

mod doorbell;

pub use doorbell::IoxDoorbell;

use std::fmt::Debug;
use std::time::{Duration, Instant};

use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use super::{Bell, Doorbell, RawReceiver, RawSender, TransportError};

/// Quiets iceoryx2's start-up chatter (the "no config file" warning); errors still show.
pub fn quiet_logs() {
    set_log_level(LogLevel::Error);
}

/// Buffer and port limits of one publish-subscribe service. Every process that opens the
/// service passes the same values (on open they are minimum requirements).
///
/// Every stream of a run has exactly the one publisher and the one subscriber the run wires
/// (issue 16, defect 15): iceoryx2 then refuses any other process's port on it, so a same-user
/// process can neither inject messages nor subscribe and never read (which would stall the
/// lossless publisher). A publisher whose subscriber stops reading waits at most `stall`, then
/// fails naming the stream.
#[derive(Debug, Clone, Copy)]
pub struct StreamShape {
    pub buffer: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// How long a send may wait on a full subscriber buffer before it fails (None: forever).
    pub stall: Option<Duration>,
}

impl StreamShape {
    /// Lockstep streams hold at most a couple of messages in flight.
    pub const LOCKSTEP: StreamShape = StreamShape {
        buffer: 16,
        max_publishers: 1,
        max_subscribers: 1,
        stall: None,
    };
    /// Runtime injections: any number of `piezogait inject` commands may publish.
    pub const INJECT: StreamShape = StreamShape {
        buffer: 64,
        max_publishers: 8,
        max_subscribers: 1,
        stall: None,
    };
    /// Streams the plant fills faster than the monitor may drain them.
    pub const BULK: StreamShape = StreamShape {
        buffer: 512,
        max_publishers: 1,
        max_subscribers: 1,
        stall: None,
    };

    /// The same shape, its sends failing after `stall` on a full subscriber buffer.
    pub const fn with_stall(self, stall: Duration) -> Self {
        StreamShape {
            stall: Some(stall),
            ..self
        }
    }
}

fn io(stream: &str, e: impl Debug) -> TransportError {
    TransportError::Io {
        stream: stream.to_owned(),
        detail: format!("{e:?}"),
    }
}

pub fn create_node<S: Service>(name: &str) -> Result<Node<S>, TransportError> {
    let node_name = NodeName::new(name).map_err(|e| io(name, e))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| io(name, e))
}

/// Opens (or creates) a lossless publish-subscribe service.
pub fn open_stream<S: Service, M: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &str,
    shape: StreamShape,
) -> Result<PubSubFactory<S, M, ()>, TransportError> {
    let service_name = ServiceName::new(name).map_err(|e| io(name, e))?;
    node.service_builder(&service_name)
        .publish_subscribe::<M>()
        .enable_safe_overflow(false)
        .history_size(0)
        .subscriber_max_buffer_size(shape.buffer)
        .max_publishers(shape.max_publishers)
        .max_subscribers(shape.max_subscribers)
        .open_or_create()
        .map_err(|e| io(name, e))
}

/// A lossless publish-subscribe service of messages `M` (what [`open_stream`] returns).
pub type StreamFactory<S, M> = PubSubFactory<S, M, ()>;

pub struct IoxSender<S: Service, M: Debug + ZeroCopySend + 'static> {
    publisher: Publisher<S, M, ()>,
    stall: Option<Duration>,
}

impl<S: Service, M: Debug + ZeroCopySend + Copy + 'static> IoxSender<S, M> {
    /// A publisher that waits as long as it takes on a full subscriber buffer.
    pub fn new(factory: &PubSubFactory<S, M, ()>, name: &str) -> Result<Self, TransportError> {
        Self::with_stall(factory, name, None)
    }

    /// A publisher that waits at most `stall` on a full subscriber buffer, then fails.
    pub fn with_stall(
        factory: &PubSubFactory<S, M, ()>,
        name: &str,
        stall: Option<Duration>,
    ) -> Result<Self, TransportError> {
        let builder = factory
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered);
        let builder = match stall {
            None => builder,
            Some(limit) => builder.set_backpressure_handler(move |info: &BackpressureInfo| {
                if info.elapsed_time < limit {
                    BackpressureAction::Retry
                } else {
                    BackpressureAction::DiscardDataAndFail
                }
            }),
        };
        let publisher = builder.create().map_err(|e| match e {
            PublisherCreateError::ExceedsMaxSupportedPublishers => refused(name, "publisher"),
            e => io(name, e),
        })?;
        Ok(IoxSender { publisher, stall })
    }
}

/// The error for a port iceoryx2 refused because the stream has all the ports its run wired.
fn refused(stream: &str, port: &str) -> TransportError {
    TransportError::Io {
        stream: stream.to_owned(),
        detail: format!(
            "refused: the stream already has its one {port}, so another process opened a {port} \
             on this run's stream (piezogait allows exactly the ports the run wires)"
        ),
    }
}

impl<S: Service, M: Debug + ZeroCopySend + Copy + 'static> IoxSender<S, M> {
    /// What a send's outcome means to the lockstep.
    fn delivered(&self, sent: Result<usize, SendError>) -> Result<(), String> {
        match sent {
            Ok(0) => Err(format!("{}: the message would be lost", super::PEER_GONE)),
            Ok(_) => Ok(()),
            Err(SendError::UnableToDeliver) => Err(format!(
                "stalled: the subscriber read nothing for {:?} and its buffer is full (a \
                 stopped or hung reader)",
                self.stall.unwrap_or_default()
            )),
            Err(e) => Err(format!("send failed: {e:?}")),
        }
    }
}

impl<S: Service, M: Debug + ZeroCopySend + Copy + 'static> RawSender<M> for IoxSender<S, M> {
    fn send(&mut self, m: &M) -> Result<(), String> {
        // `send_copy(*m)` would move the message through a temporary first.
        self.send_with(m, &mut |_| true).map(|_| ())
    }

    /// A loan: `base` is copied once, straight into the shared-memory chunk, and `fill`
    /// changes it there. A chunk not sent goes back to the pool when dropped.
    fn send_with(
        &mut self,
        base: &M,
        fill: &mut dyn FnMut(&mut M) -> bool,
    ) -> Result<bool, String> {
        let mut chunk = self
            .publisher
            .loan_uninit()
            .map_err(|e| format!("loan failed: {e:?}"))?;
        if !fill(chunk.payload_mut().write(*base)) {
            return Ok(false);
        }
        // SAFETY: the payload was written whole from `base` just above.
        let sample = unsafe { chunk.assume_init() };
        self.delivered(sample.send()).map(|()| true)
    }
}

pub struct IoxReceiver<S: Service, M: Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<S, M, ()>,
}

impl<S: Service, M: Debug + ZeroCopySend + Copy + 'static> IoxReceiver<S, M> {
    pub fn new(factory: &PubSubFactory<S, M, ()>, name: &str) -> Result<Self, TransportError> {
        let subscriber = factory.subscriber_builder().create().map_err(|e| match e {
            SubscriberCreateError::ExceedsMaxSupportedSubscribers => refused(name, "subscriber"),
            e => io(name, e),
        })?;
        Ok(IoxReceiver { subscriber })
    }
}

impl<S: Service, M: Debug + ZeroCopySend + Copy + 'static> RawReceiver<M> for IoxReceiver<S, M> {
    fn connect(&mut self) -> Result<(), String> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.subscriber
            .update_connections()
            .map_err(|e| format!("connecting: {e:?}"))
    }

    fn try_recv(&mut self) -> Result<Option<M>, String> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample)),
            Ok(None) => Ok(None),
            Err(e) => Err(format!("receive failed: {e:?}")),
        }
    }

    /// The sample is read in shared memory and released when `read` returns.
    fn try_recv_with(&mut self, read: &mut dyn FnMut(&M)) -> Result<bool, String> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => {
                read(&sample);
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(e) => Err(format!("receive failed: {e:?}")),
        }
    }
}

/// Blocks until `factory` has at least `n` subscribers (peers connect in any order).
pub fn wait_for_subscribers<S: Service, M: Debug + ZeroCopySend + 'static>(
    factory: &PubSubFactory<S, M, ()>,
    name: &str,
    n: usize,
    timeout: Duration,
) -> Result<(), TransportError> {
    wait_until(name, timeout, || {
        factory.dynamic_config().number_of_subscribers() >= n
    })
}

/// Blocks until `factory` has at least `n` publishers.
pub fn wait_for_publishers<S: Service, M: Debug + ZeroCopySend + 'static>(
    factory: &PubSubFactory<S, M, ()>,
    name: &str,
    n: usize,
    timeout: Duration,
) -> Result<(), TransportError> {
    wait_until(name, timeout, || {
        factory.dynamic_config().number_of_publishers() >= n
    })
}

/// Blocks until the event service behind `factory` has at least `n` notifiers: the last
/// port a peer creates, so its presence means the peer is ready.
pub fn wait_for_notifiers<S: Service>(
    factory: &EventFactory<S>,
    name: &str,
    n: usize,
    timeout: Duration,
) -> Result<(), TransportError> {
    wait_until(name, timeout, || {
        factory.dynamic_config().number_of_notifiers() >= n
    })
}

fn wait_until(
    name: &str,
    timeout: Duration,
    mut ready: impl FnMut() -> bool,
) -> Result<(), TransportError> {
    let start = Instant::now();
    while !ready() {
        if start.elapsed() > timeout {
            return Err(TransportError::Timeout {
                what: format!("peers to connect to {name}"),
                waited: start.elapsed(),
            });
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    Ok(())
}

pub type EventFactory<S> = iceoryx2::service::port_factory::event::PortFactory<S>;

/// Every controller process, the plant, the monitor and the launcher open the run's wake-up
/// services, more than iceoryx2's default of 36 nodes per event service at the leg cap.
pub fn open_event<S: Service>(
    node: &Node<S>,
    name: &str,
) -> Result<EventFactory<S>, TransportError> {
    let service_name = ServiceName::new(name).map_err(|e| io(name, e))?;
    node.service_builder(&service_name)
        .event()
        .max_notifiers(crate::MAX_CONTROLLER_PROCS + 4)
        .max_listeners(crate::MAX_CONTROLLER_PROCS + 4)
        .max_nodes(crate::MAX_CONTROLLER_PROCS + 4)
        .open_or_create()
        .map_err(|e| io(name, e))
}

pub struct IoxBell<S: Service> {
    notifier: Notifier<S>,
}

impl<S: Service> IoxBell<S> {
    pub fn new(factory: &EventFactory<S>, name: &str) -> Result<Self, TransportError> {
        let notifier = factory
            .notifier_builder()
            .create()
            .map_err(|e| io(name, e))?;
        Ok(IoxBell { notifier })
    }
}

impl<S: Service> Bell for IoxBell<S> {
    fn ring(&mut self) -> Result<(), String> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| format!("notify failed: {e:?}"))
    }
}

/// An open stream whose service must outlive its port.
pub struct Opened<S: Service, M: Debug + ZeroCopySend + 'static, T> {
    pub factory: PubSubFactory<S, M, ()>,
    pub stream: T,
}

/// Opens `name` and a sending [`OutStream`](crate::transport::OutStream) on it.
pub fn out_stream<S: Service + 'static, M: crate::messages::Message + ZeroCopySend>(
    node: &Node<S>,
    name: &str,
    shape: StreamShape,
) -> Result<Opened<S, M, super::OutStream<M>>, TransportError> {
    opened(node, name, shape, |f| {
        let raw = IoxSender::with_stall(f, name, shape.stall)?;
        Ok(super::OutStream::new(name, Box::new(raw)))
    })
}

/// Opens `name` and a receiving [`InStream`](crate::transport::InStream) on it.
pub fn in_stream<S: Service + 'static, M: crate::messages::Message + ZeroCopySend>(
    node: &Node<S>,
    name: &str,
    shape: StreamShape,
) -> Result<Opened<S, M, super::InStream<M>>, TransportError> {
    opened(node, name, shape, |f| {
        let raw = IoxReceiver::new(f, name)?;
        Ok(super::InStream::new(name, Box::new(raw)))
    })
}

/// Opens `name` and the port `port` makes on it.
fn opened<S: Service, M: Debug + ZeroCopySend + 'static, T>(
    node: &Node<S>,
    name: &str,
    shape: StreamShape,
    port: impl FnOnce(&PubSubFactory<S, M, ()>) -> Result<T, TransportError>,
) -> Result<Opened<S, M, T>, TransportError> {
    let factory = open_stream::<S, M>(node, name, shape)?;
    let stream = port(&factory)?;
    Ok(Opened { factory, stream })
}

/// A bell ringing the event service `name`.
pub fn bell<S: Service + 'static>(
    node: &Node<S>,
    name: &str,
) -> Result<(EventFactory<S>, Box<dyn Bell>), TransportError> {
    let f = open_event(node, name)?;
    let b = IoxBell::new(&f, name)?;
    Ok((f, Box::new(b)))
}

/// The doorbell of the event service `name`, between processes.
pub fn doorbell(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<(EventFactory<ipc::Service>, Box<dyn Doorbell>), TransportError> {
    let f = open_event(node, name)?;
    let d = IoxDoorbell::new(&f, name)?;
    Ok((f, Box::new(d)))
}

/// Blocks until the monitor rings `monitor/done` (see [`super::await_ring`]).
pub fn await_monitor(done: &mut dyn Doorbell, timeout: Duration) -> Result<(), TransportError> {
    super::await_ring(
        done,
        "the monitor's confirmation that it read every message",
        timeout,
    )
}

/// Removes what dead nodes (e.g. a SIGKILLed process) left in shared memory. Returns how many
/// dead nodes were cleaned.
pub fn cleanup_dead_nodes<S: Service>() -> usize {
    let mut cleaned = 0;
    let _ = Node::<S>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            cleaned += 1;
        }
        CallbackProgression::Continue
    });
    cleaned
}

/// Names of the live iceoryx2 services of one run (matched by their `piezogait/<run>/`
/// prefix); empty when the run left nothing behind.
pub fn services_of_run<S: Service>(run_id: &str) -> Vec<String> {
    let prefix = format!("piezogait/{run_id}/");
    let mut names = Vec::new();
    let _ = S::list(Config::global_config(), |details| {
        let name = details.static_details.name().to_string();
        if name.starts_with(&prefix) {
            names.push(name);
        }
        CallbackProgression::Continue
    });
    names
}

#[cfg(test)]
mod tests;
