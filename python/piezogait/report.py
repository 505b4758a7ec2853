"""What a controller process writes, in the Rust controller host's formats
(``controller-proc/src/host.rs``): ``iterations-<p>.csv`` row by row and
``controller-<p>.json`` at the end."""

import json
import math
import os

ITERATIONS_HEADER = (
    "leg,joint,controller,iteration,cost,error,sensing_on,converged,measurements,"
    "switching_instants_s,measured"
)


def rust_e9(x):
    """``format!("{:.9e}", x)`` of Rust: ``4.554216109e-2``, ``NaN``, ``inf``."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    mantissa, exp = f"{x:.9e}".split("e")
    return f"{mantissa}e{int(exp)}"


class IterationsCsv:
    """``iterations-<p>.csv``: rows grouped by leg in leg order (one part file per leg when
    a process hosts several, joined at the end), the header only in process 0's file."""

    def __init__(self, out, p, legs):
        self.path = os.path.join(out, f"iterations-{p}.csv")
        self.parts = {}
        for i, leg in enumerate(legs):
            path = self.path if len(legs) == 1 else os.path.join(out, f"iterations-{p}.leg-{leg}.part")
            f = open(path, "w")
            if p == 0 and i == 0:
                f.write(ITERATIONS_HEADER + "\n")
            self.parts[leg] = (path, f)
        self.order = list(legs)

    def row(self, leg, joint, kind, r, schedule_s, measured):
        f = self.parts[leg][1]
        f.write(
            f"{leg},{joint},{kind},{r.iteration},{rust_e9(r.cost)},{rust_e9(r.error)},"
            f"{int(r.sensing_on)},{int(r.converged)},{r.measurements},"
            + ";".join(rust_e9(t) for t in schedule_s)
            + ","
            + ";".join(rust_e9(y) for y in measured)
            + "\n"
        )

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


def write_report(out, p, legs):
    """``controller-<p>.json``: per-leg results and this process's peak memory."""
    from .shell import peak_rss_kib

    path = os.path.join(out, f"controller-{p}.json")
    with open(path, "w") as f:
        json.dump({"legs": legs, "peak_rss_kib": peak_rss_kib()}, f, indent=2)
