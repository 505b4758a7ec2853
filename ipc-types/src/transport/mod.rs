//! One small interface over the two ways messages travel: iceoryx2 shared memory between
//! processes ([`iox`]) and crossbeam channels between threads ([`channel`]). The lockstep
//! logic only sees [`OutStream`], [`InStream`], [`Bell`] and [`Doorbell`], so the multi-process
//! run and the `--in-process` run execute the same code.
//!
//! Wait loops poll their streams and, between passes, spin or sleep ([`WaitMode`]) with a
//! liveness timeout ([`Patience`]); [`recv_wait`], [`await_ring`] and [`ring`] are the common
//! cases.
//!
//! Streams are lossless and ordered: a full buffer makes the sender wait, never overwrite;
//! every message carries a sequence number that the receiving [`InStream`] checks, so a gap,
//! a duplicate or a peer of another protocol version is a hard error naming the stream.

pub mod channel;
pub mod iox;

/// What a send reports when its reader has gone (the peer exited first): the launcher reads
/// it in a failed process's stderr to blame the peer that left, not the one that noticed.
pub const PEER_GONE: &str = "no subscriber is connected";

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::PROTOCOL_VERSION;
use crate::messages::Message;

/// How a process waits for its peers: both give bit-identical results. In scenarios and
/// `summary.json` the lowercase strings `"spin"` and `"blocking"`; any other is refused when
/// deserialised, naming both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaitMode {
    /// Poll in a tight loop: lowest latency, one busy core per waiting process.
    Spin,
    /// Sleep on an event (iceoryx2 event service / channel) until a peer rings.
    Blocking,
}

impl WaitMode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Spin => "spin",
            Self::Blocking => "blocking",
        }
    }
}

#[derive(Debug, Error)]
pub enum TransportError {
    #[error("stream {stream}: sequence gap: expected message {expected}, got {got}")]
    Gap {
        stream: String,
        expected: u64,
        got: u64,
    },
    #[error("stream {stream}: duplicate message {got} (expected {expected})")]
    Duplicate {
        stream: String,
        expected: u64,
        got: u64,
    },
    #[error(
        "stream {stream}: peer speaks protocol version {theirs}, this build speaks {ours}; \
         rebuild all piezogait binaries from one checkout"
    )]
    Protocol {
        stream: String,
        theirs: u32,
        ours: u32,
    },
    #[error("stream {stream}: {detail}")]
    Io { stream: String, detail: String },
    #[error("stream {stream}: the peer has gone away")]
    Disconnected { stream: String },
    #[error("timed out after {waited:?} waiting for {what}")]
    Timeout { what: String, waited: Duration },
}

/// The transport-specific half of a sending stream.
pub trait RawSender<M> {
    /// Deliver `m` to every connected receiver, waiting while a receiver's buffer is full.
    fn send(&mut self, m: &M) -> Result<(), String>;
}

/// The transport-specific half of a receiving stream.
pub trait RawReceiver<M> {
    fn try_recv(&mut self) -> Result<Option<M>, String>;
    /// Completes the connection to senders that exist now, so a sender filling this
    /// receiver's buffer waits instead of finding "no connected receiver".
    fn connect(&mut self) -> Result<(), String> {
        Ok(())
    }
}

/// Wakes a peer that waits on the matching [`Doorbell`].
pub trait Bell {
    fn ring(&mut self) -> Result<(), String>;
}

/// Where a blocking process sleeps until a peer rings (or the timeout passes).
pub trait Doorbell {
    /// Returns after a ring (draining all pending rings; `true`) or after `timeout` (`false`);
    /// it may also return `false` early (the iceoryx2 doorbell after clearing a stale
    /// notification), so callers re-check their streams and wait again.
    fn wait(&mut self, timeout: Duration) -> Result<bool, String>;
}

/// A sending stream: stamps protocol version and sequence number.
pub struct OutStream<M> {
    name: String,
    raw: Box<dyn RawSender<M>>,
    next_seq: u64,
}

impl<M: Message> OutStream<M> {
    pub fn new(name: impl Into<String>, raw: Box<dyn RawSender<M>>) -> Self {
        OutStream {
            name: name.into(),
            raw,
            next_seq: 0,
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Messages sent so far.
    pub fn sent(&self) -> u64 {
        self.next_seq
    }

    /// Sends `m`, returning the sequence number it was given.
    pub fn send(&mut self, mut m: M) -> Result<u64, TransportError> {
        let seq = self.next_seq;
        let h = m.header_mut();
        h.protocol = PROTOCOL_VERSION;
        h.seq = seq;
        self.raw.send(&m).map_err(|detail| TransportError::Io {
            stream: self.name.clone(),
            detail,
        })?;
        self.next_seq += 1;
        Ok(seq)
    }
}

/// A receiving stream: checks protocol version and sequence numbers.
pub struct InStream<M> {
    name: String,
    raw: Box<dyn RawReceiver<M>>,
    expected: u64,
}

impl<M: Message> InStream<M> {
    pub fn new(name: impl Into<String>, raw: Box<dyn RawReceiver<M>>) -> Self {
        InStream {
            name: name.into(),
            raw,
            expected: 0,
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Messages received so far.
    pub fn received(&self) -> u64 {
        self.expected
    }

    /// See [`RawReceiver::connect`]: call once the senders exist, before they send.
    pub fn connect(&mut self) -> Result<(), TransportError> {
        self.raw.connect().map_err(|detail| TransportError::Io {
            stream: self.name.clone(),
            detail,
        })
    }

    pub fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        let Some(m) = self.raw.try_recv().map_err(|detail| TransportError::Io {
            stream: self.name.clone(),
            detail,
        })?
        else {
            return Ok(None);
        };
        self.check(m.header()).map(|()| Some(m))
    }

    fn check(&mut self, h: &crate::messages::Header) -> Result<(), TransportError> {
        if h.protocol != PROTOCOL_VERSION {
            return Err(TransportError::Protocol {
                stream: self.name.clone(),
                theirs: h.protocol,
                ours: PROTOCOL_VERSION,
            });
        }
        let (expected, got) = (self.expected, h.seq);
        if got > expected {
            return Err(TransportError::Gap {
                stream: self.name.clone(),
                expected,
                got,
            });
        }
        if got < expected {
            return Err(TransportError::Duplicate {
                stream: self.name.clone(),
                expected,
                got,
            });
        }
        self.expected += 1;
        Ok(())
    }
}

/// Waits for a message on `stream`, spinning or sleeping on `bell` per `mode`, until
/// `timeout` of wall-clock time (liveness only: it never affects results).
pub fn recv_wait<M: Message>(
    stream: &mut InStream<M>,
    bell: &mut dyn Doorbell,
    mode: WaitMode,
    timeout: Duration,
) -> Result<M, TransportError> {
    let patience = Patience::new(mode, timeout);
    loop {
        if let Some(m) = stream.try_recv()? {
            return Ok(m);
        }
        if let Some(waited) = patience.expired() {
            return Err(TransportError::Timeout {
                what: format!("a message on {}", stream.name()),
                waited,
            });
        }
        patience.idle(bell, stream.name())?;
    }
}

/// The liveness side of a wait loop: when the last progress was, and how long a peer may stay
/// silent after it (wall clock: it never changes what is computed).
#[derive(Debug, Clone, Copy)]
pub struct Patience {
    mode: WaitMode,
    timeout: Duration,
    since: Instant,
}

impl Patience {
    /// Silence counted from now.
    pub fn new(mode: WaitMode, timeout: Duration) -> Self {
        Patience {
            mode,
            timeout,
            since: Instant::now(),
        }
    }

    /// Something arrived: the silence starts again.
    pub fn progressed(&mut self) {
        self.since = Instant::now();
    }

    /// How long it has been silent, once that is longer than the timeout.
    pub fn expired(&self) -> Option<Duration> {
        let waited = self.since.elapsed();
        (waited > self.timeout).then_some(waited)
    }

    /// The end of one pass of a wait loop that drains several streams: after `progressed` the
    /// silence starts again; else one idle step on `bell` (named `wake` in errors), or, once
    /// silent past the timeout, [`TransportError::Timeout`] naming `what` it waited for.
    pub fn after_pass(
        &mut self,
        progressed: bool,
        bell: &mut dyn Doorbell,
        what: &str,
        wake: &str,
    ) -> Result<(), TransportError> {
        if progressed {
            self.progressed();
            return Ok(());
        }
        if let Some(waited) = self.expired() {
            return Err(TransportError::Timeout {
                what: what.to_owned(),
                waited,
            });
        }
        self.idle(bell, wake)
    }

    /// One idle step: a spin hint, or a sleep on `bell` (named `wake` in errors) for at most
    /// the time left.
    pub fn idle(&self, bell: &mut dyn Doorbell, wake: &str) -> Result<(), TransportError> {
        let left = self.timeout.saturating_sub(self.since.elapsed());
        idle(bell, self.mode, left, wake)
    }
}

/// One idle step of a wait loop: a spin hint, or a sleep on the doorbell.
pub fn idle(
    bell: &mut dyn Doorbell,
    mode: WaitMode,
    remaining: Duration,
    what: &str,
) -> Result<(), TransportError> {
    match mode {
        WaitMode::Spin => {
            std::hint::spin_loop();
            Ok(())
        }
        // Short slices so a lost wake-up costs at most one slice, never a hang.
        WaitMode::Blocking => bell
            .wait(remaining.min(Duration::from_millis(50)))
            .map(|_| ())
            .map_err(|detail| TransportError::Io {
                stream: what.to_owned(),
                detail,
            }),
    }
}

/// Rings `bell`; an error names the bell as `what`.
pub fn ring(bell: &mut dyn Bell, what: &str) -> Result<(), TransportError> {
    bell.ring().map_err(|detail| TransportError::Io {
        stream: what.to_owned(),
        detail,
    })
}

/// Waits until `bell` rings once, or fails after `timeout`. Used at the end of a run: a
/// process that published to the monitor stays alive until the monitor confirms it has read
/// everything (an iceoryx2 publisher's unread samples go away with it).
pub fn await_ring(
    bell: &mut dyn Doorbell,
    what: &str,
    timeout: Duration,
) -> Result<(), TransportError> {
    let start = Instant::now();
    loop {
        let waited = start.elapsed();
        if waited >= timeout {
            return Err(TransportError::Timeout {
                what: what.to_owned(),
                waited,
            });
        }
        let rung = bell
            .wait(timeout - waited)
            .map_err(|detail| TransportError::Io {
                stream: what.to_owned(),
                detail,
            })?;
        if rung {
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{Header, Observation};

    fn obs(seq: u64, protocol: u32) -> Observation {
        Observation {
            header: Header {
                protocol,
                _reserved: 0,
                t_ns: 0,
                seq,
            },
            leg: 0,
            kind: 2,
            iteration: 1,
            offset_ns: 0,
            sample_index: 0,
            n_joints: 1,
            y: [0.0; crate::MAX_JOINTS_PER_LEG],
        }
    }

    /// A raw receiver that hands out a fixed list, bypassing the stamping sender.
    struct Scripted(Vec<Observation>);
    impl RawReceiver<Observation> for Scripted {
        fn try_recv(&mut self) -> Result<Option<Observation>, String> {
            Ok(if self.0.is_empty() {
                None
            } else {
                Some(self.0.remove(0))
            })
        }
    }

    fn stream(msgs: Vec<Observation>) -> InStream<Observation> {
        InStream::new("test/obs", Box::new(Scripted(msgs)))
    }

    #[test]
    fn in_order_messages_pass() {
        let mut s = stream(vec![obs(0, PROTOCOL_VERSION), obs(1, PROTOCOL_VERSION)]);
        assert!(s.try_recv().unwrap().is_some());
        assert!(s.try_recv().unwrap().is_some());
        assert!(s.try_recv().unwrap().is_none());
        assert_eq!(s.received(), 2);
    }

    #[test]
    fn gap_is_an_error_naming_the_stream() {
        let mut s = stream(vec![obs(0, PROTOCOL_VERSION), obs(2, PROTOCOL_VERSION)]);
        s.try_recv().unwrap();
        let e = s.try_recv().unwrap_err().to_string();
        assert!(e.contains("test/obs") && e.contains("gap"), "{e}");
    }

    #[test]
    fn duplicate_is_an_error() {
        let mut s = stream(vec![obs(0, PROTOCOL_VERSION), obs(0, PROTOCOL_VERSION)]);
        s.try_recv().unwrap();
        assert!(matches!(
            s.try_recv(),
            Err(TransportError::Duplicate { .. })
        ));
    }

    #[test]
    fn other_protocol_version_is_refused() {
        let mut s = stream(vec![obs(0, PROTOCOL_VERSION + 1)]);
        let e = s.try_recv().unwrap_err().to_string();
        assert!(
            e.contains("protocol version 2") && e.contains("test/obs"),
            "{e}"
        );
    }
}
