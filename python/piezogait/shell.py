"""A Python controller process: the same protocol as ``piezogait-controller``.

``serve(factory)`` is the whole ``main`` of a controller program: it reads the host file the
launcher passes (``--host HOST.json --out DIR``), builds one controller per external joint
with ``factory(ctx)``, creates the iceoryx2 ports in the order of
``controller-proc/src/process.rs`` and answers the plant until the run ends, then writes
``controller-<p>.json`` and ``iterations-<p>.csv`` like the Rust controller host.

Readiness handshake, in order (the plant starts the lockstep once every controller
process's ``plant/wake`` notifier exists, so it is created last):

1. per hosted leg: subscriber on ``leg/<i>/obs``, publisher on ``leg/<i>/cmd``;
2. publisher on ``ctl/<p>/status``; listener on ``ctl/<p>/wake``; notifier on
   ``monitor/wake``; listener on ``monitor/done``;
3. wait for each leg's plant publisher and subscriber, then the monitor's status subscriber;
4. notifier on ``plant/wake``.
"""

import json
import math
import os
import random
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, List

from . import messages as m
from .api import Analog, IterationReport, Keep, NO_SAMPLES, OnOff
from .report import IterationsCsv, Histogram, peak_rss_kib, write_report

MAX_CONTROLLER_PROCS = 32
# Buffer sizes of ipc_types::transport::iox::StreamShape.
LOCKSTEP_BUFFER = 16
BULK_BUFFER = 512


class ProtocolError(Exception):
    """A message that breaks the lockstep contract, naming the stream."""


@dataclass
class JointContext:
    """What the factory is told about the joint it builds a controller for."""

    leg: int
    joint: int
    #: This joint's seed (``models::seed::controller_seed``): seed any randomness with it.
    seed: int
    #: The joint's ``[controller.external.params]``.
    params: Dict[str, Any]
    #: The run's parameters (``RunParams`` as JSON).
    run: Dict[str, Any]
    #: The joint preset's nominal model: ``a`` (rows), ``b``, ``c``, ``u_max_v``.
    nominal: Dict[str, Any]


def _args(argv):
    flags = {}
    for flag, value in zip(argv, argv[1:]):
        if flag in ("--host", "--out"):
            flags[flag] = value
    for flag in ("--host", "--out"):
        if flag not in flags:
            raise ValueError(f"missing {flag} (usage: --host HOST.json --out DIR)")
    return flags["--host"], flags["--out"]


def serve(factory: Callable[[JointContext], Any], program: str = "python-controller") -> int:
    """Joins the run this process was started for; returns the exit code (0 on success,
    1 after printing ``program: error`` on stderr, which the launcher shows)."""
    try:
        host_path, out = _args(sys.argv)
        with open(host_path) as f:
            host = json.load(f)
        _serve_host(host, out, factory)
        return 0
    except Exception as e:  # noqa: BLE001 - one line for the launcher, whatever failed
        print(f"{program}: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        return 1


def _build(host, factory):
    run = host["run"]
    p = host["proc_index"]
    legs = [leg for leg in range(run["legs"]) if run["leg_host"][leg] == p]
    external = host.get("external") or []
    seeds = host.get("external_seeds") or []
    built = []
    for i, leg in enumerate(legs):
        joints = []
        for j in range(run["joints_per_leg"]):
            params = external[j] if j < len(external) else None
            if params is None:
                raise ValueError(
                    f"leg {leg} joint {j}: its controller is built in; a Python controller "
                    "process hosts external joints only (give every joint kind = \"external\")"
                )
            ctx = JointContext(leg, j, seeds[i][j], params, run, host["nominal"])
            joints.append(factory(ctx))
        built.append((leg, joints))
    return built


def _serve_host(host, out, factory):
    import iceoryx2 as iox

    iox.set_log_level(iox.LogLevel.Error)
    run = host["run"]
    p = host["proc_index"]
    legs = _build(host, factory)
    ports = _Ports(iox, run, p, [leg for leg, _ in legs])
    unit = run.get("output_unit", "rad")
    csv = IterationsCsv(out, p, [leg for leg, _ in legs], bool(run.get("robot", False)), unit)
    states = [_LegState(leg, joints) for leg, joints in legs]
    blocking = run["wait"] == "blocking"
    jitter_ns = int(run.get("jitter_us", 0)) * 1000
    jitter = random.SystemRandom()
    # Twice the plant's timeout and a second: the plant, which knows whom it waits for,
    # fails first when a controller stops answering (RunParams::follower_timeout).
    follower_s = 2 * run["timeout_s"] + 1
    since = time.monotonic()
    while any(not s.done for s in states):
        progressed = False
        for i, st in enumerate(states):
            if st.done:
                continue
            obs = ports.receive(i)
            if obs is None:
                continue
            progressed = True
            cmd = st.answer(obs, ports, csv)
            if jitter_ns:
                # --debug-jitter-us: timing noise on purpose (unseeded), never part of a result.
                until = time.perf_counter_ns() + jitter.randint(0, jitter_ns)
                while time.perf_counter_ns() < until:
                    pass
            ports.send_command(i, cmd)
            if blocking:
                ports.plant_bell.notify()
        if progressed:
            since = time.monotonic()
            continue
        waited = time.monotonic() - since
        if waited > follower_s:
            raise TimeoutError(f"timed out after {waited:.1f} s waiting for the plant's next observation")
        if blocking:
            ports.doorbell.timed_wait(iox.Duration.from_millis(50))
    final = m.ControllerStatus()
    final.is_final = 1
    final.sent = ports.status_sent
    ports.send_status(final)
    ports.monitor_bell.notify()
    csv.finish()
    write_report(out, p, [s.result() for s in states])
    # Our unread statuses live in our shared memory: stay until the monitor has read them.
    ports.await_monitor(follower_s)


class _Ports:
    """The iceoryx2 ports of one controller process, created in the handshake's order."""

    def __init__(self, iox, run, p, legs):
        self.iox = iox
        rid = run["run_id"]
        name = lambda rest: iox.ServiceName.new(f"piezogait/{rid}/{rest}")  # noqa: E731
        timeout = run["timeout_s"]
        self.node = (
            iox.NodeBuilder.new()
            .name(iox.NodeName.new(f"piezogait-controller-{p}"))
            .signal_handling_mode(iox.SignalHandlingMode.Disabled)
            .create(iox.ServiceType.Ipc)
        )
        self.obs_names = [f"piezogait/{rid}/leg/{leg}/obs" for leg in legs]
        self.obs, self.cmd, self.services = [], [], []
        self.expected = [0] * len(legs)
        self.cmd_sent = [0] * len(legs)
        for leg in legs:
            o = self._stream(name(f"leg/{leg}/obs"), m.Observation, LOCKSTEP_BUFFER)
            c = self._stream(name(f"leg/{leg}/cmd"), m.Command, LOCKSTEP_BUFFER)
            self.services += [o, c]
            self.obs.append(o.subscriber_builder().create())
            self.cmd.append(self._publisher(c))
        status = self._stream(name(f"ctl/{p}/status"), m.ControllerStatus, BULK_BUFFER)
        self.status = self._publisher(status)
        self.status_sent = 0
        wake = self._event(name(f"ctl/{p}/wake"))
        self.doorbell = wake.listener_builder().create()
        mon = self._event(name("monitor/wake"))
        self.monitor_bell = mon.notifier_builder().create()
        done = self._event(name("monitor/done"))
        self.monitor_done = done.listener_builder().create()
        self.services += [status, wake, mon, done]
        for i, leg in enumerate(legs):
            o, c = self.services[2 * i], self.services[2 * i + 1]
            self._wait(lambda: o.dynamic_config.number_of_publishers >= 1, f"leg/{leg}/obs", timeout)
            self._wait(lambda: c.dynamic_config.number_of_subscribers >= 1, f"leg/{leg}/cmd", timeout)
        self._wait(lambda: status.dynamic_config.number_of_subscribers >= 1, f"ctl/{p}/status", timeout)
        # Created last: the plant starts the lockstep once every controller's bell exists.
        plant = self._event(name("plant/wake"))
        self.services.append(plant)
        self.plant_bell = plant.notifier_builder().create()

    def _stream(self, service_name, payload, buffer):
        return (
            self.node.service_builder(service_name)
            .publish_subscribe(payload)
            .enable_safe_overflow(False)
            .history_size(0)
            .subscriber_max_buffer_size(buffer)
            .max_publishers(1)
            .max_subscribers(1)
            .open_or_create()
        )

    def _publisher(self, service):
        strategy = self.iox.BackpressureStrategy.RetryUntilDelivered
        return service.publisher_builder().backpressure_strategy(strategy).create()

    def _event(self, service_name):
        n = MAX_CONTROLLER_PROCS + 4
        return (
            self.node.service_builder(service_name)
            .event()
            .max_notifiers(n)
            .max_listeners(n)
            .open_or_create()
        )

    @staticmethod
    def _wait(ready, what, timeout_s):
        start = time.monotonic()
        while not ready():
            if time.monotonic() - start > timeout_s:
                raise TimeoutError(f"timed out after {timeout_s} s waiting for peers to connect to {what}")
            time.sleep(0.0002)

    def receive(self, i):
        sample = self.obs[i].receive()
        if sample is None:
            return None
        obs = m.Observation.from_buffer_copy(sample.payload().contents)
        sample.delete()
        h = obs.header
        stream = self.obs_names[i]
        if h.protocol != m.PROTOCOL_VERSION:
            raise ProtocolError(
                f"stream {stream}: peer speaks protocol version {h.protocol}, this Python "
                f"package speaks {m.PROTOCOL_VERSION}; use the package of the same checkout"
            )
        if h.seq != self.expected[i]:
            what = "sequence gap" if h.seq > self.expected[i] else "duplicate message"
            raise ProtocolError(f"stream {stream}: {what}: expected message {self.expected[i]}, got {h.seq}")
        self.expected[i] += 1
        return obs

    def _send(self, publisher, msg, stream):
        if publisher.send_copy(msg) == 0:
            raise ProtocolError(f"stream {stream}: no subscriber is connected: the message would be lost")

    def send_command(self, i, cmd):
        cmd.header.protocol = m.PROTOCOL_VERSION
        cmd.header.seq = self.cmd_sent[i]
        self._send(self.cmd[i], cmd, self.obs_names[i].replace("/obs", "/cmd"))
        self.cmd_sent[i] += 1

    def send_status(self, status):
        status.header.protocol = m.PROTOCOL_VERSION
        status.header.seq = self.status_sent
        self._send(self.status, status, "status")
        self.status_sent += 1

    def await_monitor(self, timeout_s):
        start = time.monotonic()
        while True:
            waited = time.monotonic() - start
            if waited >= timeout_s:
                raise TimeoutError("timed out waiting for the monitor's confirmation that it read every message")
            # iceoryx2 takes a wait under 1 µs as "no timeout": never ask for less than 1 ms.
            left = max(timeout_s - waited, 1e-3)
            if self.monitor_done.timed_wait(self.iox.Duration.from_secs_f64(left)):
                return


def _to_wire(program, leg, joint):
    w = m.JointProgram()
    if isinstance(program, Keep):
        w.action = m.ACTION_KEEP
    elif isinstance(program, OnOff):
        toggles = list(program.toggles_s)
        if len(toggles) > m.MAX_TOGGLES:
            raise ValueError(
                f"leg {leg} joint {joint}: switching instants in one program needs "
                f"{len(toggles)} but the message capacity is {m.MAX_TOGGLES} (constant MAX_TOGGLES)"
            )
        w.action = m.ACTION_ON_OFF
        w.initial_on = 1 if program.initial_on else 0
        w.n_toggles = len(toggles)
        for k, t in enumerate(toggles):
            w.toggles_s[k] = t
    elif isinstance(program, Analog):
        w.action = m.ACTION_ANALOG
        w.volts = program.volts
    else:
        raise TypeError(f"leg {leg} joint {joint}: not a program: {program!r}")
    return w


class _LegState:
    """A hosted leg's controllers and what the shell keeps of its run (shell.rs's LegState)."""

    def __init__(self, leg, joints):
        self.leg = leg
        self.joints = joints
        n = len(joints)
        self.measurements: List[List[float]] = [[] for _ in range(n)]
        self.schedules: List[List[float]] = [[] for _ in range(n)]
        self.sampled = [False] * n
        self.samples = 0
        self.done = False
        self.compute = Histogram()
        self.iterations = 0
        self.final_error = None
        self.converged_at = None
        self.switches_last = 0
        self.measurements_used = 0

    def answer(self, obs, ports, csv):
        t = obs.header.t_ns
        if obs.leg != self.leg:
            raise ProtocolError(f"leg {self.leg}: observation names leg {obs.leg}")
        cmd = m.Command()
        cmd.header.t_ns = t
        cmd.leg = obs.leg
        cmd.n_joints = len(self.joints)
        cmd.answers_seq = obs.header.seq
        cmd.sample_measure = 1
        started = time.perf_counter_ns()
        if obs.kind == m.ITERATION_START:
            if obs.iteration > 1:
                self._close(ports, csv, t)
                # Statuses are transport work, not controller compute.
                started = time.perf_counter_ns()
            self._begin(obs.iteration, cmd)
        elif obs.kind in (m.SAMPLE, m.TICK):
            for j, c in enumerate(self.joints):
                if not self.sampled[j]:
                    continue
                y = obs.y[min(j, m.MAX_JOINTS_PER_LEG - 1)]
                if obs.kind == m.SAMPLE:
                    self.measurements[j].append(y)
                cmd.joints[j] = _to_wire(c.on_sample(obs.sample_index, obs.offset_ns, y), self.leg, j)
        elif obs.kind == m.SHUTDOWN:
            self._close(ports, csv, t)
            self.done = True
        else:
            raise ProtocolError(f"leg {self.leg}: unknown observation kind {obs.kind}")
        self.compute.record(max(1, time.perf_counter_ns() - started))
        return cmd

    def _begin(self, k, cmd):
        plan = None
        for j, c in enumerate(self.joints):
            program, samples = c.begin_iteration(k)
            self.schedules[j] = list(c.schedule_s())
            cmd.joints[j] = _to_wire(program, self.leg, j)
            self.sampled[j] = samples.count > 0
            shared = (plan or samples).shared_with(samples)
            if shared is None:
                raise ValueError(
                    f"leg {self.leg} joint {j}: sample plan {samples} differs from the other "
                    f"joints' {plan}: the joints of one leg share one sensing schedule"
                )
            plan = shared
        plan = plan or NO_SAMPLES
        cmd.sample_first_ns = plan.first_ns
        cmd.sample_period_ns = plan.period_ns
        cmd.sample_count = plan.count
        cmd.sample_measure = 1 if plan.measure else 0
        self.samples = plan.count

    def _close(self, ports, csv, t):
        for j, c in enumerate(self.joints):
            r: IterationReport = c.report()
            s = m.ControllerStatus()
            s.header.t_ns = t
            s.leg, s.joint, s.iteration = self.leg, j, r.iteration
            s.cost, s.error = r.cost, r.error
            s.sensing_on, s.converged = int(r.sensing_on), int(r.converged)
            s.measurements = r.measurements
            ports.send_status(s)
            csv.row(self.leg, j, c, r, self.schedules[j], self.measurements[j])
            self.measurements_used += r.measurements
            if j == 0:
                self.iterations += 1
                if math.isfinite(r.error):
                    self.final_error = r.error
                if r.converged and self.converged_at is None:
                    self.converged_at = r.iteration
                self.switches_last = len(self.schedules[j])
            self.schedules[j] = []
            self.measurements[j] = []
        ports.monitor_bell.notify()

    def result(self):
        return {
            "leg": self.leg,
            "controller": self.joints[0].kind if self.joints else "none",
            "iterations": self.iterations,
            "final_error": self.final_error,
            "iterations_to_converge": self.converged_at,
            "switches_per_iteration": self.switches_last,
            "samples_per_iteration": self.samples,
            "measurements_used": self.measurements_used,
            "compute_ns": {"p50": self.compute.quantile(0.5), "max": self.compute.max},
        }


__all__ = ["JointContext", "ProtocolError", "serve", "peak_rss_kib", "os"]
