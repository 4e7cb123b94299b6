"""Hostile and malformed DDS input on `/flapwing/command` (issue 15 section 2).

A raw RustDDS client (examples/hostile_commands.rs, built by `cargo build --release
--example hostile_commands`, as scripts/test.sh does) sends to
`rt/flapwing/command` with the right type name: bytes that are not a WingCommand, a truncated
one, a 1 MB one with a valid prefix, one with trailing bytes, two wrong encapsulation headers;
and, from a writer of std_msgs/String on the same topic name, bytes that decode as a B3
command. The node must not panic, must apply none of them (no status, the coefficients and
parameters unchanged), must count each kind on /diagnostics, and must go on answering a
well-formed command.
"""

from __future__ import annotations

import math
import re
import subprocess
import time

import pytest

from conftest import R3, REPO, coeffs_of, same_coeffs, thread_names, wait_until
from test_node import Client, client  # noqa: F401  (the fixture)

pytestmark = pytest.mark.dds

HOSTILE = REPO / "target" / "release" / "examples" / "hostile_commands"
COUNT = 5
# /diagnostics key -> samples the hostile client sends of that kind.
EXPECTED = {
    "undecodable": COUNT,
    "truncated": COUNT,
    "oversized": COUNT,
    "trailing_bytes": COUNT,
    "bad_encapsulation": 2 * COUNT,
    "wrong_type": COUNT,
}
INPUT_STATUS = "flapwing: command input"
R3_KPSI16 = dict(R3, k_psi=16.0)


def input_status(c: Client):
    """The last `command input` status on /diagnostics, or None."""
    for arr in reversed(c["/diagnostics"].msgs()):
        for s in arr.status:
            if s.name == INPUT_STATUS:
                return s
    return None


def level_of(s) -> int:
    return s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)


def counters(s) -> dict:
    """The line's counts (its timings, in ms, apart: `timings`)."""
    return {kv.key: int(kv.value) for kv in s.values if "_ms" not in kv.key}


def timings(s) -> dict:
    return {kv.key: float(kv.value) for kv in s.values if "_ms" in kv.key}


def test_hostile_commands_are_refused_counted_and_the_node_goes_on(client):  # noqa: F811
    assert HOSTILE.exists(), f"{HOSTILE} not built: cargo build --release --example hostile_commands"
    c = client("--rate", "max")
    before = wait_until(lambda: input_status(c), 15.0, what="a `command input` status on /diagnostics")
    assert level_of(before) == 0 and all(v == 0 for v in counters(before).values()), counters(before)
    n_status = len(c.status)
    n_diag = len(c["/diagnostics"])

    p = subprocess.run([str(HOSTILE), "--count", str(COUNT)], capture_output=True, text=True, timeout=120)
    print(f"[hostile] exit {p.returncode}:\n{p.stdout}{p.stderr}")
    assert p.returncode == 0, p.stderr
    sent = {line.split()[1]: int(line.split()[2]) for line in p.stdout.splitlines() if line.startswith("sent ")}
    assert sent == EXPECTED, sent

    def counted():
        s = input_status(c)
        return s is not None and {k: counters(s).get(k) for k in EXPECTED} == EXPECTED and s

    try:
        after = wait_until(counted, 15.0, what="every refused sample counted on /diagnostics")
    except AssertionError:
        # Which side lost them: this process's /diagnostics reader, or the node's ~/command
        # reader (its exit summary counts what it refused)?
        s = input_status(c)
        n_new = len(c["/diagnostics"]) - n_diag
        threads = thread_names(c.proc.proc.pid)
        c.proc.stop()
        refused = re.search(r"refused commands (\d+)", c.proc.log_path.read_text(errors="replace"))
        raise AssertionError(
            f"counted {counters(s) if s else None}, want {EXPECTED}; {n_new} /diagnostics messages "
            f"received since the barrage; node threads {threads}; the node's exit summary: refused commands "
            f"{refused.group(1) if refused else '(no summary)'}\n{c.proc.log_tail()}") from None
    print(f"[hostile] /diagnostics {INPUT_STATUS!r}: level {level_of(after)} {after.message!r} {counters(after)}")
    assert counters(after)["refused"] == sum(EXPECTED.values())
    assert counters(after)["unread"] == 0, "a refused sample is not one sent but never read"
    warned = [level_of(s) for arr in c["/diagnostics"].msgs(n_diag) for s in arr.status if s.name == INPUT_STATUS]
    assert 1 in warned, f"no WARN while refusals grew: levels {warned}"
    assert c.proc.alive(), f"node exited:\n{c.proc.log_tail()}"
    assert "panicked" not in c.proc.log_tail(200)

    # Nothing was applied: no status, the coefficients in force and the parameters still R3.
    assert len(c.status) == n_status, [st for st in c.status.msgs(n_status)]
    got = c.get_params(["k_phi", "k_theta", "k_psi", "m_max"])
    assert all(math.isclose(got[k], R3[k]) for k in got), got
    solver = [s for s in c["/diagnostics"].msgs()[-1].status if s.name == "flapwing: solver"][0]
    in_force = {kv.key: float(kv.value) for kv in solver.values if kv.key in R3}
    assert same_coeffs(in_force, R3), in_force

    # A well-formed command after the barrage is applied and answered.
    st, dt = c.command(**R3_KPSI16)
    print(f"[hostile] well-formed command after the barrage answered in {dt * 1e3:.1f} ms: accepted={st.accepted}")
    assert st.accepted, st
    assert same_coeffs(coeffs_of(st.coefficients), R3_KPSI16), st.coefficients
    wait_until(lambda: math.isclose(c.get_params(["k_psi"])["k_psi"], 16.0), 5.0, what="k_psi parameter 16")

    # Refusals stopped growing: the status goes back to OK with the totals kept.
    t0 = time.monotonic()

    def calm():
        s = input_status(c)
        return s is not None and level_of(s) == 0 and time.monotonic() - t0 > 1.5 and s

    s = wait_until(calm, 10.0, what="the `command input` status back to OK")
    assert {k: counters(s)[k] for k in EXPECTED} == EXPECTED, counters(s)

    # The command path's timings (src/ros/node/command_timing.rs): each span's maximum in the
    # last window and since start. The one command applied was answered inside this client's
    # round trip; a sample is taken no earlier than RustDDS received it.
    t = timings(s)
    print(f"[hostile] command path timings after the barrage: {t}")
    spans = ("receive_lag_max_ms", "take_lag_max_ms", "take_stall_max_ms", "answer_max_ms", "runtime_late_max_ms")
    assert set(t) == {k for sp in spans for k in (sp, sp + "_since_start")}, t
    assert all(v >= 0 and v <= t[k + "_since_start"] for k, v in t.items() if k in spans), t
    assert t["take_lag_max_ms_since_start"] >= t["receive_lag_max_ms_since_start"] > 0, t
    assert 0 < t["answer_max_ms_since_start"] <= dt * 1e3, (t, dt)
