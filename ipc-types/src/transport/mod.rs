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
    /// Builds a message from `base` changed by `fill`, in place where the transport can (an
    /// iceoryx2 loan: written once, straight into shared memory, no copy of a finished
    /// message), and delivers it as [`RawSender::send`] does, unless `fill` returns `false`
    /// (then nothing is sent; `Ok(false)`).
    fn send_with(&mut self, base: &M, fill: &mut dyn FnMut(&mut M) -> bool)
    -> Result<bool, String>;
}

/// The transport-specific half of a receiving stream.
pub trait RawReceiver<M> {
    fn try_recv(&mut self) -> Result<Option<M>, String>;
    /// The next message, if any, handed to `read` where it lies (an iceoryx2 sample in shared
    /// memory) instead of copied out; `Ok(true)` if there was one. Polling an empty stream
    /// copies nothing either way; a large message read where it lies is read only as far as
    /// `read` looks (the plant reads a 3.2 KB command's few used lines).
    fn try_recv_with(&mut self, read: &mut dyn FnMut(&M)) -> Result<bool, String> {
        Ok(self.try_recv()?.map(|m| read(&m)).is_some())
    }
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

    /// Sends `base` changed by `fill`, built in place where the transport can (see
    /// [`RawSender::send_with`]), returning the sequence number it was given; the header's
    /// protocol and sequence are stamped after `fill`. When `fill` fails nothing is sent and
    /// its error is returned.
    pub fn send_with<E: From<TransportError>>(
        &mut self,
        base: &M,
        fill: impl FnOnce(&mut M) -> Result<(), E>,
    ) -> Result<u64, E> {
        let seq = self.next_seq;
        let (mut fill, mut failed) = (Some(fill), None);
        let sent = self.raw.send_with(base, &mut |m| {
            let Some(f) = fill.take() else {
                return false;
            };
            if let Err(e) = f(m) {
                failed = Some(e);
                return false;
            }
            let h = m.header_mut();
            h.protocol = PROTOCOL_VERSION;
            h.seq = seq;
            true
        });
        let sent = sent.map_err(|detail| TransportError::Io {
            stream: self.name.clone(),
            detail,
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
        if !sent {
            return Err(TransportError::Io {
                stream: self.name.clone(),
                detail: "the message was not built".to_owned(),
            }
            .into());
        }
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
        check(&self.name, &mut self.expected, m.header()).map(|()| Some(m))
    }

    /// The next message, if any, checked like [`InStream::try_recv`] and handed to `read`
    /// where it lies instead of copied out (see [`RawReceiver::try_recv_with`]): `read`'s
    /// result, or `None` when nothing is there.
    pub fn try_recv_with<R>(
        &mut self,
        read: impl FnOnce(&M) -> R,
    ) -> Result<Option<R>, TransportError> {
        let (name, expected) = (&self.name, &mut self.expected);
        let (mut read, mut out) = (Some(read), None);
        self.raw
            .try_recv_with(&mut |m| {
                out = Some(check(name, expected, m.header()).map(|()| read.take().map(|f| f(m))));
            })
            .map_err(|detail| TransportError::Io {
                stream: self.name.clone(),
                detail,
            })?;
        out.transpose().map(Option::flatten)
    }
}

/// Checks a received header's protocol version and sequence number against the stream
/// `name`'s `expected` one, counting it on success.
fn check(
    name: &str,
    expected: &mut u64,
    h: &crate::messages::Header,
) -> Result<(), TransportError> {
    if h.protocol != PROTOCOL_VERSION {
        return Err(TransportError::Protocol {
            stream: name.to_owned(),
            theirs: h.protocol,
            ours: PROTOCOL_VERSION,
        });
    }
    let got = h.seq;
    if got > *expected {
        return Err(TransportError::Gap {
            stream: name.to_owned(),
            expected: *expected,
            got,
        });
    }
    if got < *expected {
        return Err(TransportError::Duplicate {
            stream: name.to_owned(),
            expected: *expected,
            got,
        });
    }
    *expected += 1;
    Ok(())
}

/// Waits for a message on `stream`, spinning or sleeping on `bell` per `mode`, until
/// `timeout` of wall-clock time (liveness only: it never affects results).
pub fn recv_wait<M: Message>(
    stream: &mut InStream<M>,
    bell: &mut dyn Doorbell,
    mode: WaitMode,
    timeout: Duration,
) -> Result<M, TransportError> {
    let mut patience = Patience::new(mode, timeout);
    loop {
        if let Some(m) = stream.try_recv()? {
            return Ok(m);
        }
        if let Some(waited) = patience.idle_or_expired(bell, stream.name())? {
            return Err(TransportError::Timeout {
                what: format!("a message on {}", stream.name()),
                waited,
            });
        }
    }
}

/// Spinning passes of a wait loop between two looks at the wall clock for its timeout. A
/// pass (poll the streams, a spin hint) takes about 0.1 µs, so the timeout (seconds) is still
/// checked every few tens of µs, while a pass no longer pays two clock reads (they were 9 % of
/// a spinning plant's time and lengthened the pass that notices an answer).
pub const SPINS_PER_CLOCK_READ: u32 = 256;

/// The liveness side of a wait loop: when the last progress was, and how long a peer may stay
/// silent after it (wall clock: it never changes what is computed).
#[derive(Debug, Clone, Copy)]
pub struct Patience {
    mode: WaitMode,
    timeout: Duration,
    since: Instant,
    /// Idle passes so far (spin mode reads the clock every [`SPINS_PER_CLOCK_READ`]-th).
    idle_passes: u32,
}

impl Patience {
    /// Silence counted from now.
    pub fn new(mode: WaitMode, timeout: Duration) -> Self {
        Patience {
            mode,
            timeout,
            since: Instant::now(),
            idle_passes: 0,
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
        match self.idle_or_expired(bell, wake)? {
            Some(waited) => Err(TransportError::Timeout {
                what: what.to_owned(),
                waited,
            }),
            None => Ok(()),
        }
    }

    /// One idle step of a pass that found nothing: a spin hint, or a sleep on `bell` (named
    /// `wake` in errors) for at most the time left; `Some(silence)` instead once silent past
    /// the timeout. Spinning, the clock is read only every [`SPINS_PER_CLOCK_READ`]-th pass.
    pub fn idle_or_expired(
        &mut self,
        bell: &mut dyn Doorbell,
        wake: &str,
    ) -> Result<Option<Duration>, TransportError> {
        if self.mode == WaitMode::Spin {
            self.idle_passes = self.idle_passes.wrapping_add(1);
            if !self.idle_passes.is_multiple_of(SPINS_PER_CLOCK_READ) {
                std::hint::spin_loop();
                return Ok(None);
            }
        }
        let waited = self.since.elapsed();
        if waited > self.timeout {
            return Ok(Some(waited));
        }
        idle(bell, self.mode, self.timeout - waited, wake)?;
        Ok(None)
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

/// How often the monitor, the reader off the lockstep's critical path, is rung: once per this
/// many messages on a stream (power batches, controller statuses), and at the end of the run.
/// Each wake-up is a syscall for the ringer and, on 2 cores, a spinning peer pushed off its
/// CPU for the monitor's turn: rung at every batch (every 64 samples) it put 1.6 % of round
/// trips behind it, inside p99. The monitor also wakes by itself every wait slice (50 ms)
/// and its streams hold 512 messages, so it never falls behind; its live view is drawn every
/// 200 ms anyway.
pub const MONITOR_RING_EVERY: u64 = 32;

/// Whether sending messages `sent_before..sent_now` of a stream to the monitor crossed a
/// multiple of [`MONITOR_RING_EVERY`], i.e. whether to ring it now.
pub fn monitor_ring_due(sent_before: u64, sent_now: u64) -> bool {
    sent_now / MONITOR_RING_EVERY > sent_before / MONITOR_RING_EVERY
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
    fn the_monitor_is_rung_once_per_ring_every_messages() {
        let every = MONITOR_RING_EVERY;
        let mut rings = 0;
        for n in 0..10 * every {
            rings += u64::from(monitor_ring_due(n, n + 1));
        }
        assert_eq!(rings, 10);
        assert!(!monitor_ring_due(1, every - 1));
        assert!(
            monitor_ring_due(every - 1, every + 3),
            "a batch of sends crossing it"
        );
        assert!(!monitor_ring_due(5, 5), "nothing sent");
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
            e.contains(&format!("protocol version {}", PROTOCOL_VERSION + 1))
                && e.contains("test/obs"),
            "{e}"
        );
    }
}
