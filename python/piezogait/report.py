"""What a controller process writes, in the Rust controller host's formats
(``controller-proc/src/records.rs``, ``host.rs``): ``iterations-<p>.csv``,
``instants-<p>.csv`` and ``measured-<p>.csv`` row by row and ``controller-<p>.json`` at the
end."""

import json
import math
import os

# The column conventions of ``ipc-types/src/columns.rs``: output units by ``run.output_unit``.
SUFFIX = {"rad": ("rad", "rad2"), "normalised": ("1", "1")}
ROBOT_JOINTS = ("lift", "swing")
STEMS = ("iterations", "instants", "measured")


def headers(unit):
    """The headers of ``iterations``, ``instants`` and ``measured`` (``records.rs``)."""
    u, u2 = SUFFIX[unit]
    return (
        f"leg,joint,joint_index,controller,iteration,cost_abs_{u},cost_sq_{u2},error_{u},"
        "sensing_on,converged,measurements",
        "leg,joint,joint_index,iteration,kind,k,instant_s",
        f"leg,joint,joint_index,iteration,k,measured_{u}",
    )


def joint_name(robot, j):
    """A ``joint`` cell: the robot's names, else ``joint<j>``."""
    return ROBOT_JOINTS[j] if robot and j < len(ROBOT_JOINTS) else f"joint{j}"


def rust_e9(x):
    """``format!("{:.9e}", x)`` of Rust: ``4.554216109e-2``, ``NaN``, ``inf``."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    mantissa, exp = f"{x:.9e}".split("e")
    return f"{mantissa}e{int(exp)}"


class _PartedCsv:
    """``<stem>-<p>.csv``: rows grouped by leg in leg order (one part file per leg when a
    process hosts several, joined at the end), the header only in process 0's file."""

    def __init__(self, out, stem, p, legs, header):
        self.path = os.path.join(out, f"{stem}-{p}.csv")
        self.parts = {}
        for i, leg in enumerate(legs):
            path = self.path if len(legs) == 1 else os.path.join(out, f"{stem}-{p}.leg-{leg}.part")
            f = open(path, "w")
            if p == 0 and i == 0:
                f.write(header + "\n")
            self.parts[leg] = (path, f)
        self.order = list(legs)

    def write(self, leg, text):
        self.parts[leg][1].write(text)

    def finish(self):
        for _, f in self.parts.values():
            f.close()
        if len(self.order) <= 1:
            return
        with open(self.path, "w") as out:
            for leg in self.order:
                part = self.parts[leg][0]
                with open(part) as f:
                    out.write(f.read())
                os.remove(part)


class IterationsCsv:
    """``iterations-<p>.csv``, ``instants-<p>.csv`` and ``measured-<p>.csv`` byte for byte as
    ``controller-proc/src/records.rs`` writes them: one value per cell."""

    def __init__(self, out, p, legs, robot=False, unit="rad"):
        self.robot = robot
        self.files = [_PartedCsv(out, stem, p, legs, h) for stem, h in zip(STEMS, headers(unit))]

    def row(self, leg, joint, controller, r, schedule_s, measured):
        """One record; ``controller`` is the joint's :class:`JointController`. Its estimate is
        what it applies (the Rust trait's default)."""
        name = joint_name(self.robot, joint)
        head = f"{leg},{name},{joint}"
        cost = rust_e9(r.cost)
        cells = f"{cost}," if controller.cost_measure == "absolute" else f",{cost}"
        iterations, instants, meas = self.files
        iterations.write(
            leg,
            f"{head},{controller.kind},{r.iteration},{cells},{rust_e9(r.error)},"
            f"{int(r.sensing_on)},{int(r.converged)},{r.measurements}\n",
        )
        rows = [
            f"{head},{r.iteration},{kind},{k},{rust_e9(t)}\n"
            for kind in ("applied", "estimate")
            for k, t in enumerate(schedule_s, 1)
        ]
        instants.write(leg, "".join(rows))
        meas.write(leg, "".join(f"{head},{r.iteration},{k},{rust_e9(y)}\n" for k, y in enumerate(measured, 1)))

    def finish(self):
        for f in self.files:
            f.finish()


class Histogram:
    """Quantiles of positive integers in constant memory: buckets 1 % wide (the Rust host
    keeps an hdrhistogram of 3 significant digits)."""

    RATIO = math.log(1.01)

    def __init__(self):
        self.counts = {}
        self.n = 0
        self.max = 0

    def record(self, v):
        b = int(math.log(v) / self.RATIO)
        self.counts[b] = self.counts.get(b, 0) + 1
        self.n += 1
        self.max = max(self.max, v)

    def quantile(self, q):
        if self.n == 0:
            return 0
        rank = max(1, math.ceil(q * self.n))
        seen = 0
        for b in sorted(self.counts):
            seen += self.counts[b]
            if seen >= rank:
                return min(self.max, int(round(math.exp((b + 1) * self.RATIO))))
        return self.max


def peak_rss_kib():
    """VmHWM of /proc/self/status, KiB (None if unreadable)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def write_report(out, p, legs):
    """``controller-<p>.json``: per-leg results and this process's peak memory."""
    path = os.path.join(out, f"controller-{p}.json")
    with open(path, "w") as f:
        json.dump({"legs": legs, "peak_rss_kib": peak_rss_kib()}, f, indent=2)
