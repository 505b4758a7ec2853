//! The lockstep messages. Every message is `#[repr(C)]`, fixed-size, `Copy`, `ZeroCopySend`
//! with an explicit `type_name` (so independently built processes agree on the type), and
//! starts with a [`Header`]: protocol version, simulation time in integer nanoseconds, and a
//! per-stream sequence number.

use iceoryx2::prelude::*;

use crate::PROTOCOL_VERSION;
use crate::capacity::{
    CapacityError, MAX_JOINTS_PER_LEG, MAX_TOGGLES, POWER_EVENTS_PER_MSG, check_capacity,
};

/// Common first field of every message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::Header")]
pub struct Header {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    pub _reserved: u32,
    /// Simulation time the message is about (ns since the run started).
    pub t_ns: u64,
    /// Position in its stream, from 0, assigned by the sending stream.
    pub seq: u64,
}

impl Header {
    pub fn at(t_ns: u64) -> Self {
        Header {
            protocol: PROTOCOL_VERSION,
            _reserved: 0,
            t_ns,
            seq: 0,
        }
    }
}

/// A message with a [`Header`], so streams can stamp and check it.
pub trait Message: Copy + core::fmt::Debug + Send + 'static {
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
}

macro_rules! impl_message {
    ($($t:ty),*) => {$(
        impl Message for $t {
            fn header(&self) -> &Header { &self.header }
            fn header_mut(&mut self) -> &mut Header { &mut self.header }
        }
    )*};
}

/// Why the plant stopped at a leg's rendezvous.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ObservationKind {
    /// A leg step iteration starts now; the joints are at rest (3.8) unless the scenario says
    /// otherwise. The answer carries the iteration's programs and sample plan.
    IterationStart = 1,
    /// A sample the controller asked for; `y` holds the measured outputs.
    Sample = 2,
    /// The run is over; the answer is the controller's final acknowledgement.
    Shutdown = 3,
    /// A rendezvous the controller asked for without a measurement (`y` is NaN).
    Tick = 4,
}

impl ObservationKind {
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::IterationStart),
            2 => Some(Self::Sample),
            3 => Some(Self::Shutdown),
            4 => Some(Self::Tick),
            _ => None,
        }
    }
}

/// Plant → controller of one leg, at a rendezvous.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::Observation")]
pub struct Observation {
    pub header: Header,
    pub leg: u32,
    /// An [`ObservationKind`] as u32.
    pub kind: u32,
    /// 1-based iteration of this leg the rendezvous belongs to.
    pub iteration: u64,
    /// Time since the iteration started (ns).
    pub offset_ns: u64,
    /// Index of the sample within the iteration (Sample only).
    pub sample_index: u32,
    pub n_joints: u32,
    /// Measured output per joint, noise included (Sample only; NaN otherwise).
    pub y: [f64; MAX_JOINTS_PER_LEG],
}
impl_message!(Observation);

/// What a joint's program does from the rendezvous it is answered at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ProgramAction {
    Keep = 0,
    OnOff = 1,
    Analog = 2,
}

impl ProgramAction {
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Keep),
            1 => Some(Self::OnOff),
            2 => Some(Self::Analog),
            _ => None,
        }
    }
}

/// One joint's input program inside a [`Command`].
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::JointProgram")]
pub struct JointProgram {
    /// A [`ProgramAction`] as u32.
    pub action: u32,
    /// OnOff: 1 if the input is on right after the rendezvous.
    pub initial_on: u32,
    /// OnOff: how many of `toggles_s` are used.
    pub n_toggles: u32,
    pub _reserved: u32,
    /// Analog: the voltage held from the rendezvous (V).
    pub volts: f64,
    /// OnOff: instants (s after the rendezvous, non-decreasing) at which the level flips.
    pub toggles_s: [f64; MAX_TOGGLES],
}

impl JointProgram {
    pub const KEEP: JointProgram = JointProgram {
        action: ProgramAction::Keep as u32,
        initial_on: 0,
        n_toggles: 0,
        _reserved: 0,
        volts: 0.0,
        toggles_s: [0.0; MAX_TOGGLES],
    };

    pub fn on_off(initial_on: bool, toggles_s: &[f64]) -> Result<Self, CapacityError> {
        check_capacity(
            "switching instants in one program",
            toggles_s.len(),
            MAX_TOGGLES,
            "MAX_TOGGLES",
        )?;
        let mut p = JointProgram {
            action: ProgramAction::OnOff as u32,
            initial_on: u32::from(initial_on),
            n_toggles: toggles_s.len() as u32,
            ..Self::KEEP
        };
        p.toggles_s[..toggles_s.len()].copy_from_slice(toggles_s);
        Ok(p)
    }

    pub fn analog(volts: f64) -> Self {
        JointProgram {
            action: ProgramAction::Analog as u32,
            volts,
            ..Self::KEEP
        }
    }

    pub fn toggles(&self) -> &[f64] {
        &self.toggles_s[..(self.n_toggles as usize).min(MAX_TOGGLES)]
    }
}

/// Controller → plant for one leg: the answer to exactly one [`Observation`] (same `t_ns`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::Command")]
pub struct Command {
    pub header: Header,
    pub leg: u32,
    pub n_joints: u32,
    /// Sequence number of the observation this answers.
    pub answers_seq: u64,
    /// IterationStart answers only: samples at `first + i·period` after the iteration start.
    pub sample_first_ns: u64,
    pub sample_period_ns: u64,
    pub sample_count: u32,
    /// 1: measure at those instants; 0: rendezvous only (no measurement, no sensing energy).
    pub sample_measure: u32,
    pub joints: [JointProgram; MAX_JOINTS_PER_LEG],
}
impl_message!(Command);

impl Command {
    pub fn keep(leg: u32, n_joints: u32, t_ns: u64, answers_seq: u64) -> Self {
        Command {
            header: Header::at(t_ns),
            leg,
            n_joints,
            answers_seq,
            sample_first_ns: 0,
            sample_period_ns: 0,
            sample_count: 0,
            sample_measure: 1,
            joints: [JointProgram::KEEP; MAX_JOINTS_PER_LEG],
        }
    }
}

/// Kinds of power-truth events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PowerEventKind {
    /// The switching drive changed level; `value` is 0 or 1.
    Edge = 1,
    /// The analog drive holds `value` volts from `time_s`.
    Analog = 2,
    /// The sensing circuit took a sample; `value` is the controller's sample period (s).
    Sample = 3,
    /// A leg iteration ended; `value` is the 1-based iteration index.
    IterationEnd = 4,
}

impl PowerEventKind {
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Edge),
            2 => Some(Self::Analog),
            3 => Some(Self::Sample),
            4 => Some(Self::IterationEnd),
            _ => None,
        }
    }
}

/// One thing the plant actually did that costs energy.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::PowerEvent")]
pub struct PowerEvent {
    /// A [`PowerEventKind`] as u32.
    pub kind: u32,
    pub leg: u32,
    pub joint: u32,
    pub _reserved: u32,
    /// Simulation time of the event (s since the run started; exact, off the ns grid).
    pub time_s: f64,
    pub value: f64,
}

impl PowerEvent {
    pub const EMPTY: PowerEvent = PowerEvent {
        kind: 0,
        leg: 0,
        joint: 0,
        _reserved: 0,
        time_s: 0.0,
        value: 0.0,
    };
}

/// Plant → monitor: a batch of power-truth events, in simulation-time order.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::PowerBatch")]
pub struct PowerBatch {
    pub header: Header,
    pub n: u32,
    pub _reserved: u32,
    pub events: [PowerEvent; POWER_EVENTS_PER_MSG],
}
impl_message!(PowerBatch);

impl PowerBatch {
    pub fn empty() -> Self {
        PowerBatch {
            header: Header::at(0),
            n: 0,
            _reserved: 0,
            events: [PowerEvent::EMPTY; POWER_EVENTS_PER_MSG],
        }
    }

    pub fn events(&self) -> &[PowerEvent] {
        &self.events[..(self.n as usize).min(POWER_EVENTS_PER_MSG)]
    }
}

/// Controller → monitor: what a joint controller reports about one finished iteration.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::ControllerStatus")]
pub struct ControllerStatus {
    pub header: Header,
    pub leg: u32,
    pub joint: u32,
    pub iteration: u64,
    pub cost: f64,
    pub error: f64,
    pub sensing_on: u32,
    pub converged: u32,
    pub measurements: u32,
    /// 1 on the last status of a controller process (then `sent` counts its statuses).
    pub is_final: u32,
    /// Statuses this stream sent before this one (final message only).
    pub sent: u64,
}
impl_message!(ControllerStatus);

/// Plant → monitor at the end: per-stream counts so the monitor can prove nothing was lost.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::EndOfRun")]
pub struct EndOfRun {
    pub header: Header,
    /// Power batches the plant published before this message.
    pub power_batches: u64,
    /// Power events inside them.
    pub power_events: u64,
    pub rendezvous: u64,
    /// The run's trajectory hash (xxh3-128, little-endian halves).
    pub hash_lo: u64,
    pub hash_hi: u64,
}
impl_message!(EndOfRun);

/// `piezogait inject` → plant: a disturbance to apply at a rendezvous the plant chooses, a
/// request on the run's request-response service (`RunServices::inject`), so each injector
/// hears its own [`InjectReply`], however many inject at once.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::InjectRequest")]
pub struct Inject {
    pub header: Header,
    /// Chosen by the injector; its reply names it.
    pub id: u64,
    /// 1 friction, 2 payload, 3 push, 4 joint, 5 terrain patch (friction `value` over the
    /// ground-frame rectangle x0 = `impulse_n_s[0]`, z0 = `impulse_n_s[1]`, x1 =
    /// `impulse_n_s[2]`, z1 = `stiffness`, in m).
    pub kind: u32,
    pub leg: u32,
    pub joint: u32,
    pub _reserved: u32,
    pub value: f64,
    pub impulse_n_s: [f64; 3],
    pub stiffness: f64,
    pub gain: f64,
}
impl_message!(Inject);

/// How the plant took an [`Inject`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum InjectOutcome {
    /// Applied at the reply's rendezvous (and logged in the run's `events.csv`).
    Applied = 1,
    /// Not applied; `reason` says why (not valid for this run, injection not allowed, another
    /// protocol version).
    Refused = 2,
}

/// Bytes of an [`InjectReply`]'s reason.
pub const INJECT_REASON_BYTES: usize = 512;

/// Plant → the one injector that sent [`Inject`] `id`: where it landed, or why not.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::InjectReply")]
pub struct InjectReply {
    /// `t_ns`: the rendezvous the plant took the injection at (where an applied one lands).
    pub header: Header,
    /// The [`Inject::id`] this answers.
    pub id: u64,
    /// An [`InjectOutcome`] as u32.
    pub outcome: u32,
    /// Bytes of `reason` used (UTF-8).
    pub reason_len: u32,
    /// Rendezvous before this one since the run started (its 0-based index).
    pub rendezvous: u64,
    pub reason: [u8; INJECT_REASON_BYTES],
}
impl_message!(InjectReply);

impl InjectReply {
    /// Injection `id` applied at rendezvous number `rendezvous`, at `t_ns`.
    pub fn applied(id: u64, t_ns: u64, rendezvous: u64) -> Self {
        InjectReply {
            header: Header::at(t_ns),
            id,
            outcome: InjectOutcome::Applied as u32,
            reason_len: 0,
            rendezvous,
            reason: [0; INJECT_REASON_BYTES],
        }
    }

    /// Injection `id` refused at rendezvous number `rendezvous` (`t_ns`) for `reason` (cut to
    /// [`INJECT_REASON_BYTES`] at a character boundary).
    pub fn refused(id: u64, t_ns: u64, rendezvous: u64, reason: &str) -> Self {
        let mut n = reason.len().min(INJECT_REASON_BYTES);
        while !reason.is_char_boundary(n) {
            n -= 1;
        }
        let mut r = InjectReply {
            outcome: InjectOutcome::Refused as u32,
            reason_len: n as u32,
            ..Self::applied(id, t_ns, rendezvous)
        };
        r.reason[..n].copy_from_slice(&reason.as_bytes()[..n]);
        r
    }

    /// The outcome, `None` for a number no plant sends.
    pub fn outcome(&self) -> Option<InjectOutcome> {
        match self.outcome {
            1 => Some(InjectOutcome::Applied),
            2 => Some(InjectOutcome::Refused),
            _ => None,
        }
    }

    /// Why it was refused (empty when applied; lossy if not UTF-8).
    pub fn reason(&self) -> String {
        let n = (self.reason_len as usize).min(INJECT_REASON_BYTES);
        String::from_utf8_lossy(&self.reason[..n]).into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn programs_refuse_too_many_instants() {
        let many = vec![0.0; MAX_TOGGLES + 1];
        let err = JointProgram::on_off(true, &many).unwrap_err();
        assert_eq!(err.needed, MAX_TOGGLES + 1);
        assert!(err.to_string().contains("MAX_TOGGLES"));
        assert_eq!(
            JointProgram::on_off(false, &many[..3])
                .unwrap()
                .toggles()
                .len(),
            3
        );
    }

    #[test]
    fn messages_are_fixed_size_and_aligned() {
        assert_eq!(core::mem::size_of::<Header>(), 24);
        assert_eq!(core::mem::size_of::<Observation>() % 8, 0);
        assert_eq!(core::mem::size_of::<Command>() % 8, 0);
        assert_eq!(core::mem::size_of::<PowerBatch>() % 8, 0);
        assert_eq!(core::mem::size_of::<Inject>(), 96);
        assert_eq!(
            core::mem::size_of::<InjectReply>(),
            48 + INJECT_REASON_BYTES
        );
    }

    #[test]
    fn inject_replies_carry_their_reason() {
        let r = InjectReply::refused(7, 20, 3, "leg: is 10");
        assert_eq!((r.id, r.header.t_ns, r.rendezvous), (7, 20, 3));
        assert_eq!(r.outcome(), Some(InjectOutcome::Refused));
        assert_eq!(r.reason(), "leg: is 10");
        let a = InjectReply::applied(7, 20, 3);
        assert_eq!(
            (a.outcome(), a.reason().as_str()),
            (Some(InjectOutcome::Applied), "")
        );
        // Cut at a character boundary: 'μ' is two bytes.
        let long = "μ".repeat(INJECT_REASON_BYTES);
        let r = InjectReply::refused(1, 0, 0, &long);
        assert_eq!(r.reason().chars().count(), INJECT_REASON_BYTES / 2);
    }

    #[test]
    fn kinds_round_trip() {
        for k in [
            ObservationKind::IterationStart,
            ObservationKind::Sample,
            ObservationKind::Shutdown,
        ] {
            assert_eq!(ObservationKind::from_u32(k as u32), Some(k));
        }
        assert_eq!(ObservationKind::from_u32(9), None);
        assert_eq!(ProgramAction::from_u32(2), Some(ProgramAction::Analog));
        assert_eq!(
            PowerEventKind::from_u32(4),
            Some(PowerEventKind::IterationEnd)
        );
    }
}
