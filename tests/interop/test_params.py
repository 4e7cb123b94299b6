"""The node's parameters as rclpy sees them (issue #17): every double parameter bounded by the
range its descriptor carries, integers taken for doubles, readable reasons, a gigahertz refused
with the node's rates unchanged, a valid case the loop cannot integrate in real time refused,
and the wingbeat summaries per second under their ceiling.

Run inside the private network namespace: `scripts/test-interop.sh -k test_params -s`.
Waits are bounded; nothing is asserted on how fast the machine is, only upper bounds that a
slow machine cannot break.
"""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

import pytest

from conftest import NodeProcess, ask, check_node_binary, node_command_prefix, qos, require_netns, stamp_s, wait_future, wait_until

from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter, parameter_value_to_python

from diagnostic_msgs.msg import DiagnosticArray
from flapwing_msgs.msg import CommandStatus, WingbeatSummary

pytestmark = pytest.mark.dds

RELIABLE = qos(True, 1000)
LATCHED = qos(True, 1000, latched=True)
WINGBEAT_CEILING = 2000  # summaries in any second (src/realtime/ceiling.rs)
R3_STEP_RATE = 240.0 * 120  # steps per second at real time, 240 Hz, 120 steps per wingbeat

# Ranges the descriptors must carry (src/model/limits.rs; the coefficients': Table 4.1).
SOME_RANGES = {
    "flap_frequency": (10.0, 1000.0),
    "wing_length": (1e-3, 0.15),
    "air_density": (0.3, 1.6),
    "k_phi": (20.0, 200.0),
    "k_theta": (30.0, 50000.0),
}
# Parameters whose bounds each hold alone (the others' ends break a pair: aspect ratio, centre of
# mass on the wing, a thin wing's inertia tensor; the Rust tests cover those).
ALONE = ["flap_frequency", "insect_mass", "gravity", "wing_density", "r1_hat", "air_density",
         "rotational_damping_coefficient", "rotation_axis_position", "switch_width",
         "k_phi", "k_theta", "k_psi", "m_max"]


class Listener:
    """Messages of one topic, kept with their receipt time."""

    def __init__(self, node, msg_type, topic, qos):
        self.items = []
        self.sub = node.create_subscription(msg_type, topic, lambda m: self.items.append((time.monotonic(), m)), qos)

    def since(self, t):
        return [m for (u, m) in list(self.items) if u >= t]


class Node:
    """One `flapwing node` with rclpy's parameter client and the topics these tests read."""

    def __init__(self, ros, proc):
        from rclpy.parameter_client import AsyncParameterClient

        self.ros, self.proc = ros, proc
        n = ros.node
        self.params = AsyncParameterClient(n, "/flapwing")
        assert self.params.wait_for_services(timeout_sec=20.0), f"no parameter services:\n{proc.log_tail()}"
        self.wingbeat = Listener(n, WingbeatSummary, "/flapwing/wingbeat", LATCHED)
        self.status = Listener(n, CommandStatus, "/flapwing/command_status", LATCHED)
        self.diagnostics = Listener(n, DiagnosticArray, "/diagnostics", RELIABLE)
        wait_until(lambda: self.wingbeat.items, 30.0, what="a first wingbeat summary")

    def close(self):
        for l in (self.wingbeat, self.status, self.diagnostics):
            self.ros.node.destroy_subscription(l.sub)
        for attr in [a for a in vars(self.params) if a.endswith("_client")]:
            self.ros.node.destroy_client(getattr(self.params, attr))

    def names(self):
        return list(ask(self.params.list_parameters, "list_parameters").result.names)

    def get(self, names):
        resp = ask(lambda: self.params.get_parameters(names), f"get_parameters {names}")
        return {n: parameter_value_to_python(v) for n, v in zip(names, resp.values)}

    def types(self, names):
        resp = ask(lambda: self.params.get_parameter_types(names), "get_parameter_types")
        return dict(zip(names, resp.types))

    def describe(self, names):
        resp = ask(lambda: self.params.describe_parameters(names), "describe_parameters")
        return dict(zip(names, resp.descriptors))

    def set(self, name, value):
        (res,) = wait_future(self.params.set_parameters([Parameter(name, value=value)]), 10.0,
                             what=f"set_parameters {name}={value!r}").results
        return res

    def loop_values(self, after):
        """The real-time loop's key/values from the first /diagnostics after `after`."""

        def have():
            for arr in self.diagnostics.since(after):
                for s in arr.status:
                    if s.name.endswith("real-time loop"):
                        return {kv.key: kv.value for kv in s.values}
            return None

        return wait_until(have, 10.0, what="/diagnostics from the real-time loop")


def start(ros, tmp, *args):
    require_netns()
    check_node_binary()
    cmd = node_command_prefix() + ["node", "--duration", "300", "--publish-rate", "50", *map(str, args)]
    wait_until(lambda: ("flapwing", "/") not in ros.node.get_node_names_and_namespaces(), 10.0,
               what="the previous /flapwing to leave the graph")
    proc = NodeProcess(cmd, tmp / "node.log")
    print(f"[node] started: {' '.join(cmd)}")
    return proc


@pytest.fixture(scope="class")
def real_time(ros, tmp_path_factory):
    proc = start(ros, tmp_path_factory.mktemp("params"), "--rate", "1.0")
    node = Node(ros, proc)
    try:
        yield node
    finally:
        node.close()
        print(f"[node] stopped, code {proc.stop()}")


def doubles(node):
    names = node.names()
    return [n for n, t in node.types(names).items() if t == ParameterType.PARAMETER_DOUBLE]


NUMBER = re.compile(r"\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def significant_digits(number):
    """'0.0500001' -> 6, '1e308' -> 1, '120000' -> 2, '6.77e-15' -> 3."""
    mantissa = re.split("e", number)[0]
    digits = mantissa.replace(".", "").lstrip("0")
    return len(digits if "." in mantissa else digits.rstrip("0")) or 1


assert [significant_digits(n) for n in ("0.0500001", "1e308", "120000", "6.77e-15", "0")] == [6, 1, 2, 3, 1]


def just_past(lo, hi):
    return lo - max(abs(lo), 1e-12) * 1e-6, hi + abs(hi) * 1e-6


class TestRealTimeNode:
    """One node at --rate 1.0; every change made here is undone."""

    def test_descriptors_carry_the_ranges(self, real_time):
        names = real_time.names()
        desc = real_time.describe(names)
        values = real_time.get(names)
        ds = doubles(real_time)
        assert len(ds) >= 22, ds
        for name in ds:
            d = desc[name]
            assert d.type == ParameterType.PARAMETER_DOUBLE, (name, d.type)
            assert d.description and "\n" not in d.description, (name, d.description)
            assert len(d.floating_point_range) == 1, (name, d.floating_point_range)
            r = d.floating_point_range[0]
            assert r.from_value < r.to_value and r.step == 0.0, (name, r)
            assert r.from_value <= values[name] <= r.to_value, (name, values[name], r)
            assert d.additional_constraints.startswith("valid ["), (name, d.additional_constraints)
            print(f"[describe] {name}: {d.description!r} [{r.from_value:g}, {r.to_value:g}]")
        for name, (lo, hi) in SOME_RANGES.items():
            r = desc[name].floating_point_range[0]
            assert (r.from_value, r.to_value) == (lo, hi), (name, r)
        assert "Hz" in desc["flap_frequency"].description
        assert desc["chord_model"].additional_constraints == "one of: inertia-implied (default), printed-r1"

    def test_bad_values_are_refused_by_name_and_change_nothing(self, real_time):
        ds = doubles(real_time)
        before = real_time.get(ds)
        desc = real_time.describe(ds)
        n_status = len(real_time.status.items)
        for name in ds:
            r = desc[name].floating_point_range[0]
            below, above = just_past(r.from_value, r.to_value)
            for value in [below, above, math.nan, math.inf, -math.inf, "1.0", True]:
                res = real_time.set(name, value)
                assert not res.successful, f"{name}={value!r} accepted"
                assert name in res.reason, f"{name}={value!r}: {res.reason!r}"
                if isinstance(value, float):
                    # Readable: no number in the reason has more than six significant digits.
                    assert max(map(significant_digits, NUMBER.findall(res.reason)), default=0) <= 6, res.reason
        print(f"[refused] {len(ds)} parameters x 7 bad values; e.g. {real_time.set('k_theta', 1e308).reason!r}")
        assert real_time.get(ds) == before
        # Each refused value is also reported on ~/command_status, naming the field (a string or a
        # boolean is refused as a change of type before the node's validation sees it).
        wait_until(lambda: len(real_time.status.items) >= n_status + 5 * len(ds), 10.0,
                   what="a CommandStatus for each refused number")
        fields = {m.field for m in real_time.status.since(0)[n_status:] if not m.accepted}
        assert set(ds) <= fields, set(ds) - fields

    def test_integers_are_taken_as_doubles(self, real_time):
        for name, i in [("k_psi", 9), ("flap_frequency", 200), ("gravity", 0)]:
            old = real_time.get([name])[name]
            res = real_time.set(name, i)
            assert res.successful, (name, res.reason)
            got = real_time.get([name])[name]
            assert isinstance(got, float) and got == float(i), (name, got)
            assert real_time.types([name])[name] == ParameterType.PARAMETER_DOUBLE
            assert real_time.set(name, old).successful
            print(f"[integer] {name} = {i} taken as {got!r} (type double); back to {old}")
        assert real_time.set("k_psi", 8).successful
        assert real_time.get(["k_psi"])["k_psi"] == 8.0

    def test_each_bound_is_accepted(self, real_time):
        desc = real_time.describe(ALONE)
        before = real_time.get(ALONE)
        for name in ALONE:
            r = desc[name].floating_point_range[0]
            for bound in (r.from_value, r.to_value):
                res = real_time.set(name, bound)
                assert res.successful, f"{name} at its bound {bound}: {res.reason!r}"
            assert real_time.set(name, before[name]).successful
        assert real_time.get(ALONE) == before

    def test_a_gigahertz_is_refused_and_the_rates_stay(self, real_time):
        t0 = time.monotonic()
        before = real_time.loop_values(t0)
        res = real_time.set("flap_frequency", 1e9)
        print(f"[1 GHz] successful={res.successful} reason={res.reason!r}")
        assert not res.successful
        assert res.reason.startswith("flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz ("), \
            res.reason
        assert real_time.get(["flap_frequency"])["flap_frequency"] == 240.0
        t1 = time.monotonic()
        time.sleep(2.5)
        after = real_time.loop_values(t1 + 1.2)
        wingbeats = [stamp_s(m.header) for m in real_time.wingbeat.since(t1)]
        print(f"[1 GHz] step rate {before['step_rate_hz']} -> {after['step_rate_hz']} Hz; "
              f"{len(wingbeats)} summaries in {time.monotonic() - t1:.1f} s")
        # No flood: the step rate is at most what real time at 240 Hz needs (with slack), and
        # the summaries come at about 240 per second, never thousands.
        assert float(after["step_rate_hz"]) <= 2 * R3_STEP_RATE, after
        assert len(wingbeats) <= 2 * 240 * (time.monotonic() - t1), len(wingbeats)


def test_a_case_the_loop_cannot_keep_up_with_is_refused(ros, tmp_path):
    """At 100 times real time a 10 Hz wing needs 120 000 steps/s; 1000 Hz would need 12 million."""
    params = tmp_path / "slow.yaml"
    params.write_text("flapwing:\n  ros__parameters:\n    flap_frequency: 10\n")
    proc = start(ros, tmp_path, "--rate", "100", "--params", params)
    node = Node(ros, proc)
    try:
        assert node.get(["flap_frequency"])["flap_frequency"] == 10.0
        res = node.set("flap_frequency", 1000)
        print(f"[budget] successful={res.successful} reason={res.reason!r}")
        assert not res.successful
        assert res.reason.startswith("flap_frequency: needs 1.2e7 steps/s in real time (rate 100 × 1000 Hz × 120 "
                                     "steps per wingbeat)"), res.reason
        assert "the real-time loop may use" in res.reason
        assert node.get(["flap_frequency"])["flap_frequency"] == 10.0
        # A change it can integrate still goes through.
        assert node.set("flap_frequency", 20).successful
        values = node.loop_values(time.monotonic())
        assert float(values["step_capacity_hz"]) > 0, values
    finally:
        node.close()
        proc.stop()


def test_the_node_refuses_to_start_on_what_it_cannot_run(ros, tmp_path):
    """Before any DDS participant: the exit code 2 and the reason, for a gigahertz in the file,
    a step count out of range, and a real-time factor beyond the loop's capacity."""
    giga = tmp_path / "giga.yaml"
    giga.write_text("flapwing:\n  ros__parameters:\n    flap_frequency: 1.0e9\n")
    for args, needle in [
        (("--params", giga), "flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz"),
        (("--steps-per-beat", "8"), "steps_per_beat = 8 is outside its valid range [16, 20000]"),
        (("--rate", "1e6"), "the real-time loop cannot keep up: needs 2.88e10 steps/s"),
    ]:
        proc = start(ros, tmp_path, *args)
        wait_until(lambda: not proc.alive(), 20.0, what=f"the node started with {args} to exit")
        rc, log = proc.stop(), proc.log_path.read_text(errors="replace")
        print(f"[refused start] {args}: exit {rc}: {log.strip()[:300]}")
        assert rc == 2, (args, rc, log)
        assert needle in log, (args, log)


def test_free_running_summaries_keep_under_the_ceiling(ros, tmp_path):
    proc = start(ros, tmp_path, "--rate", "max")
    node = Node(ros, proc)
    try:
        t0 = time.monotonic()
        time.sleep(3.0)
        stamps = sorted(stamp_s(m.header) for m in node.wingbeat.since(t0))
        values = node.loop_values(t0 + 1.5)
        print(f"[ceiling] {len(stamps)} summaries received in 3 s; diagnostics: wingbeats "
              f"{values['wingbeats']}, thinned {values['wingbeats_thinned']}, ceiling {values['wingbeat_ceiling_hz']}")
        assert int(values["wingbeat_ceiling_hz"]) == WINGBEAT_CEILING
        j = 0
        for i, t in enumerate(stamps):
            while stamps[j] <= t - 1.0:
                j += 1
            assert i - j + 1 <= WINGBEAT_CEILING, f"{i - j + 1} summaries in the second up to {t}"
    finally:
        node.close()
        proc.stop()
