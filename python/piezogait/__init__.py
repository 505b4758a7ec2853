"""piezogait controllers in Python: write a ``JointController`` (``piezogait.api``), call
``piezogait.serve(factory)`` from a script, and select the script in a scenario with
``controller.kind = "external"``. The process speaks the protocol of the Rust controller
processes over the ``iceoryx2`` Python bindings (0.10, the version of the Rust crate)."""

from .api import (  # noqa: F401
    Analog,
    IterationReport,
    JointController,
    Keep,
    NO_SAMPLES,
    OnOff,
    SamplePlan,
)
from .shell import JointContext, ProtocolError, serve  # noqa: F401
