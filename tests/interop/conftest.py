"""Fixtures of the rclpy interop tests: the network-namespace guard, one rclpy context with a
background executor per session, and the `flapwing node` binary as a subprocess per test.

Tests that start DDS carry the `dds` marker (tests/interop/test_node.py sets it for the whole
module). They only run inside a private network namespace whose only interface is `lo`:

    scripts/test-interop.sh                 # the whole tests/interop, inside scripts/netns-run.sh

Outside such a namespace every `dds` test ERRORS with an explicit message (never passes, never
starts DDS). FLAPWING_SKIP_DDS=1 turns that into an explicit skip (for running only the
serialization tests on a machine without root). The serialization tests
(test_msgs_roundtrip.py) start no DDS and run anywhere.

Environment:
  FLAPWING_BIN       node binary (default target/release/flapwing); run as `$FLAPWING_BIN node ...`
  FLAPWING_NODE_CMD  whole command prefix instead of the binary (shell words), e.g. a stand-in
                     node for developing the tests; `node ...` is appended
  ROS_DOMAIN_ID      set to a random 50-99 here if unset (scripts/test-interop.sh sets one)
"""

from __future__ import annotations

import math
import os
import random
import shlex
import signal
import subprocess
import threading
import time
import traceback
from pathlib import Path

import pytest

os.environ.setdefault("ROS_PYTHON_CHECK_FIELDS", "1")

REPO = Path(__file__).resolve().parents[2]
DEFAULT_BIN = REPO / "target" / "release" / "flapwing"

# Thesis cases used throughout (non-dimensional coefficients).
R3 = dict(k_phi=33.92, k_theta=1410.0, k_psi=8.0, m_max=21.0)
B3 = dict(k_phi=120.24, k_theta=1388.6, k_psi=11.31, m_max=21.0)
# Table 4.1 bounds that the node validates against.
BOUNDS = dict(k_phi=(20.0, 200.0), k_theta=(30.0, 50000.0), k_psi=(2.0, 50.0), m_max=(0.0, 40.0))


# ---- network-namespace guard -------------------------------------------------------------


def _netns_problem() -> str | None:
    """None if this process is in a network namespace whose only interface is `lo`."""
    try:
        sys_ifaces = sorted(os.listdir("/sys/class/net"))
    except OSError as exc:
        return f"cannot list /sys/class/net ({exc})"
    try:
        with open("/proc/self/net/dev") as f:
            proc_ifaces = sorted(l.split(":")[0].strip() for l in f.read().splitlines()[2:] if ":" in l)
    except OSError as exc:
        return f"cannot read /proc/self/net/dev ({exc})"
    if sys_ifaces != ["lo"] or proc_ifaces != ["lo"]:
        return (
            f"network interfaces /sys/class/net={sys_ifaces} /proc/self/net/dev={proc_ifaces}; "
            "DDS tests need a private network namespace with only `lo`"
        )
    return None


NETNS_PROBLEM = _netns_problem()
REFUSAL = (
    "REFUSED: this test starts DDS (rclpy / the flapwing node) but the process is not in a "
    "private loopback-only network namespace: {problem}. Run it as `scripts/test-interop.sh` "
    "(or `scripts/netns-run.sh .venv/bin/python -m pytest tests/interop`). "
    "Set FLAPWING_SKIP_DDS=1 to skip DDS tests explicitly instead."
)


def pytest_configure(config):
    config.addinivalue_line("markers", "dds: starts a DDS participant; needs a private loopback-only netns")
    config.addinivalue_line("filterwarnings", "ignore:module 'sre_:DeprecationWarning")  # lark, via rosidl
    if "ROS_DOMAIN_ID" not in os.environ:
        os.environ["ROS_DOMAIN_ID"] = str(random.randint(50, 99))


def pytest_report_header(config):
    where = "private loopback-only netns" if NETNS_PROBLEM is None else f"NOT isolated ({NETNS_PROBLEM})"
    return [f"flapwing interop: ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}, network: {where}",
            f"flapwing interop: node command: {' '.join(node_command_prefix())} node ..."]


def pytest_runtest_setup(item):
    if item.get_closest_marker("dds") is None or NETNS_PROBLEM is None:
        return
    msg = REFUSAL.format(problem=NETNS_PROBLEM)
    if os.environ.get("FLAPWING_SKIP_DDS") == "1":
        pytest.skip(msg)
    pytest.fail(msg, pytrace=False)


def require_netns():
    """Hard stop before any rclpy.init / node start, whatever the markers say."""
    if NETNS_PROBLEM is not None:
        pytest.fail(REFUSAL.format(problem=NETNS_PROBLEM), pytrace=False)


# ---- small helpers -----------------------------------------------------------------------


def thread_names(pid: int) -> list[str]:
    """The names of a process's threads (/proc/PID/task/*/comm), sorted."""
    return sorted(Path(f"/proc/{pid}/task/{t}/comm").read_text().strip() for t in os.listdir(f"/proc/{pid}/task"))


def wait_until(pred, timeout, period=0.01, what="condition"):
    """Polls pred() until truthy (returned) or timeout seconds (AssertionError naming `what`)."""
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}")
        time.sleep(period)


def wait_future(fut, timeout, what="future"):
    wait_until(fut.done, timeout, what=what)
    exc = fut.exception()
    if exc is not None:
        raise exc
    return fut.result()


def ask(call, what, timeout=10.0, tries=3):
    """The answer to an idempotent service call, asked again when none comes within `timeout`:
    a reply sent before the server has matched our reply reader is lost, not late (a busy
    machine delays that match well after the request writer's)."""
    for attempt in range(tries):
        fut = call()
        try:
            return wait_future(fut, timeout, what=what)
        except AssertionError:
            if fut.done() or attempt == tries - 1:
                raise
            fut.cancel()


def stamp_s(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def coeffs_of(msg) -> dict:
    return dict(k_phi=msg.k_phi, k_theta=msg.k_theta, k_psi=msg.k_psi, m_max=msg.m_max)


def same_coeffs(a: dict, b: dict, rel=1e-12) -> bool:
    return all(math.isclose(a[k], b[k], rel_tol=rel, abs_tol=1e-12) for k in ("k_phi", "k_theta", "k_psi", "m_max"))


def percentile(xs, q):
    s = sorted(xs)
    if not s:
        return math.nan
    k = min(len(s) - 1, max(0, int(math.ceil(q / 100.0 * len(s))) - 1))
    return s[k]


def qos(reliable: bool, depth: int, latched: bool = False):
    """A keep-last QoS profile: reliable or best effort, volatile or transient-local."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      history=HistoryPolicy.KEEP_LAST, depth=depth,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


# ---- rclpy: one context per session, one executor thread ---------------------------------


class Ros:
    """rclpy context + test node spun by a background executor thread."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("flapwing_interop_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._closing = False
        self._thread = threading.Thread(target=self._spin, name="rclpy-executor", daemon=True)
        self._thread.start()

    def _spin(self):
        # A callback that raises must not end the spinning silently: every later test would then
        # wait on topics that never arrive. Print it and go on until the context shuts down.
        from rclpy.executors import ExternalShutdownException

        while not self._closing and self.context.ok():
            try:
                self.executor.spin()
            except ExternalShutdownException:
                return
            except Exception:
                if self._closing or not self.context.ok():
                    return
                print("[rclpy-executor] a callback raised; spinning on:", flush=True)
                traceback.print_exc()

    def close(self):
        self._closing = True
        self.executor.shutdown(timeout_sec=2.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


@pytest.fixture(scope="session")
def ros():
    require_netns()
    r = Ros()
    yield r
    r.close()


# ---- the node under test -----------------------------------------------------------------


def node_command_prefix() -> list[str]:
    cmd = os.environ.get("FLAPWING_NODE_CMD")
    if cmd:
        return shlex.split(cmd)
    return [os.environ.get("FLAPWING_BIN", str(DEFAULT_BIN))]


_node_help_checked: dict = {}


def check_node_binary():
    prefix = node_command_prefix()
    key = tuple(prefix)
    if key not in _node_help_checked:
        try:
            p = subprocess.run(prefix + ["node", "--help"], capture_output=True, text=True, timeout=20)
            _node_help_checked[key] = None if p.returncode == 0 else (p.stdout + p.stderr).strip()[:400]
        except (OSError, subprocess.TimeoutExpired) as exc:
            _node_help_checked[key] = str(exc)
    problem = _node_help_checked[key]
    if problem is not None:
        pytest.fail(f"`{' '.join(prefix)} node --help` fails (node not built?): {problem}", pytrace=False)


class NodeProcess:
    def __init__(self, args, log_path: Path):
        self.args = args
        self.log_path = log_path
        self._log = open(log_path, "wb")
        self.proc = subprocess.Popen(args, stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True, env=os.environ.copy())
        self.started = time.monotonic()

    def alive(self) -> bool:
        return self.proc.poll() is None

    def log_tail(self, n=30) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])

    def stop(self, timeout=5.0):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                print(f"[node] did not exit {timeout:.0f} s after SIGINT: SIGKILL")
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5.0)
        self._log.close()
        return self.proc.returncode


@pytest.fixture
def start_node(tmp_path, request):
    """Factory: start_node('--rate', 'max', ...) starts `flapwing node --duration D <args>`.

    Killed at teardown (SIGINT, then SIGKILL); its log is printed if the test failed."""
    require_netns()
    check_node_binary()
    started: list[NodeProcess] = []

    def start(*args, duration=120):
        args = [str(a) for a in args]
        cmd = node_command_prefix() + ["node", "--duration", str(duration)] + args
        n = NodeProcess(cmd, tmp_path / f"node{len(started)}.log")
        started.append(n)
        print(f"[node] started: {' '.join(cmd)} (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')})")
        return n

    yield start
    failed = getattr(request.node, "rep_call", None) is not None and request.node.rep_call.failed
    for n in started:
        alive = n.alive()
        rc = n.stop()
        print(f"[node] stopped (was {'alive' if alive else 'already exited'}; exit code {rc})")
        if failed or not alive:
            print(f"[node] log tail ({n.log_path}):\n{n.log_tail()}")


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, "rep_" + rep.when, rep)
