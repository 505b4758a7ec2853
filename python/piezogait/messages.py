"""ctypes mirrors of the lockstep messages of ``ipc-types/src/messages.rs``.

Every structure has the Rust message's ``#[repr(C)]`` layout and its iceoryx2 type name
(``type_name()``), so a Python port opens the same service as the Rust processes. The test
``tests/test_layout.py`` checks sizes, alignments and every field's offset against the Rust
layout (written by ``cargo test -p piezogait-tests --test python``), so the two cannot drift
apart silently: a changed Rust message fails that test until this file follows.
"""

import ctypes

#: ``ipc_types::PROTOCOL_VERSION``: a peer with another version is refused by name.
#: 2: injections are requests with an id, each answered by an ``InjectReply``.
PROTOCOL_VERSION = 2
#: ``ipc_types::MAX_JOINTS_PER_LEG``.
MAX_JOINTS_PER_LEG = 3
#: ``ipc_types::MAX_TOGGLES``: switching instants one joint program may carry.
MAX_TOGGLES = 128

# ObservationKind
ITERATION_START = 1
SAMPLE = 2
SHUTDOWN = 3
TICK = 4

# ProgramAction
ACTION_KEEP = 0
ACTION_ON_OFF = 1
ACTION_ANALOG = 2

# InjectOutcome
INJECT_APPLIED = 1
INJECT_REFUSED = 2
#: ``ipc_types::INJECT_REASON_BYTES``: bytes of an ``InjectReply``'s reason.
INJECT_REASON_BYTES = 512


class Header(ctypes.Structure):
    """Common first field: protocol version, simulation time (ns), sequence number."""

    _fields_ = [
        ("protocol", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("t_ns", ctypes.c_uint64),
        ("seq", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name():
        return "piezogait::Header"


class Observation(ctypes.Structure):
    """Plant -> controller of one leg, at a rendezvous."""

    _fields_ = [
        ("header", Header),
        ("leg", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("iteration", ctypes.c_uint64),
        ("offset_ns", ctypes.c_uint64),
        ("sample_index", ctypes.c_uint32),
        ("n_joints", ctypes.c_uint32),
        ("y", ctypes.c_double * MAX_JOINTS_PER_LEG),
    ]

    @staticmethod
    def type_name():
        return "piezogait::Observation"


class JointProgram(ctypes.Structure):
    """One joint's input program inside a Command."""

    _fields_ = [
        ("action", ctypes.c_uint32),
        ("initial_on", ctypes.c_uint32),
        ("n_toggles", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("volts", ctypes.c_double),
        ("toggles_s", ctypes.c_double * MAX_TOGGLES),
    ]

    @staticmethod
    def type_name():
        return "piezogait::JointProgram"


class Command(ctypes.Structure):
    """Controller -> plant for one leg: the answer to exactly one Observation."""

    _fields_ = [
        ("header", Header),
        ("leg", ctypes.c_uint32),
        ("n_joints", ctypes.c_uint32),
        ("answers_seq", ctypes.c_uint64),
        ("sample_first_ns", ctypes.c_uint64),
        ("sample_period_ns", ctypes.c_uint64),
        ("sample_count", ctypes.c_uint32),
        ("sample_measure", ctypes.c_uint32),
        ("joints", JointProgram * MAX_JOINTS_PER_LEG),
    ]

    @staticmethod
    def type_name():
        return "piezogait::Command"


class ControllerStatus(ctypes.Structure):
    """Controller -> monitor: what a joint controller reports about one finished iteration."""

    _fields_ = [
        ("header", Header),
        ("leg", ctypes.c_uint32),
        ("joint", ctypes.c_uint32),
        ("iteration", ctypes.c_uint64),
        ("cost", ctypes.c_double),
        ("error", ctypes.c_double),
        ("sensing_on", ctypes.c_uint32),
        ("converged", ctypes.c_uint32),
        ("measurements", ctypes.c_uint32),
        ("is_final", ctypes.c_uint32),
        ("sent", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name():
        return "piezogait::ControllerStatus"


class InjectRequest(ctypes.Structure):
    """``piezogait inject`` -> plant (Rust ``Inject``): a disturbance, with the id its reply names."""

    _fields_ = [
        ("header", Header),
        ("id", ctypes.c_uint64),
        ("kind", ctypes.c_uint32),
        ("leg", ctypes.c_uint32),
        ("joint", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("value", ctypes.c_double),
        ("impulse_n_s", ctypes.c_double * 3),
        ("stiffness", ctypes.c_double),
        ("gain", ctypes.c_double),
    ]

    @staticmethod
    def type_name():
        return "piezogait::InjectRequest"


class InjectReply(ctypes.Structure):
    """Plant -> the injector of request ``id``: the rendezvous it landed at, or why not."""

    _fields_ = [
        ("header", Header),
        ("id", ctypes.c_uint64),
        ("outcome", ctypes.c_uint32),
        ("reason_len", ctypes.c_uint32),
        ("rendezvous", ctypes.c_uint64),
        ("reason", ctypes.c_uint8 * INJECT_REASON_BYTES),
    ]

    @staticmethod
    def type_name():
        return "piezogait::InjectReply"

    def reason_text(self):
        """Why it was refused (empty when applied)."""
        n = min(self.reason_len, INJECT_REASON_BYTES)
        return bytes(self.reason[:n]).decode("utf-8", errors="replace")


#: The messages a piezogait process exchanges, by their Rust names.
MESSAGES = {
    "Header": Header,
    "Observation": Observation,
    "JointProgram": JointProgram,
    "Command": Command,
    "ControllerStatus": ControllerStatus,
    "Inject": InjectRequest,
    "InjectReply": InjectReply,
}


def layout(cls):
    """{"size", "align", "fields": {name: offset}} of a message class."""
    return {
        "size": ctypes.sizeof(cls),
        "align": ctypes.alignment(cls),
        "fields": {name: getattr(cls, name).offset for name, _ in cls._fields_},
    }
