"""rclpy against the real `flapwing node`, over DDS, in another process.

Run (starts DDS: only inside a private loopback-only network namespace; conftest.py refuses
otherwise):

    cargo build --release && scripts/setup-ros-venv.sh && scripts/test-interop.sh
    scripts/test-interop.sh -k latency -s      # a subset, with the printed latencies/counts

TestSharedR3Node runs the read-only checks and the rejected changes on one R3 node
(`--rate max`), which is stopped at the end of the class. Every other test starts its own
`target/release/flapwing node --duration 120 --publish-rate 200 ...` and stops it at teardown
(SIGINT, then SIGKILL). Counting uses reliable QoS with depth >= 100, every wait is bounded,
and latencies are printed (`-s` shows them), never asserted. Helper clients (a vanishing
subscriber, a 10 kHz command flood, a fresh observer) are in support/client.py.
support/fake_node.py is an rclpy stand-in, used only while developing the harness.

Note: at --rate max the node makes about 4000-5000 wingbeats per wall second. A Python reader
gets only part of the reliable wingbeat stream (gaps), so tests at max rate select summaries by
their coefficients and wingbeat index, never by contiguity. Contiguity is checked at --rate 1.0.

Reference values (from the offline solver, `flapwing simulate [...] --json`, which the
fixed-step engine matches to 1e-4):
  R3                 L 1.5672  PL 0.2883 s/m  figure-of-eight, stroke +-85.43 deg,
                     deviation -5.16..+9.32 deg, rotation +-71.37 deg
  R3 with k_psi 16   L 1.4020  PL 0.3290
  B3                 L 0.9324  PL 0.3465
"""

from __future__ import annotations

import math
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from conftest import B3, R3, ask, coeffs_of, percentile, qos, same_coeffs, stamp_s, thread_names, wait_future, wait_until

from rclpy.parameter import Parameter, parameter_value_to_python

from diagnostic_msgs.msg import DiagnosticArray
from flapwing_msgs.msg import CommandStatus, WingAero, WingbeatSummary, WingCommand, WingPower, WingState
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

pytestmark = pytest.mark.dds

HERE = Path(__file__).resolve().parent
CLIENT = HERE / "support" / "client.py"

R3_L, R3_PL = 1.5672, 0.2883
B3_L, B3_PL = 0.9324, 0.3465
R3_KPSI16_L, R3_KPSI16_PL = 1.4020, 0.3290
L_TOL = 1e-2
PL_TOL = 1e-2
TRANSIENT = 30  # wingbeats skipped after a start or a coefficient change (thesis: ~20)
WINDOW = 10  # wingbeats then averaged/checked
MASS, GRAVITY = 2.0e-6, 9.81  # params/defaults.yaml
# Samples (state, aero, power, /tf) per wall second: 4 x 200/s + thousands of wingbeat summaries
# per second at --rate max stays within what one single-threaded rclpy executor takes.
PUBLISH_RATE = 200

BE = qos(False, 1000)
REL = qos(True, 1000)
REL_TL = qos(True, 1000, latched=True)
CMD_QOS = qos(True, 100)

TOPICS = {  # name: (type, reader QoS, DDS-level type name as rclpy's graph reports it)
    "/flapwing/state": (WingState, BE, "flapwing_msgs/msg/WingState"),
    "/flapwing/aero": (WingAero, BE, "flapwing_msgs/msg/WingAero"),
    "/flapwing/power": (WingPower, BE, "flapwing_msgs/msg/WingPower"),
    "/flapwing/wingbeat": (WingbeatSummary, REL_TL, "flapwing_msgs/msg/WingbeatSummary"),
    "/flapwing/command_status": (CommandStatus, REL_TL, "flapwing_msgs/msg/CommandStatus"),
    "/tf": (TFMessage, REL, "tf2_msgs/msg/TFMessage"),
    "/flapwing/marker": (Marker, REL_TL, "visualization_msgs/msg/Marker"),
    "/diagnostics": (DiagnosticArray, REL, "diagnostic_msgs/msg/DiagnosticArray"),
}
SERVICES = ["/flapwing/reset", "/flapwing/pause", "/flapwing/resume"]
PARAMS = ["k_phi", "k_theta", "k_psi", "m_max", "flap_frequency"]


# ---- the client side: subscriptions, commands, parameters --------------------------------


class Sub:
    """A subscription recording (perf_counter at receipt, message)."""

    def __init__(self, node, topic, qos=None):
        msg_type, default_qos, _ = TOPICS[topic]
        qos = qos or default_qos
        self.topic = topic
        self.node = node
        self.lock = threading.Lock()
        self.items: list[tuple[float, object]] = []
        self.sub = node.create_subscription(msg_type, topic, self._cb, qos)

    def _cb(self, msg):
        t = time.perf_counter()
        with self.lock:
            self.items.append((t, msg))

    def __len__(self):
        with self.lock:
            return len(self.items)

    def msgs(self, start=0):
        with self.lock:
            return [m for _, m in self.items[start:]]

    def timed(self, start=0):
        with self.lock:
            return list(self.items[start:])

    def wait(self, n, timeout, node_proc=None):
        def enough():
            if node_proc is not None and not node_proc.alive():
                raise AssertionError(f"node exited (code {node_proc.proc.returncode}) while waiting for {self.topic}:\n"
                                     f"{node_proc.log_tail()}")
            return len(self) >= n

        wait_until(enough, timeout, what=f"{n} message(s) on {self.topic} (have {len(self)})")
        return self.msgs()

    def close(self):
        self.node.destroy_subscription(self.sub)


class Client:
    """Everything a test needs to talk to one running node."""

    def __init__(self, ros, node_proc, topics=tuple(TOPICS), qos=None):
        self.ros = ros
        self.node = ros.node
        self.proc = node_proc
        self.subs = {t: Sub(self.node, t, (qos or {}).get(t)) for t in topics}
        self.cmd_pub = self.node.create_publisher(WingCommand, "/flapwing/command", CMD_QOS)
        self._params = None

    def __getitem__(self, topic) -> Sub:
        return self.subs[topic]

    @property
    def state(self):
        return self.subs["/flapwing/state"]

    @property
    def wingbeat(self):
        return self.subs["/flapwing/wingbeat"]

    @property
    def status(self):
        return self.subs["/flapwing/command_status"]

    def close(self):
        for s in self.subs.values():
            s.close()
        self.node.destroy_publisher(self.cmd_pub)
        if self._params is not None:
            for attr in [a for a in vars(self._params) if a.endswith("_client")]:
                self.node.destroy_client(getattr(self._params, attr))
            self._params = None

    def wait_ready(self, timeout=30.0):
        """Node is up, publishing, and has matched our command publisher and status reader."""
        t0 = time.perf_counter()
        self.state.wait(1, timeout, self.proc)
        t_state = time.perf_counter() - t0
        wait_until(lambda: self.cmd_pub.get_subscription_count() >= 1, timeout,
                   what="the node's /flapwing/command subscription to match our publisher")
        wait_until(lambda: self.status.sub.get_publisher_count() >= 1, timeout,
                   what="the node's /flapwing/command_status publisher to match our reader")
        time.sleep(0.3)  # let transient-local history (old statuses) arrive before anyone counts
        print(f"[ready] first state after {t_state:.2f} s, matched after {time.perf_counter() - t0:.2f} s")

    def send(self, **c):
        m = WingCommand(**{k: float(v) for k, v in c.items()})
        m.header.stamp = self.node.get_clock().now().to_msg()
        self.cmd_pub.publish(m)

    def command(self, timeout=10.0, **c):
        """Publishes one command, returns (CommandStatus, seconds until it arrived)."""
        n = len(self.status)
        t0 = self.last_sent = time.perf_counter()
        self.send(**c)
        self.status.wait(n + 1, timeout, self.proc)
        t, st = self.status.timed(n)[0]
        return st, t - t0

    # parameters, through rclpy's AsyncParameterClient (SetParameters & co services)
    @property
    def params(self):
        if self._params is None:
            from rclpy.parameter_client import AsyncParameterClient

            self._params = AsyncParameterClient(self.node, "/flapwing")
            assert self._params.wait_for_services(timeout_sec=15.0), "parameter services of /flapwing not found"
        return self._params

    def get_params(self, names, timeout=10.0):
        resp = ask(lambda: self.params.get_parameters(names), f"get_parameters {names}", timeout)
        return {n: parameter_value_to_python(v) for n, v in zip(names, resp.values)}

    def set_params(self, timeout=10.0, **values):
        ps = [Parameter(k, value=float(v) if isinstance(v, (int, float)) else v) for k, v in values.items()]
        resp = wait_future(self.params.set_parameters(ps), timeout, what=f"set_parameters {values}")
        return resp.results

    def trigger(self, name, timeout=10.0):
        cli = self.node.create_client(Trigger, name)
        try:
            assert cli.wait_for_service(timeout_sec=timeout), f"service {name} not available"
            return wait_future(cli.call_async(Trigger.Request()), timeout, what=f"{name} response")
        finally:
            self.node.destroy_client(cli)

    # wingbeat summaries
    def summaries(self, coeffs=None, after=None):
        out = []
        for s in self.wingbeat.msgs():
            if coeffs is not None and not same_coeffs(coeffs_of(s.coefficients), coeffs):
                continue
            if after is not None and stamp_s(s.header) <= after:
                continue
            out.append(s)
        return out

    def steady(self, coeffs, timeout=60.0):
        """The last `WINDOW` summaries with these coefficients and wingbeat index >= TRANSIENT
        (for a wing started from rest or reset: the wingbeat index counts from there)."""

        def have():
            if not self.proc.alive():
                raise AssertionError(f"node exited while waiting for wingbeats:\n{self.proc.log_tail()}")
            return len([s for s in self.summaries(coeffs) if s.wingbeat >= TRANSIENT]) >= WINDOW

        wait_until(have, timeout, what=f"{WINDOW} wingbeat summaries past wingbeat {TRANSIENT} with {coeffs} "
                                       f"(have {len(self.wingbeat)} summaries in all)")
        return [s for s in self.summaries(coeffs) if s.wingbeat >= TRANSIENT][-WINDOW:]

    def settled(self, coeffs, after=None, skip=TRANSIENT, window=WINDOW, timeout=60.0):
        """The `window` summaries after `skip` ones with these coefficients (stamped after `after`)."""
        need = skip + window

        def have():
            if not self.proc.alive():
                raise AssertionError(f"node exited while waiting for wingbeats:\n{self.proc.log_tail()}")
            return len(self.summaries(coeffs, after)) >= need

        def what():
            last = self.wingbeat.msgs()[-1:]
            tail = (f"; last: wingbeat {last[0].wingbeat} stamp {stamp_s(last[0].header):.6f} "
                    f"{coeffs_of(last[0].coefficients)}") if last else ""
            return (f"{need} wingbeat summaries with {coeffs} after stamp {after} (have "
                    f"{len(self.summaries(coeffs, after))}, {len(self.wingbeat)} in all{tail})")

        try:
            wait_until(have, timeout, what="wingbeat summaries")
        except AssertionError:
            raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what()}") from None
        return self.summaries(coeffs, after)[skip:need]


def trace(summaries, every=5):
    return " ".join(f"{s.wingbeat}:{s.lift_to_weight:.4f}" for s in summaries[::every])


def assert_settled(window, L, PL, label):
    Ls = [s.lift_to_weight for s in window]
    PLs = [s.power_loading for s in window]
    print(f"[{label}] wingbeats {window[0].wingbeat}..{window[-1].wingbeat}: L {min(Ls):.5f}..{max(Ls):.5f} "
          f"(want {L}), PL {min(PLs):.5f}..{max(PLs):.5f} (want {PL}), pattern {window[-1].pattern}")
    bad = [(s.wingbeat, s.lift_to_weight) for s in window if not abs(s.lift_to_weight - L) <= L_TOL]
    assert not bad, f"{label}: lift_to_weight off {L} by more than {L_TOL}: {bad}"
    bad = [(s.wingbeat, s.power_loading) for s in window if not abs(s.power_loading - PL) <= PL_TOL]
    assert not bad, f"{label}: power_loading off {PL} by more than {PL_TOL}: {bad}"


@pytest.fixture
def client(ros, start_node):
    """Factory: client(*node_args) starts a node and returns a ready Client for it."""
    made = []

    def make(*args, topics=tuple(TOPICS), qos=None, duration=120):
        wait_no_flapwing(ros)
        if "--publish-rate" not in args:
            args = args + ("--publish-rate", PUBLISH_RATE)
        proc = start_node(*args, duration=duration)
        c = Client(ros, proc, topics, qos)
        made.append(c)
        c.wait_ready()
        return c

    yield make
    for c in made:
        c.close()


# ---- one shared R3 node for the read-only checks -----------------------------------------
# Class-scoped: it is stopped at the end of TestSharedR3Node, before any test that starts its
# own node (two nodes named /flapwing at once would mix their topics).


def wait_no_flapwing(ros, timeout=3.0, endpoints=False):
    """Before starting a node: no other /flapwing in the graph (a previous one gone). With
    `endpoints`, also no publisher of /flapwing/state left by any participant: one killed without
    a goodbye (an earlier test's node, board or bridge) stays until its lease expires."""
    t0 = time.monotonic()

    def present():
        if ("flapwing", "/") in ros.node.get_node_names_and_namespaces():
            return True
        return endpoints and bool(ros.node.get_publishers_info_by_topic("/flapwing/state"))

    while present():
        if time.monotonic() - t0 > timeout:
            print(f"[graph] WARNING: a /flapwing node or publisher is still in the graph {timeout:.0f} s after the last one stopped")
            return
        time.sleep(0.1)
    if time.monotonic() - t0 > 0.2:
        print(f"[graph] previous /flapwing left the graph after {time.monotonic() - t0:.1f} s")


@pytest.fixture(scope="class")
def r3(ros, tmp_path_factory):
    from conftest import NodeProcess, check_node_binary, node_command_prefix, require_netns

    require_netns()
    check_node_binary()
    cmd = node_command_prefix() + ["node", "--duration", "300", "--rate", "max", "--publish-rate", str(PUBLISH_RATE)]
    wait_no_flapwing(ros, timeout=40.0, endpoints=True)  # test_graph_names_and_types counts publishers
    proc = NodeProcess(cmd, tmp_path_factory.mktemp("r3") / "node.log")
    print(f"[node] started: {' '.join(cmd)}")
    c = Client(ros, proc)
    try:
        c.wait_ready()
        yield c
    finally:
        c.close()
        alive = proc.alive()
        rc = proc.stop()
        print(f"[node] shared R3 node stopped (was {'alive' if alive else 'dead'}, code {rc}); log {proc.log_path}")
        if not alive:
            print(proc.log_tail())


def finite(*xs):
    return all(math.isfinite(x) for x in xs)


def vec(v):
    return (v.x, v.y, v.z)


class TestSharedR3Node:
    """Read-only checks and rejected changes, on one R3 node at --rate max."""

    # ---- 1. every topic, with the right type and plausible values ----------------------------

    def test_graph_names_and_types(self, r3, ros):
        def graph():
            return dict(ros.node.get_topic_names_and_types())

        wait_until(lambda: all(t in graph() for t in TOPICS), 15.0,
                   what=f"all topics in the graph (missing {[t for t in TOPICS if t not in graph()]})")
        g = graph()
        for topic, (_, _, type_name) in TOPICS.items():
            assert type_name in g[topic], f"{topic}: types {g[topic]}, want {type_name}"
        assert "flapwing_msgs/msg/WingCommand" in g["/flapwing/command"]
        nodes = ros.node.get_node_names_and_namespaces()
        assert ("flapwing", "/") in nodes, nodes
        srv = dict(ros.node.get_service_names_and_types_by_node("flapwing", "/"))
        for s in SERVICES:
            assert srv.get(s) == ["std_srvs/srv/Trigger"], f"{s}: {srv.get(s)} (all: {sorted(srv)})"
        for s in ["get_parameters", "set_parameters", "list_parameters", "describe_parameters"]:
            assert f"/flapwing/{s}" in srv, f"/flapwing/{s} missing: {sorted(srv)}"
        def pubs():
            return [i.node_name for i in ros.node.get_publishers_info_by_topic("/flapwing/state")]

        # A writer of a participant killed earlier (no node name: its graph entry went first)
        # stays until its lease expires; the node's own must be the one left.
        if pubs() != ["flapwing"]:
            print(f"[graph] publishers of /flapwing/state: {pubs()}; waiting for stale ones to expire")
        wait_until(lambda: pubs() == ["flapwing"], 120.0,
                   what=f"one publisher of /flapwing/state, the node (have {pubs()})")

    def test_state(self, r3):
        msgs = r3.state.wait(len(r3.state) + 200, 60.0, r3.proc)[-200:]
        steps = [m.step for m in msgs]
        for m in msgs:
            assert finite(m.stroke, m.deviation, m.rotation, m.stroke_rate, m.deviation_rate, m.rotation_rate,
                          *vec(m.angular_velocity), m.stroke_cycle), m
            for a in (m.stroke, m.deviation, m.rotation):
                assert -math.pi <= a <= math.pi, f"angle {a} rad outside +-pi: {m}"
            assert 0.0 <= m.stroke_cycle < 1.0, m.stroke_cycle
            assert abs(m.stroke_rate) < 1e4 and abs(m.rotation_rate) < 1e5, m  # rad/s at 240 Hz
            assert m.header.frame_id, "WingState.header.frame_id empty"
        assert steps == sorted(steps), "WingState.step not increasing"
        assert steps[-1] > steps[0]
        wb = [m.wingbeat for m in msgs]
        assert wb == sorted(wb), "WingState.wingbeat not non-decreasing"
        print(f"[state] frame {msgs[0].header.frame_id!r}; steps {steps[0]}..{steps[-1]}, wingbeats {wb[0]}..{wb[-1]}, "
              f"|stroke| max {max(abs(m.stroke) for m in msgs):.3f} rad")

    def test_aero_consistent_with_lift(self, r3):
        msgs = r3["/flapwing/aero"].wait(len(r3["/flapwing/aero"]) + 300, 60.0, r3.proc)[-300:]
        for m in msgs:
            f, ft, fr = vec(m.force), vec(m.force_translational), vec(m.force_rotational)
            assert finite(*f, *ft, *fr, *vec(m.moment), m.angle_of_attack, m.force_coefficient), m
            for a, b, c in zip(f, ft, fr):
                assert math.isclose(a, b + c, rel_tol=1e-9, abs_tol=1e-12), f"force != translational + rotational: {m}"
            assert abs(m.force.z) < 1e-3, f"vertical force {m.force.z} N implausible for a 2 mg insect"
            assert -math.pi <= m.angle_of_attack <= math.pi, m.angle_of_attack
            cf = 2.0 * m.force.z / (MASS * GRAVITY)
            assert math.isclose(m.force_coefficient, cf, rel_tol=1e-6, abs_tol=1e-6), \
                f"force_coefficient {m.force_coefficient} != 2 F_Z/(m g) = {cf}"
            assert m.header.frame_id
        # The wingbeat lift is the time mean of C_F over the wingbeat. The samples are not uniform
        # in phase (the loop steps in batches), so average per stroke-cycle bin (the phase comes
        # from the WingState of the same stamp), then over the bins.
        states = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in r3.state.msgs()}
        bins = [[] for _ in range(20)]
        for m in r3["/flapwing/aero"].msgs():
            st = states.get((m.header.stamp.sec, m.header.stamp.nanosec))
            if st is not None:
                bins[min(19, int(st.stroke_cycle * 20))].append(m.force_coefficient)
        filled = [b for b in bins if b]
        plain = statistics.fmean(m.force_coefficient for m in msgs)
        binned = statistics.fmean(statistics.fmean(b) for b in filled) if filled else math.nan
        print(f"[aero] C_F: plain mean {plain:.3f} over {len(msgs)} samples, phase-binned mean {binned:.3f} "
              f"({len(filled)}/20 bins, {sum(map(len, bins))} samples matched to a state); wingbeat L {R3_L}")
        assert len(filled) >= 16, f"too few stroke-cycle bins sampled: {[len(b) for b in bins]}"
        assert abs(binned - R3_L) < 0.15, f"phase-averaged C_F {binned} inconsistent with the wingbeat lift {R3_L}"

    def test_power(self, r3):
        msgs = r3["/flapwing/power"].wait(len(r3["/flapwing/power"]) + 200, 60.0, r3.proc)[-200:]
        for m in msgs:
            assert finite(m.input_torque, m.input_power, m.aerodynamic_power, m.spring_power, m.gravity_power), m
            assert abs(m.input_power) < 1.0, f"input power {m.input_power} W implausible"
            assert isinstance(m.power_loading, float)
        # input_power = input_torque * stroke_rate, where a state sample of the same instant exists
        states = {(s.header.stamp.sec, s.header.stamp.nanosec): s for s in r3.state.msgs()}
        pairs = [(p, states[(p.header.stamp.sec, p.header.stamp.nanosec)]) for p in r3["/flapwing/power"].msgs()
                 if (p.header.stamp.sec, p.header.stamp.nanosec) in states]
        for p, s in pairs:
            assert math.isclose(p.input_power, p.input_torque * s.stroke_rate, rel_tol=1e-6, abs_tol=1e-15), (p, s)
        print(f"[power] {len(msgs)} samples; {len(pairs)} matched to a state of the same stamp for P = M * dphi/dt; "
              f"mean input power {statistics.fmean(m.input_power for m in msgs):.3e} W")

    def test_wingbeat_r3(self, r3):
        window = r3.steady(R3)
        assert_settled(window, R3_L, R3_PL, "R3")
        deg = math.radians
        for s in window:
            assert s.pattern == WingbeatSummary.PATTERN_FIGURE_OF_EIGHT, s.pattern
            assert math.isclose(s.stroke_max, deg(85.43), abs_tol=1e-2) and math.isclose(s.stroke_min, -deg(85.43), abs_tol=1e-2)
            assert math.isclose(s.deviation_max, deg(9.32), abs_tol=1e-2) and math.isclose(s.deviation_min, -deg(5.16), abs_tol=1e-2)
            assert math.isclose(s.rotation_max, deg(71.37), abs_tol=1e-2) and math.isclose(s.rotation_min, -deg(71.37), abs_tol=1e-2)
            # three-harmonic fits as `flapwing simulate --json` reports them for R3 (the deviation
            # responds at twice the drive frequency in a figure-of-eight)
            for name, f, freq, a0, a1 in [("stroke", s.stroke, 2 * math.pi, 0.0, 79.23),
                                          ("deviation", s.deviation, 4 * math.pi, 3.93, 4.86),
                                          ("rotation", s.rotation, 2 * math.pi, 0.0, 78.74)]:
                assert finite(f.a0, *f.amplitude, *f.phase)
                assert math.isclose(f.frequency, freq, rel_tol=1e-6), (name, f.frequency)
                assert math.isclose(f.a0, deg(a0), abs_tol=1e-2), (name, f.a0)
                assert math.isclose(f.amplitude[0], deg(a1), abs_tol=1e-2), (name, list(f.amplitude))
            assert s.header.frame_id
        stamps = [stamp_s(s.header) for s in r3.wingbeat.msgs()]
        assert stamps == sorted(stamps), "wingbeat summaries out of order"
        all_wb = [s.wingbeat for s in r3.wingbeat.msgs()]
        gaps = sum(1 for x, y in zip(all_wb, all_wb[1:]) if y != x + 1)
        print(f"[R3] {len(all_wb)} summaries received, {gaps} gaps (at --rate max the node drops summaries "
              f"a reader cannot take: see its diagnostics wingbeats_dropped)")

    def test_tf(self, r3):
        msgs = r3["/tf"].wait(len(r3["/tf"]) + 5, 20.0, r3.proc)
        frames = set()
        for m in msgs[-5:]:
            assert m.transforms, "empty TFMessage"
            for t in m.transforms:
                q = t.transform.rotation
                tr = t.transform.translation
                assert finite(q.x, q.y, q.z, q.w, tr.x, tr.y, tr.z)
                assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0, abs_tol=1e-6), "non-unit quaternion"
                assert t.header.frame_id and t.child_frame_id and t.header.frame_id != t.child_frame_id
                frames.add((t.header.frame_id, t.child_frame_id))
        print(f"[tf] {len(msgs)} TFMessages, transforms {sorted(frames)}")

    def test_marker(self, r3):
        m = r3["/flapwing/marker"].wait(1, 15.0, r3.proc)[-1]
        assert 0 <= m.type <= 11 and m.action in (0, 2, 3), (m.type, m.action)
        assert m.header.frame_id
        p = m.pose
        assert finite(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                      p.orientation.w, m.scale.x, m.scale.y, m.scale.z)
        assert 0.0 <= m.color.a <= 1.0 and max(m.scale.x, m.scale.y, m.scale.z) > 0.0
        for pt in m.points:
            assert finite(pt.x, pt.y, pt.z) and max(abs(pt.x), abs(pt.y), abs(pt.z)) < 0.1  # m; a 3 mm wing
        print(f"[marker] ns {m.ns!r} id {m.id} type {m.type} frame {m.header.frame_id!r}, {len(m.points)} points")

    def test_diagnostics(self, r3):
        msgs = r3["/diagnostics"].wait(1, 15.0, r3.proc)
        arr = msgs[-1]
        assert arr.status, "empty DiagnosticArray"
        for s in arr.status:
            level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
            assert level in (0, 1, 2, 3), level
            assert s.name
            print(f"[diagnostics] {s.name!r} level {level} {s.message!r} "
                  + ", ".join(f"{kv.key}={kv.value}" for kv in s.values[:12]))

    def test_command_status_after_noop_command(self, r3):
        st, dt = r3.command(**R3)
        print(f"[status] no-op R3 command answered in {dt * 1e3:.2f} ms: accepted={st.accepted} reason={st.reason!r}")
        assert st.accepted, st
        assert st.field == ""
        assert same_coeffs(coeffs_of(st.coefficients), R3), st.coefficients
        assert st.applied_at_step > 0
        assert finite(stamp_s(st.header))

    def test_parameters_list_and_get(self, r3):
        resp = ask(r3.params.list_parameters, what="list_parameters")
        names = set(resp.result.names)
        assert set(PARAMS) <= names, f"missing parameters: {set(PARAMS) - names}"
        got = r3.get_params(PARAMS)
        print(f"[params] {sorted(names)}; {got}")
        for k, v in R3.items():
            assert math.isclose(got[k], v), (k, got[k])
        assert math.isclose(got["flap_frequency"], 240.0)

    # ---- 3. bad commands and parameters change nothing ---------------------------------------

    BAD_COMMANDS = [
        ("k_phi", dict(R3, k_phi=math.nan)),
        ("k_theta", dict(R3, k_theta=-1.0)),
        ("k_phi", dict(R3, k_phi=500.0)),
        ("k_psi", dict(R3, k_psi=math.inf)),
        ("k_psi", dict(R3, k_psi=-8.0)),
        ("m_max", dict(R3, m_max=-0.5)),
        ("m_max", dict(R3, m_max=41.0)),
        ("k_theta", dict(R3, k_theta=60000.0)),
        ("k_phi", dict(R3, k_phi=10.0)),
    ]

    def test_bad_commands_rejected_and_change_nothing(self, r3):
        last = None
        for field, c in self.BAD_COMMANDS:
            st, dt = r3.command(**c)
            print(f"[bad command] {field}={c[field]}: accepted={st.accepted} field={st.field!r} "
                  f"reason={st.reason!r} ({dt * 1e3:.2f} ms)")
            assert not st.accepted, f"{field}={c[field]} accepted: {st}"
            assert st.field == field, f"{field}={c[field]}: status names field {st.field!r} (reason {st.reason!r})"
            assert st.reason, "rejection without a reason"
            assert same_coeffs(coeffs_of(st.coefficients), R3), f"coefficients in force changed: {st.coefficients}"
            last = st
        after = stamp_s(last.header)
        later = r3.settled(None, after=after, skip=0, window=WINDOW, timeout=30.0)
        for s in later:
            assert same_coeffs(coeffs_of(s.coefficients), R3), f"wingbeat {s.wingbeat} has {s.coefficients}"
        assert_settled(later, R3_L, R3_PL, "R3 after rejected commands")
        got = r3.get_params(["k_phi", "k_theta", "k_psi", "m_max"])
        assert all(math.isclose(got[k], R3[k]) for k in got), got

    def test_bad_parameters_rejected(self, r3):
        n_status = len(r3.status)
        for name, value in [("k_psi", -1.0), ("k_phi", 500.0), ("m_max", math.nan), ("k_psi", "eight")]:
            (res,) = r3.set_params(**{name: value})
            print(f"[bad parameter] {name}={value!r}: successful={res.successful} reason={res.reason!r}")
            assert not res.successful, f"{name}={value!r} accepted"
            assert res.reason, f"{name}={value!r} rejected without a reason"
            if isinstance(value, float):
                assert name in res.reason, f"reason does not name {name}: {res.reason!r}"
        got = r3.get_params(["k_phi", "k_theta", "k_psi", "m_max"])
        assert all(math.isclose(got[k], R3[k]) for k in got), got
        time.sleep(0.2)
        print(f"[bad parameter] {len(r3.status) - n_status} CommandStatus message(s) for the rejected parameters")
        later = r3.settled(None, after=stamp_s(r3.wingbeat.msgs()[-1].header), skip=0, window=WINDOW, timeout=30.0)
        for s in later:
            assert same_coeffs(coeffs_of(s.coefficients), R3), s.coefficients


# ---- 2. a controller changes the wing ----------------------------------------------------


def test_command_to_b3_changes_the_motion(client):
    c = client("--rate", "max")
    assert_settled(c.settled(R3, skip=TRANSIENT), R3_L, R3_PL, "R3 before")
    st, dt = c.command(**B3)
    print(f"[B3] command answered in {dt * 1e3:.2f} ms at step {st.applied_at_step}: {st}")
    assert st.accepted and st.field == "", st
    assert same_coeffs(coeffs_of(st.coefficients), B3), st.coefficients
    after = stamp_s(st.header)
    window = c.settled(B3, skip=TRANSIENT, timeout=60.0)
    print(f"[B3] convergence (wingbeat:L): {trace(c.summaries(B3)[:TRANSIENT + WINDOW])}")
    assert all(stamp_s(s.header) >= after for s in window)
    assert_settled(window, B3_L, B3_PL, "B3 by command")


def test_parameters_follow_commands(client):
    """After a WingCommand is applied, the node's parameters report the coefficients in force."""
    c = client("--rate", "max")
    st, _ = c.command(**B3)
    assert st.accepted, st
    got = wait_until_params(c, B3, 5.0)
    print(f"[B3] parameters after the command: {got}")
    assert all(math.isclose(got[k], B3[k]) for k in got), \
        f"get_parameters still reports {got} after WingCommand {B3} was accepted (CommandStatus: {st.coefficients})"


def wait_until_params(c, want, timeout):
    deadline = time.monotonic() + timeout
    while True:
        got = c.get_params(list(want))
        if all(math.isclose(got[k], want[k]) for k in want) or time.monotonic() > deadline:
            return got
        time.sleep(0.2)


def test_parameter_k_psi_changes_the_motion(client):
    c = client("--rate", "max")
    assert_settled(c.settled(R3, skip=TRANSIENT), R3_L, R3_PL, "R3 before")
    n = len(c.status)
    t0 = time.perf_counter()
    (res,) = c.set_params(k_psi=16.0)
    t_set = time.perf_counter() - t0
    print(f"[k_psi=16] set_parameters answered in {t_set * 1e3:.2f} ms: successful={res.successful} {res.reason!r}")
    assert res.successful, res.reason
    c.status.wait(n + 1, 10.0, c.proc)
    (t_st, st), = c.status.timed(n)[:1]
    print(f"[k_psi=16] CommandStatus {(t_st - t0) * 1e3:.2f} ms after the request: {st}")
    want = dict(R3, k_psi=16.0)
    assert st.accepted and same_coeffs(coeffs_of(st.coefficients), want), st
    assert math.isclose(c.get_params(["k_psi"])["k_psi"], 16.0)
    window = c.settled(want, skip=TRANSIENT)
    print(f"[k_psi=16] convergence: {trace(c.summaries(want)[:TRANSIENT + WINDOW])}")
    assert_settled(window, R3_KPSI16_L, R3_KPSI16_PL, "R3 with k_psi 16 by parameter")


def test_wingbeat_stream_lossless_at_real_time(client):
    """At --rate 1.0 (240 wingbeats/s) the reliable wingbeat stream must have no gaps."""
    c = client("--rate", "1.0")
    n0 = len(c.wingbeat)
    t0 = time.monotonic()
    # 720 summaries are 3 s at 240 Hz; waited for by count (a loaded machine runs late, not lossy)
    c.wingbeat.wait(n0 + 720, 60.0, c.proc)
    secs = time.monotonic() - t0
    wb = [s.wingbeat for s in c.wingbeat.msgs(n0)]
    gaps = [(x, y) for x, y in zip(wb, wb[1:]) if y != x + 1]
    print(f"[real time] {len(wb)} wingbeat summaries in {secs:.1f} s ({len(wb) / secs:.0f}/s), gaps {gaps[:10]}")
    assert not gaps, f"reliable wingbeat stream has gaps at real time: {gaps[:10]}"
    states = c.state.msgs()
    print(f"[real time] {len(states)} state samples")


def test_params_file_b3(client):
    c = client("--rate", "max", "--params", Path(__file__).resolve().parents[2] / "params" / "b3.yaml")
    assert_settled(c.steady(B3), B3_L, B3_PL, "B3 from --params")


def test_pause_resume_reset(client):
    # real time (240 wingbeats/s): the reliable wingbeat stream is complete, so the transient
    # from rest after the reset is seen from wingbeat 0 (at --rate max summaries are dropped)
    c = client("--rate", "1.0")
    c.settled(R3, skip=TRANSIENT, window=1)
    r = c.trigger("/flapwing/pause")
    print(f"[pause] {r.success} {r.message!r}")
    assert r.success
    # The answer names the step the pause took effect at: no state may go past it, however
    # late a state published before the pause is delivered.
    m = re.search(r"at step (\d+)", r.message)
    assert m, r.message
    s0 = int(m.group(1))
    n0 = len(c.state)
    time.sleep(1.0)
    later = c.state.msgs(n0)
    print(f"[pause] {len(later)} state messages in 1 s while paused, steps {sorted({m.step for m in later})[:5]}")
    assert all(m.step <= s0 for m in later), "the wing moved while paused"
    r = c.trigger("/flapwing/resume")
    assert r.success, r.message
    c.state.wait(n0 + len(later) + 10, 10.0, c.proc)
    assert max(m.step for m in c.state.msgs()) > s0, "no progress after resume"
    n_wb = len(c.wingbeat)
    r = c.trigger("/flapwing/reset")
    print(f"[reset] {r.success} {r.message!r}")
    assert r.success
    prev = c.wingbeat.msgs()[n_wb - 1].wingbeat

    def since_reset():
        new = c.wingbeat.msgs(n_wb)
        restart = [i for i in range(len(new)) if new[i].wingbeat < (new[i - 1].wingbeat if i else prev)]
        return new[restart[0]:] if restart else []

    wait_until(lambda: len([s for s in since_reset() if s.wingbeat >= TRANSIENT]) >= WINDOW, 30.0,
               what=f"wingbeat count restarting after reset and {TRANSIENT + WINDOW} wingbeats after it "
                    f"(got {[s.wingbeat for s in c.wingbeat.msgs(n_wb)][:10]}...)")
    since = since_reset()
    print(f"[reset] after reset (wingbeat:L): {trace(since[:TRANSIENT], every=3)}")
    window = [s for s in since if s.wingbeat >= TRANSIENT][:WINDOW]
    assert_settled(window, R3_L, R3_PL, "R3 after reset")


# ---- 2b. one owner of the coefficients; no blocking wait in the executor -------------------


def last_accepted(statuses):
    acc = [s for s in statuses if s.accepted]
    return acc[-1] if acc else None


def wait_statuses(c, n0, sources, timeout=10.0):
    """The statuses after index n0 once one of each source in `sources` has come (bounded)."""
    def have():
        got = [s.source for s in c.status.msgs(n0)]
        return all(got.count(s) >= k for s, k in sources.items())

    c.status.wait(n0 + 1, timeout, c.proc)
    wait_until(have, timeout, what=f"statuses {sources} (have {[s.source for s in c.status.msgs(n0)]})")
    return c.status.msgs(n0)


def summary_after(c, stamp, start=0, timeout=10.0):
    """The second wingbeat summary stamped after `stamp` (the first may have been under way),
    looking from summary index `start` on."""
    def later():
        return [s for s in c.wingbeat.msgs(start) if stamp_s(s.header) > stamp][1:2]

    return wait_until(later, timeout, what=f"two wingbeat summaries after stamp {stamp}")[0]


def params_agree(c, want, timeout=2.0):
    """get_parameters, polled until it reports `want` (bounded): what it reports last."""
    deadline = time.monotonic() + timeout
    while True:
        got = c.get_params(list(want))
        if all(math.isclose(got[k], want[k], rel_tol=1e-12) for k in want) or time.monotonic() > deadline:
            return got
        time.sleep(0.05)


def test_command_and_parameter_back_to_back_both_in_force(client):
    """A WingCommand and a parameter change sent back to back (random spacing down to zero)
    always end with both in force: the change is applied to what is in force at its step, and
    get_parameters agrees with the coefficients of the next WingbeatSummary (issue 18, defect 1)."""
    c = client("--rate", "1.0")
    c.settled(R3, skip=2, window=1)
    rng = random.Random(18)
    n = 40
    bad = []
    for i in range(n):
        cmd = dict(R3, k_phi=30.0 + 0.5 * (i % 17), m_max=20.0 + 0.1 * (i % 7))
        gap = 0.0 if i % 4 == 0 else rng.uniform(0.0, 0.004)
        n0, n_wb = len(c.status), len(c.wingbeat)
        if i % 2 == 0:
            # a parameter the command does not touch: both must be in force, whatever the order
            rho = 1.20 + 0.001 * i
            c.send(**cmd)
            if gap:
                time.sleep(gap)
            fut = c.params.set_parameters([Parameter("air_density", value=rho)])
            (res,) = wait_future(fut, 10.0, what="set_parameters air_density").results
            assert res.successful, res.reason
            sts = wait_statuses(c, n0, {"command": 1, "parameter": 1})
            want = cmd
            last = last_accepted(sts)
            extra = {"air_density": rho}
        else:
            # a coefficient the command sets too: the later of the two wins, and everything agrees
            c.send(**cmd)
            if gap:
                time.sleep(gap)
            fut = c.params.set_parameters([Parameter("k_psi", value=16.0)])
            (res,) = wait_future(fut, 10.0, what="set_parameters k_psi").results
            assert res.successful, res.reason
            sts = wait_statuses(c, n0, {"command": 1, "parameter": 1})
            last = last_accepted(sts)
            want = coeffs_of(last.coefficients)
            assert same_coeffs(want, cmd) or same_coeffs(want, dict(cmd, k_psi=16.0)), (want, cmd)
            extra = {}
        for s in sts:
            assert s.accepted, s
        wb = summary_after(c, stamp_s(last.header), start=n_wb)
        got = params_agree(c, dict(want, **extra))
        engine = coeffs_of(wb.coefficients)
        ok = same_coeffs(engine, want) and same_coeffs(got, engine) and all(
            math.isclose(got[k], v) for k, v in extra.items())
        if not ok:
            bad.append(dict(round=i, gap_ms=round(gap * 1e3, 3), order=[s.source for s in sts], want=want,
                            engine=engine, parameters=got))
    print(f"[one owner] {n} command + parameter pairs back to back; {len(bad)} ended inconsistent")
    for b in bad[:5]:
        print(f"[one owner]   {b}")
    assert not bad, f"{len(bad)} of {n} command + parameter pairs did not end with both in force: {bad[:3]}"


def test_reset_in_flight_does_not_hold_up_commands(client):
    """A ~/reset request in flight does not hold up a WingCommand sent just after it: the
    command's status comes back first (the reset's answer waits for the client's reply reader
    to be matched; that wait must not stall the other endpoints; issue 18, defect 2)."""
    c = client("--rate", "max", topics=("/flapwing/state", "/flapwing/command_status"))
    cli = c.node.create_client(Trigger, "/flapwing/reset")
    try:
        assert cli.wait_for_service(timeout_sec=15.0), "service /flapwing/reset not available"
        first = wait_future(cli.call_async(Trigger.Request()), 10.0, what="first reset")  # matched now
        assert first.success, first.message
        n = 20
        before, lat = 0, []
        for i in range(n):
            n0 = len(c.status)
            fut = cli.call_async(Trigger.Request())
            t_done = []
            fut.add_done_callback(lambda _f: t_done.append(time.perf_counter()))
            time.sleep(0.001)  # the request on its way first
            t_cmd = time.perf_counter()
            c.send(**dict(R3, k_phi=33.92 + 0.01 * (i % 2)))

            def command_status():
                return [(t, s) for t, s in c.status.timed(n0) if s.source == "command"]

            (t_st, st), = wait_until(command_status, 10.0, what="the command's status")[:1]
            resp = wait_future(fut, 10.0, what="reset response")
            wait_until(lambda: t_done, 5.0, what="the reset response's callback")
            assert resp.success and st.accepted, (resp, st)
            lat.append(t_st - t_cmd)
            before += t_st < t_done[0]
            time.sleep(0.02)
    finally:
        c.node.destroy_client(cli)
    ms = sorted(x * 1e3 for x in lat)
    print(f"[reset in flight] command -> status with a reset in flight: median {statistics.median(ms):.2f} ms, "
          f"max {ms[-1]:.2f} ms; status before the reset's answer in {before}/{n}")
    assert before >= n * 3 // 5, f"a command's status waited for a reset's answer in {n - before} of {n} rounds"


# ---- 4. clients that misbehave -----------------------------------------------------------


def spawn_client(*args):
    return subprocess.Popen([sys.executable, str(CLIENT), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=os.environ.copy(), start_new_session=True)


def observed_by(obs):
    """The OBSERVED line of an `observe` client (its state samples per second) and those
    counts; the client is killed if it is still running."""
    try:
        line = read_line(obs, "OBSERVED", 30.0)
    finally:
        if obs.poll() is None:
            os.killpg(obs.pid, signal.SIGKILL)
        obs.wait(timeout=5)
    return line, [int(x) for x in line.split("[", 1)[1].rstrip("]").split(",") if x.strip()]


def read_line(p, prefix, timeout):
    """Next stdout line of p that starts with prefix (bounded)."""
    out = []
    got = []

    def reader():
        for line in p.stdout:
            out.append(line.rstrip())
            if line.startswith(prefix):
                got.append(line.strip())
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(timeout)
    assert got, f"client printed no {prefix} within {timeout} s; output: {out[-10:]}"
    return got[0]


def rate(sub, secs):
    n0 = len(sub)
    time.sleep(secs)
    return (len(sub) - n0) / secs


def per_second(a, b, until, limit=30.0):
    """[(new messages in a, new in b)] for each second, until `until(timeline)` or `limit` s."""
    timeline = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit:
        na, nb = len(a), len(b)
        time.sleep(1.0)
        timeline.append((len(a) - na, len(b) - nb))
        if until(timeline):
            break
    return timeline


def test_survives_a_command_flood(client):
    c = client("--rate", "max")
    n_status = len(c.status)
    p = spawn_client("flood", 10000, 2.0)
    try:
        read_line(p, "START", 30.0)
        sent_line = read_line(p, "SENT", 30.0)
        _, sent, secs, *rest = sent_line.split()
        refused = int(rest[0]) if rest else 0
        p.wait(timeout=15)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=5)
    sent = int(sent)
    time.sleep(3.0)
    got = len(c.status) - n_status
    statuses = c.status.msgs(n_status)
    acc = sum(1 for s in statuses if s.accepted)
    print(f"[flood] sent {sent} commands in {float(secs):.2f} s ({sent / float(secs):.0f}/s; {refused} refused by "
          f"the client's own DDS queue); "
          f"{got} statuses came back ({100.0 * got / max(sent, 1):.1f}%; {acc} accepted, {got - acc} rejected), "
          f"3 s after the flood")
    assert c.proc.alive(), f"node died under the flood:\n{c.proc.log_tail()}"
    # an independent, fresh participant tells a node-side stall from this process's own backlog
    obs = spawn_client("observe", 8)
    timeline = per_second(c.state, c.status, until=lambda t: len(t) >= 2 and all(x > 0 for x, _ in t[-2:]))
    stalled = next((i for i, (x, _) in enumerate(timeline) if x > 0), len(timeline))
    got = len(c.status) - n_status
    print(f"[flood] per second from 3 s after the flood (state, statuses): {timeline}; state stalled ~{stalled} s; "
          f"{got} statuses in all")
    observed, _ = observed_by(obs)
    print(f"[flood] fresh observer process, state per second over 8 s from 3 s after the flood: {observed}")
    assert stalled <= 1, f"no state for ~{stalled} s after a command flood (fresh observer: {observed})"
    # The answer to one more command, read by a fresh reader. The flooded reader fell far more
    # than the status history (KEEP_LAST 100) behind and missed the statuses replaced meanwhile,
    # as its QoS says; before the vendored rustdds fix it sometimes stayed stuck altogether
    # (the writer refused writes instead). How it fares is printed, not judged: the node's
    # duty is to answer, and a fresh reader shows that it does.
    fresh = Sub(c.node, "/flapwing/command_status")
    try:
        wait_until(lambda: fresh.sub.get_publisher_count() >= 1, 10.0, what="a fresh status reader to match")
        # The transient-local history (the flood's last statuses) arrives too, and under load it
        # can arrive after the command is sent: the answer is the first status stamped after it.
        time.sleep(0.5)
        n_old = len(c.status)
        sent_at = time.time()
        t0 = time.perf_counter()
        c.send(**R3)

        def answer():
            if not c.proc.alive():
                raise AssertionError(f"node exited after the flood:\n{c.proc.log_tail()}")
            return next(((t, m) for t, m in fresh.timed() if stamp_s(m.header) >= sent_at - 0.002), None)

        t_answer, st = wait_until(answer, 15.0, what="the status answering the R3 command after the flood")
        dt = t_answer - t0
    finally:
        fresh.close()
    print(f"[flood] R3 command answered in {dt * 1e3:.2f} ms after the flood (fresh reader): accepted={st.accepted}; "
          f"the flooded reader got {len(c.status) - n_old} more status(es) meanwhile")
    assert st.accepted and same_coeffs(coeffs_of(st.coefficients), R3), st
    window = c.settled(R3, after=stamp_s(st.header), skip=TRANSIENT, timeout=60.0)
    assert_settled(window, R3_L, R3_PL, "R3 after the flood")


def test_slow_reliable_reader_does_not_stall_the_node(client):
    """At --rate max, one slow reliable wingbeat reader must not stop the other topics."""
    c = client("--rate", "max", topics=("/flapwing/state", "/flapwing/command_status"))
    slow = spawn_client("lag", 12)
    try:
        read_line(slow, "LAGGING", 30.0)
        time.sleep(2.0)
        obs = spawn_client("observe", 6)
        observed, counts = observed_by(obs)
        st, dt = c.command(timeout=10.0, **R3)
    finally:
        if slow.poll() is None:
            os.killpg(slow.pid, signal.SIGKILL)
        slow.wait(timeout=5)
    print(f"[slow reader] fresh observer's state per second while a slow reliable wingbeat reader is "
          f"subscribed: {counts}; a command took {dt * 1e3:.1f} ms")
    # The seconds before the observer's first sample are its own discovery (slow on a loaded
    # machine), not a stall; from then on the state must keep coming.
    flowing = counts[next((i for i, x in enumerate(counts) if x > 0), len(counts)):]
    assert flowing and min(flowing) > 0, f"state stopped while a slow reliable reader was subscribed: {counts}"


# ---- 5. command-to-effect latency (printed, not asserted) --------------------------------


@pytest.mark.parametrize("rate_arg", ["max", "1.0"])
def test_command_latency(client, rate_arg):
    # Only what the measurement needs; the wingbeat stream best effort, so that this process,
    # which cannot take ~5000 reliable summaries/s, does not stall the node (see
    # test_slow_reliable_reader_does_not_stall_the_node) and the latency is the node's own.
    # 200 commands each waiting for its effect (free-running on a loaded host: ~0.6 s, the
    # wingbeat queue's depth) outlast the default 120 s; the node is stopped at teardown.
    c = client("--rate", rate_arg, topics=("/flapwing/state", "/flapwing/command_status", "/flapwing/wingbeat"),
               qos={"/flapwing/wingbeat": BE}, duration=900)
    n = 200
    status_lat, effect_lat, lost = [], [], 0
    for i in range(n):
        k_psi = 8.0 + 0.25 * ((i + 1) % 2)
        want = dict(R3, k_psi=k_psi)
        n_wb = len(c.wingbeat)
        # A liveness bound, not a latency one: on a loaded host an answer can take seconds, and
        # it still counts (and is measured); only an answer that never comes is lost.
        try:
            st, dt = c.command(timeout=60.0, **want)
        except AssertionError:
            lost += 1
            continue
        t_cmd = c.last_sent
        assert st.accepted, st
        status_lat.append(dt)
        # effect: the first wingbeat summary computed with the new coefficients
        try:
            wait_until(lambda: any(same_coeffs(coeffs_of(s.coefficients), want) for s in c.wingbeat.msgs(n_wb)),
                       5.0, what="a wingbeat with the new coefficients")
            t_eff = next(t for t, s in c.wingbeat.timed(n_wb) if same_coeffs(coeffs_of(s.coefficients), want))
            effect_lat.append(t_eff - t_cmd)
        except AssertionError:
            pass
        time.sleep(0.005)

    def fmt(xs):
        if not xs:
            return "none"
        ms = [x * 1e3 for x in xs]
        return (f"median {statistics.median(ms):.3f} ms, p90 {percentile(ms, 90):.3f}, p99 {percentile(ms, 99):.3f}, "
                f"max {max(ms):.3f} (n={len(ms)})")

    print(f"[latency --rate {rate_arg}] command -> CommandStatus: {fmt(status_lat)}; lost {lost}/{n}")
    print(f"[latency --rate {rate_arg}] command -> first WingbeatSummary with the new coefficients: {fmt(effect_lat)}")
    assert lost == 0, f"{lost} of {n} commands got no CommandStatus within 60 s"


# ---- last: it leaves dead participants behind (their leases run ~20 s) ------------------


def exit_summary(proc):
    """From the node's exit summary ("... published state N aero N ... (errors E; ...); dropped
    samples S wingbeats W statuses T ..."): messages published, writes refused, and what the
    loop could not hand to the publisher."""
    text = proc.log_path.read_text(errors="replace")
    p = re.search(r"; published ([^(]*)\(errors (\d+);", text)
    d = re.search(r"dropped samples (\d+) wingbeats (\d+) statuses (\d+)", text)
    assert p and d, f"no exit summary in the node's log:\n{proc.log_tail()}"
    published = sum(int(x) for x in re.findall(r" (\d+)", " " + p.group(1)))
    dropped = {"samples": int(d.group(1)), "wingbeats": int(d.group(2)), "statuses": int(d.group(3))}
    return published, int(p.group(2)), dropped


@pytest.mark.parametrize("rate_arg", ["1.0", "max"])
def test_survives_a_vanishing_client(client, rate_arg):
    c = client("--rate", rate_arg)
    before = rate(c.state, 1.0)
    for k in range(2):
        p = spawn_client("vanish")
        try:
            line = read_line(p, "READY", 30.0)
            print(f"[vanish {k}] client {line}")
        finally:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=5)
    assert c.proc.alive(), c.proc.log_tail()
    # per-second rates after the SIGKILLs, until the wingbeat stream is back (bounded: 30 s);
    # an independent, fresh participant tells a node-side stall from this process's backlog
    obs = spawn_client("observe", 8)
    timeline = per_second(c.state, c.wingbeat, until=lambda t: len(t) >= 3 and all(w > 0 for _, w in t[-2:]))
    print(f"[vanish] state {before:.0f}/s before; per second after the SIGKILLs (state, wingbeats): {timeline}")
    stalled = next((i for i, (_, w) in enumerate(timeline) if w > 0), len(timeline))
    print(f"[vanish] wingbeat stream stalled for ~{stalled} s after the clients vanished")
    observed, counts = observed_by(obs)
    print(f"[vanish] fresh observer process, state per second over 8 s after the SIGKILLs: {observed}")
    # The fresh observer (its own process) tells whether the node kept publishing; this process's
    # executor can stall for a second under the --rate max wingbeat stream (seen once: 0 states
    # here in one second while the observer counted 197-199/s throughout).
    assert counts and all(x > 0 for x in counts), f"state stopped after a client vanished (fresh observer: {observed})"
    assert sum(st for st, _ in timeline[:3]) > 0, "no state at all in this process after the clients vanished"
    # The reliable streams do not wait for the dead readers' leases (Fast DDS: 20 s): with the
    # vendored rustdds fix (vendor/README.md) a KEEP_LAST writer replaces its oldest sent sample
    # instead of refusing writes while a dead reader has not acknowledged it. Unpatched, the
    # wingbeat stream stopped here for ~20 s and the node counted thousands of failed writes.
    assert stalled <= 10, f"wingbeat summaries stopped for ~{stalled} s after a client was SIGKILLed"
    st, dt = c.command(**R3)
    print(f"[vanish] command answered in {dt * 1e3:.2f} ms after the clients vanished")
    assert st.accepted
    t0 = time.monotonic()
    rc = c.proc.stop(timeout=10.0)
    print(f"[vanish] node exit code {rc} {time.monotonic() - t0:.2f} s after SIGINT")
    assert rc == 0, f"node did not shut down cleanly on SIGINT after a client vanished (code {rc}):\n{c.proc.log_tail()}"
    published, errors, dropped = exit_summary(c.proc)
    print(f"[vanish] node published {published} messages, {errors} writes refused; the loop dropped {dropped}")
    # Before the fix the reliable writers refused every write until the dead readers' leases ran
    # out: at --rate max most wingbeat summaries of those 20 s. Free-running, a write may still be
    # refused when the DDS send queue itself is full on a loaded machine (not seen so far), so
    # there the bound is 1 % of what was published; at real time there is no such excuse.
    limit = 0 if rate_arg == "1.0" else published // 100
    assert errors <= limit, f"{errors} writes refused after a client vanished (limit {limit}):\n{c.proc.log_tail()}"
    # Free-running, the loop waits for the publisher rather than drop (backpressure).
    assert dropped == {"samples": 0, "wingbeats": 0, "statuses": 0}, c.proc.log_tail()


def test_node_stopped_and_continued_still_answers(client):
    """A node stopped and continued (Ctrl-Z and `fg`, a debugger, a suspended machine) keeps
    its DDS participant: on Linux every thread blocked in epoll_wait gets EINTR at SIGCONT, on
    which RustDDS 0.15.1's event loop and discovery thread returned for good (vendor/README.md,
    `poll-interrupted`): the node went on stepping, deaf and mute."""
    c = client("--rate", "1.0")
    st, _ = c.command(**R3)
    assert st.accepted, st
    pid = c.proc.proc.pid
    def dds_threads():
        return [n for n in thread_names(pid) if n.startswith("RustDDS")]

    before = dds_threads()
    print(f"[stop] RustDDS threads before: {before}")
    assert before, "no RustDDS thread found by name"  # the check below must mean something
    for _ in range(3):
        os.kill(pid, signal.SIGSTOP)
        time.sleep(0.5)
        os.kill(pid, signal.SIGCONT)
        time.sleep(0.2)
    after = dds_threads()
    print(f"[stop] threads after 3 stops: {after}")
    assert c.proc.alive(), c.proc.log_tail()
    assert after == before, f"threads lost to SIGSTOP/SIGCONT: {sorted(set(before) - set(after))}"
    st, dt = c.command(**B3)
    print(f"[stop] command after the stops answered in {dt * 1e3:.1f} ms")
    assert st.accepted and same_coeffs(coeffs_of(st.coefficients), B3), st
    got = wait_until_params(c, B3, 10.0)
    assert all(math.isclose(got[k], B3[k]) for k in got), got
    # Discovery still works: a participant started after the stops reads the state.
    obs = spawn_client("observe", 3)
    observed, counts = observed_by(obs)
    print(f"[stop] fresh participant after the stops, state per second: {counts}")
    assert counts and all(x > 0 for x in counts), observed
