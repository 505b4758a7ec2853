#!/usr/bin/env python3
"""The HA law (3.18)-(3.20) in plain Python as a piezogait controller process.

Started by the launcher for a scenario with ``controller.kind = "external"`` and
``command = [".../ha_controller.py"]`` (see ``python/scenarios/external-python-ha-macro.toml``);
it needs a python3 with the ``iceoryx2`` bindings 0.10 on PATH (``python/README`` in the
repository's README section "Write your own controller")."""

import os
import sys

# The package sits next to this directory in the repository: no install step.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import piezogait  # noqa: E402
from piezogait.ha import Ha  # noqa: E402

if __name__ == "__main__":
    sys.exit(piezogait.serve(lambda ctx: Ha(ctx.params), program="ha_controller.py"))
