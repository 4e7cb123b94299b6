"""`flapwing replay --foxglove` against a client built on Foxglove's own @foxglove/ws-protocol
(tests/foxglove/ws_client.mjs, Node.js, the npm packages pinned in tests/foxglove): over
127.0.0.1 only, no DDS.

  * the advertised channels are the recording's (topic, encodings, schema name and text), and
    every message arrives, decoded with @foxglove/rosmsg2-serialization from the advertised
    schema, equal to the recording's message (bytes, log time, values); both the protocol's
    names are negotiated: `foxglove.websocket.v1` (what ws-protocol clients offer) and
    `foxglove.sdk.v1` (what the Foxglove app offers);
  * 20 clients connect and drop in a row while a recording loops, and a client after them
    still receives (no leak of connections, no stall);
  * a client that stops reading loses messages from its own queue only (counted by the
    server), while a reading client beside it receives every message of every loop.

Skipped, with the reason, only if Node.js is absent and cannot be installed (as test_foxglove).
"""

from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import time

import pytest

from bagtools import BIN, REPO, flapwing

RUN = REPO / "tests" / "foxglove" / "run.sh"
CLIENT = REPO / "tests" / "foxglove" / "ws_client.mjs"


@pytest.fixture(scope="module")
def node_ok():
    p = subprocess.run([str(RUN), "--install-only"], capture_output=True, text=True, timeout=600, cwd=REPO)
    if p.returncode == 3 and shutil.which("node") is None:
        pytest.skip(f"Node.js is absent and could not be installed: {p.stderr.strip()}")
    assert p.returncode == 0, p.stdout + p.stderr


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A fresh offline run with every stream the scene included (2 wingbeats: small)."""
    out = tmp_path_factory.mktemp("fxws") / "b3.mcap"
    flapwing("simulate", "--params", "params/b3.yaml", "--beats", "4", "--eval-beats", "2", "--mcap", out)
    return out


class Replay:
    """`flapwing replay FILE --foxglove 127.0.0.1:0 ...`, its address read from its first line."""

    def __init__(self, *args):
        self.proc = subprocess.Popen([str(BIN), "replay", *map(str, args)], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, cwd=REPO)
        line = self.proc.stdout.readline()
        m = re.search(r"serving Foxglove on (ws://\S+)", line)
        if not m:
            self.proc.kill()
            raise AssertionError(f"no address line: {line!r} {self.proc.stderr.read()}")
        self.url = m.group(1)

    def finish(self, interrupt=False, timeout=120):
        if interrupt:
            self.proc.send_signal(signal.SIGINT)
        out, err = self.proc.communicate(timeout=timeout)
        assert self.proc.returncode == 0, f"replay exited {self.proc.returncode}:\n{out}\n{err}"
        print(out)
        return out


def client(*args, timeout=120):
    p = subprocess.run(["node", str(CLIENT), *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=REPO)
    assert p.returncode == 0, f"ws_client {' '.join(map(str, args))} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return json.loads(p.stdout.strip().splitlines()[-1])


def summary_numbers(out):
    m = re.search(r"clients: (\d+) connection\(s\), (\d+) messages dropped", out)
    assert m, out
    return int(m.group(1)), int(m.group(2))


@pytest.mark.parametrize("subprotocol", ["foxglove.websocket.v1", "foxglove.sdk.v1"])
def test_every_message_arrives_as_recorded(node_ok, recording, subprotocol):
    # A queue that holds the whole file: nothing is lost however busy the machine is.
    r = Replay(recording, "--foxglove", "127.0.0.1:0", "--wait-subscriber", "--delay", "0.3", "--rate", "0.01",
               "--foxglove-queue", "100000")
    got = client("check", r.url, recording, "--subprotocol", subprotocol)
    out = r.finish()
    assert got["subprotocol"] == subprotocol
    assert set(got["topics"]) >= {"/flapwing/state", "/flapwing/aero", "/flapwing/power", "/tf",
                                  "/flapwing/wingbeat", "/flapwing/marker", "/flapwing/scene"}, got
    assert got["messages"] == sum(got["topics"].values()) > 1000, got
    played = re.search(r"replay --foxglove: (\d+) messages", out)
    assert played and int(played.group(1)) == got["messages"], out


def test_twenty_clients_come_and_go_without_a_stall(node_ok, recording):
    r = Replay(recording, "--foxglove", "127.0.0.1:0", "--loop", "--rate", "0.05", "--delay", "0")
    try:
        churn = client("churn", r.url, 20)
        after = client("count", r.url, 1.5)
    finally:
        out = r.finish(interrupt=True)
    assert churn["clients"] == 20 and churn["messages"] == 20, churn
    assert after["messages"] > 100, after
    connections, _ = summary_numbers(out)
    assert connections == 21, out


def test_a_stalled_client_loses_only_its_own_messages(node_ok, recording):
    # ~5000 messages/s (1 MB/s) for 12 s. The stalled client's socket buffers take about
    # 13 000 messages here, then its queue of 16 384; the rest of its ~60 000 are dropped. The
    # reading client's queue would need the server starved for 3 s to overflow. Both are still
    # connected when the replay stops, so the summary lists each one's drops.
    r = Replay(recording, "--foxglove", "127.0.0.1:0", "--loop", "--rate", "0.01", "--wait-subscriber",
               "--delay", "0", "--foxglove-queue", "16384")
    node = lambda *a: subprocess.Popen(["node", str(CLIENT), *map(str, a)], cwd=REPO, stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True)
    stalled = node("stall", r.url, 120)
    reader = node("count", r.url, 120)
    time.sleep(12.0)
    try:
        out = r.finish(interrupt=True)
    finally:
        stalled.kill()  # it reads nothing, not even the server's goodbye
        stalled.wait(timeout=30)
        reader.wait(timeout=30)
    got = json.loads(reader.stdout.read().strip().splitlines()[-1])
    per_client = [(int(i), int(s), int(d)) for i, s, d in
                  re.findall(r"client (\d+): (\d+) subscriptions, (\d+) dropped", out)]
    assert len(per_client) == 2, out
    drops = sorted(d for _, _, d in per_client)
    assert drops[0] == 0 and drops[1] > 0, f"the stalled client, and it alone, should have lost messages:\n{out}"
    _, dropped = summary_numbers(out)
    assert dropped == drops[1], out
    played = int(re.search(r"replay --foxglove: (\d+) messages", out).group(1))
    assert got["messages"] > 0.5 * played, (got, played)  # it joined a moment after the first
