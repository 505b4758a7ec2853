"""The heuristic adaptive (HA) on-off law of §3.3 in plain Python: (3.17)-(3.20).

Input law (3.20): on on [0, tau_p), off on [tau_p, tau_s), then from tau_s a square wave at
f_d that is on for tau_d at the start of each period, until t_N; off after. Samples at
Ts, 2Ts, ... <= t_N: y_p = y(t1), y_s = y(t2), y_d = mean of y(t3..tN). After each measured
iteration, (3.18) with the change limits (3.17)::

    tau_p += clamp(gamma_p (r - y_p),        +-max_change_p)
    tau_s += clamp(gamma_s (y_s - y_p),      +-max_change_s)
    tau_d += clamp(gamma_d/f_d (r - y_d),    +-max_change_d)

then each tau is clamped to its range and to 0 <= tau_p <= tau_s <= t_N, 0 <= tau_d <= 1/f_d.
Cost (3.19): (|y_p - r| + |y_s - y_p| + |y_d - r|)/3; error: the max of the three. Sensing
turns off once the error stayed within ``tolerance`` for ``hold_iterations`` measured
iterations (§5.1). Every floating-point operation is the one ``controllers/src/ha.rs`` does,
in the same order, so this law gives the built-in HA's trajectory bit for bit.
"""

import math

from .api import IterationReport, JointController, Keep, NO_SAMPLES, OnOff, SamplePlan

DEFAULTS = {
    "r": 0.5,
    "tau_p_s": 0.002,
    "tau_s_s": 0.010,
    "tau_d_s": 0.001,
    "gamma_p": 0.009,
    "gamma_s": 0.008,
    "gamma_d_eff_s": 0.008,
    "f_d_hz": 150.0,
    "sample_period_ns": 8_300_000,
    "step_duration_s": 0.05,
    "max_change_p_s": 0.005,
    "max_change_s_s": 0.005,
    "max_change_d_s": 0.005,
    "tau_p_range_s": [0.0, 10.0],
    "tau_s_range_s": [0.0, 10.0],
    "tau_d_range_s": [0.0, 10.0],
    "sensing_off": {"tolerance": 0.01, "hold_iterations": 3, "recheck_every": 0},
}


def _clamp(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


def s_to_ns(s):
    return max(0, round(s * 1e9))


def on_off_from_intervals(intervals):
    """(initial_on, toggles) of the union of on-intervals (open_loop.rs's OnOffSchedule)."""
    iv = sorted(((max(a, 0.0), b) for a, b in intervals if b > a and b > max(a, 0.0)), key=lambda x: x[0])
    merged = []
    for a, b in iv:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    initial_on, toggles = False, []
    for a, b in merged:
        if a == 0.0:
            initial_on = True
        else:
            toggles.append(a)
        toggles.append(b)
    return initial_on, toggles


class Ha(JointController):
    """HA for one joint; ``params`` as ``[controller.ha]`` (missing keys: the defaults)."""

    kind = "python-ha"
    cost_measure = "absolute"

    def __init__(self, params):
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"params: unknown keys {sorted(unknown)}; allowed: {sorted(DEFAULTS)}")
        p = dict(DEFAULTS)
        p.update(params)
        p["sensing_off"] = {**DEFAULTS["sensing_off"], **params.get("sensing_off", {})}
        self.p = p
        if not (0 < p["step_duration_s"] <= 10 and 0 < p["f_d_hz"] <= 1e6):
            raise ValueError("params.step_duration_s in (0, 10] and params.f_d_hz in (0, 1e6] required")
        self.count = s_to_ns(p["step_duration_s"]) // p["sample_period_ns"]
        if self.count < 3:
            raise ValueError("params.sample_period_ns: step_duration_s must hold at least 3 samples")
        self.tau = self._clamp([p["tau_p_s"], p["tau_s_s"], p["tau_d_s"]])
        self.samples = [math.nan] * self.count
        self.got = [False] * self.count
        self.received = 0
        self.off = False
        self.consecutive = 0
        self.open_loop_count = 0
        self.mode = "adapt"
        self._report = IterationReport()

    def _clamp(self, tau):
        p = self.p
        t_n = p["step_duration_s"]

        def c(v, r, lo, hi):
            return _clamp(_clamp(v, r[0], r[1]), lo, max(hi, lo))

        tp = c(tau[0], p["tau_p_range_s"], 0.0, t_n)
        ts = c(tau[1], p["tau_s_range_s"], tp, t_n)
        td = c(tau[2], p["tau_d_range_s"], 0.0, 1.0 / p["f_d_hz"])
        return [tp, ts, td]

    def _schedule(self):
        tp, ts, td = self.tau
        t_n = self.p["step_duration_s"]
        period = 1.0 / self.p["f_d_hz"]
        on = [(0.0, min(tp, t_n))]
        i = 0
        while True:
            start = ts + float(i) * period
            if start >= t_n:
                break
            on.append((start, min(start + td, t_n)))
            i += 1
        return on_off_from_intervals(on)

    def begin_iteration(self, k):
        so = self.p["sensing_off"]
        if not self.off:
            self.mode = "adapt"
        else:
            self.open_loop_count += 1
            every = so["recheck_every"]
            self.mode = "recheck" if every > 0 and self.open_loop_count % every == 0 else "replay"
        measure = self.mode != "replay"
        self.samples = [math.nan] * self.count
        self.got = [False] * self.count
        self.received = 0
        self._report = IterationReport(k, math.nan, math.nan, measure, self.off, 0)
        initial_on, toggles = self._schedule()
        ts = self.p["sample_period_ns"]
        plan = SamplePlan(ts, ts, self.count, True) if measure else NO_SAMPLES
        return OnOff(initial_on, toggles), plan

    def on_sample(self, index, offset_ns, y):
        if self._report.sensing_on and index < self.count and not self.got[index]:
            self.samples[index] = y
            self.got[index] = True
            self.received += 1
            self._report.measurements += 1
            if self.received == self.count:
                self._finish()
        return Keep()

    def _finish(self):
        p, r = self.p, self.p["r"]
        y_p, y_s = self.samples[0], self.samples[1]
        acc = 0.0
        for v in self.samples[2:]:
            acc += v
        y_d = acc / float(len(self.samples) - 2)
        error = max(max(abs(y_p - r), abs(y_s - y_p)), abs(y_d - r))
        self._report.cost = (abs(y_p - r) + abs(y_s - y_p) + abs(y_d - r)) / 3.0
        self._report.error = error
        if self._record(error) and math.isfinite(error):
            step = lambda g, e, mx: _clamp(g * e, -mx, mx)  # noqa: E731
            t = self.tau
            self.tau = self._clamp(
                [
                    t[0] + step(p["gamma_p"], r - y_p, p["max_change_p_s"]),
                    t[1] + step(p["gamma_s"], y_s - y_p, p["max_change_s_s"]),
                    t[2] + step(p["gamma_d_eff_s"], r - y_d, p["max_change_d_s"]),
                ]
            )
        self._report.converged = self.off

    def _record(self, error):
        """sensing_off.rs's record: whether to adapt on this measurement."""
        so = self.p["sensing_off"]
        ok = math.isfinite(error) and error <= so["tolerance"]
        if self.mode == "recheck":
            if ok:
                return False
            self.off = False
            self.consecutive = 0
            return True
        self.consecutive = self.consecutive + 1 if ok else 0
        hold = so["hold_iterations"]
        if hold > 0 and self.consecutive >= hold:
            if not self.off:
                self.off = True
                self.open_loop_count = 0
            return False
        return True

    def report(self):
        return self._report

    def schedule_s(self):
        return self._schedule()[1]
