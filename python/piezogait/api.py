"""What a Python joint controller implements: the mirror of ``controllers/src/api.rs``.

A controller never reads a clock and never talks to the transport. The shell calls it at
rendezvous only: ``begin_iteration(k)`` at the start of each leg step iteration (the joint
is at rest, (3.8)) and ``on_sample(index, offset_ns, y)`` at each sample it asked for. Times
are offsets from the start of the current iteration: integer ns for rendezvous, float
seconds for switching instants.
"""

from dataclasses import dataclass, field
from typing import List, Optional, Union


@dataclass(frozen=True)
class Keep:
    """Keep applying the current program."""


@dataclass(frozen=True)
class OnOff:
    """On-off drive (3.12): ``initial_on`` from now; each instant of ``toggles_s`` (s after
    now, non-decreasing, >= 0) flips the level; the last level persists."""

    initial_on: bool
    toggles_s: List[float] = field(default_factory=list)


@dataclass(frozen=True)
class Analog:
    """Hold ``volts`` (clamped by the plant to [0, u_max]) until the next program."""

    volts: float


Program = Union[Keep, OnOff, Analog]


@dataclass(frozen=True)
class SamplePlan:
    """``count`` samples at ``first_ns + i * period_ns`` after the iteration start;
    ``measure`` False: rendezvous only (y is NaN, no sensing energy)."""

    first_ns: int = 0
    period_ns: int = 0
    count: int = 0
    measure: bool = True

    def shared_with(self, other: "SamplePlan") -> Optional["SamplePlan"]:
        """The plan two joints of one leg can share, None if they conflict."""
        if other.count == 0 or self == other:
            return self
        if self.count == 0:
            return other
        return None


NO_SAMPLES = SamplePlan()


@dataclass
class IterationReport:
    """What a controller reports about the iteration that just ended."""

    iteration: int = 0
    cost: float = float("nan")
    error: float = float("nan")
    sensing_on: bool = False
    converged: bool = False
    measurements: int = 0


class JointController:
    """One joint's controller. Subclass and implement every method."""

    #: Short name for reports (``legs[].controller`` in summary.json).
    kind = "python"
    #: What ``IterationReport.cost`` measures: ``"squared"`` (an output error squared) or
    #: ``"absolute"`` (a mean of absolute errors, HA's (3.19)); it picks the CSV column with
    #: the cost's unit (``cost_sq_rad2`` or ``cost_abs_rad``).
    cost_measure = "squared"

    def begin_iteration(self, k: int):
        """Start iteration ``k`` (1-based): return ``(program, SamplePlan)``."""
        raise NotImplementedError

    def on_sample(self, index: int, offset_ns: int, y: float) -> Program:
        """Sample ``index`` measured ``offset_ns`` after the iteration start: what to apply."""
        raise NotImplementedError

    def report(self) -> IterationReport:
        """The last finished iteration's report."""
        raise NotImplementedError

    def schedule_s(self) -> List[float]:
        """Switching instants of the current schedule (s after the iteration start)."""
        return []
