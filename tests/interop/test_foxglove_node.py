"""`flapwing node --foxglove` against a client built on Foxglove's own @foxglove/ws-protocol
(tests/foxglove/node_client.mjs and ws_client.mjs, Node.js, the npm packages pinned in
tests/foxglove), beside an rclpy subscriber: over 127.0.0.1 only, the node's DDS inside the
private network namespace like every test here.

  * the advertised channels are every topic the node publishes, and ~/command, each with the
    schema name and text the recordings embed (ros2msg, cdr), plus the scene; parameters,
    client publish and services are offered; what arrives decodes with the advertised schema;
  * decoded over the WebSocket with @foxglove/rosmsg2-serialization, state, aero, power and
    the wingbeat summaries equal what rclpy receives for the same step (or stamp, or wingbeat);
  * the Parameters panel: k_psi set to 10 changes the motion in the next wingbeats to that of
    `flapwing simulate --k-psi 10`; -1, the string "NaN" and NaN as JavaScript sends it are
    refused with the reason, the motion unchanged; each answer is on ~/command_status too;
  * client publish: a WingCommand for B3 in JSON brings the lift-to-weight within 1e-3 of
    `flapwing simulate` for B3, one in CDR is taken as well, a bad one is refused;
  * the services reset, pause and resume answer as over DDS (the wingbeat count restarts);
  * /diagnostics at ERROR (a recording that cannot start) is a server status;
  * 20 clients connect and drop in a row: no file descriptor or client record is left, the
    wingbeat stream over DDS has no gap, a 21st client still receives;
  * a client that stops reading loses messages from its own queue only (counted in the exit
    summary) while a reading client beside it and rclpy get every wingbeat, and the loop
    drops nothing;
  * with a board driving the wing in lockstep over UDP, its sensor frames are on the
    WebSocket field for field, logged at the simulated time.

Every wait is bounded and nothing is timed: the figures (CPU, latency, RTF) are
scripts/foxglove-figures.py's.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import threading
import time

import pytest

from conftest import B3, R3, REPO, qos, wait_until


from flapwing_msgs.msg import WingAero, WingbeatSummary, WingPower, WingState

pytestmark = pytest.mark.dds

FOX = REPO / "tests" / "foxglove"
BIN = REPO / "target" / "release" / "flapwing"
BE = qos(False, 5000)
REL = qos(True, 5000)
# Wingbeats skipped after a change before the lift-to-weight is within 1e-3 of its periodic value.
SETTLE = 150
WINDOW = 10


@pytest.fixture(scope="module")
def node_ok():
    p = subprocess.run([str(FOX / "run.sh"), "--install-only"], capture_output=True, text=True, timeout=600, cwd=REPO)
    if p.returncode == 3:
        pytest.skip(f"Node.js is absent and could not be installed: {p.stderr.strip()}")
    assert p.returncode == 0, p.stdout + p.stderr


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A second of the node recorded (`--record`): a channel per stream, with its schema."""
    out = tmp_path_factory.mktemp("fxnode") / "r3.mcap"
    subprocess.run([str(BIN), "node", "--duration", "1", "--record", str(out)], check=True, capture_output=True,
                   cwd=REPO, timeout=120)
    return out


def simulate(**coeffs):
    """`flapwing simulate --json` for R3 with these coefficients: the offline reference."""
    args = [str(BIN), "simulate", "--json"]
    for k, v in coeffs.items():
        args += [f"--{k.replace('_', '-')}", repr(float(v))]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True, cwd=REPO, timeout=120).stdout)


class FoxNode:
    """A node started with `--foxglove 127.0.0.1:0`; its address read from its start line."""

    def __init__(self, start_node, *args, duration=120):
        self.proc = start_node("--foxglove", "127.0.0.1:0", *args, duration=duration)

        def url():
            if not self.proc.alive():
                raise AssertionError(f"node exited:\n{self.proc.log_tail()}")
            m = re.search(r"serving Foxglove on (ws://\S+)", self.proc.log_path.read_text(errors="replace"))
            return m and m.group(1)

        self.url = wait_until(url, 30.0, what="the node's Foxglove address")

    def finish(self):
        """Stops the node (SIGINT); its whole output."""
        rc = self.proc.stop(timeout=20.0)
        out = self.proc.log_path.read_text(errors="replace")
        assert rc == 0, f"node exited {rc}:\n{out[-3000:]}"
        return out

    def fds(self):
        return len(os.listdir(f"/proc/{self.proc.proc.pid}/fd"))


def session(tmp_path, url, steps, timeout=180):
    """Runs node_client.mjs session with these steps; its events."""
    f = tmp_path / f"steps{time.monotonic_ns()}.json"
    f.write_text(json.dumps(steps))
    p = subprocess.run(["node", str(FOX / "node_client.mjs"), "session", url, str(f)], capture_output=True, text=True,
                       timeout=timeout, cwd=REPO)
    assert p.returncode == 0, f"node_client session exited {p.returncode}:\n{p.stderr[-3000:]}"
    return json.loads(p.stdout.strip().splitlines()[-1])["events"]


def client(*args, timeout=180):
    p = subprocess.run(["node", str(FOX / "ws_client.mjs"), *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, cwd=REPO)
    assert p.returncode == 0, f"ws_client {' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr[-3000:]}"
    return json.loads(p.stdout.strip().splitlines()[-1])


def messages(events, topic):
    return [e["msg"] for e in events if e["kind"] == "message" and e["topic"] == topic]


def after(events, pred):
    """The events after the first one for which pred holds."""
    for i, e in enumerate(events):
        if pred(e):
            return events[i + 1:]
    raise AssertionError("no such event")


def sent(op, **match):
    return lambda e: e["kind"] == "sent" and e["op"] == op and all(e.get(k) == v for k, v in match.items())


def coeffs(msg) -> dict:
    c = msg["coefficients"]
    return {k: c[k] for k in ("k_phi", "k_theta", "k_psi", "m_max")}


def same(a: dict, b: dict) -> bool:
    return all(math.isclose(a[k], b[k], rel_tol=1e-12) for k in ("k_phi", "k_theta", "k_psi", "m_max"))


def settled(beats, want):
    """The WINDOW wingbeats after SETTLE ones in force with coefficients `want`."""
    mine = [b for b in beats if same(coeffs(b), want)]
    assert len(mine) >= SETTLE + WINDOW, f"{len(mine)} wingbeats with {want}, want {SETTLE + WINDOW}"
    return mine[SETTLE:SETTLE + WINDOW]


def rotation_amplitude_deg(b):
    return math.degrees(b["rotation_max"] - b["rotation_min"]) / 2


def plain(msg):
    """An rclpy message as the JSON the WebSocket client prints (fields by name, arrays as lists)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "ndarray":
        return [plain(x) for x in msg]
    if isinstance(msg, float) and not math.isfinite(msg):
        return str(msg).replace("inf", "Infinity").replace("nan", "NaN")
    return msg


class Collect:
    """An rclpy subscription keeping every message."""

    def __init__(self, node, msg_type, topic, qos):
        self.node, self.items, self.lock = node, [], threading.Lock()
        self.sub = node.create_subscription(msg_type, topic, self._cb, qos)

    def _cb(self, m):
        with self.lock:
            self.items.append(m)

    def msgs(self):
        with self.lock:
            return list(self.items)

    def close(self):
        self.node.destroy_subscription(self.sub)


def test_channels_schemas_and_capabilities(node_ok, recording, start_node):
    n = FoxNode(start_node)
    # The node's own recording has every stream it publishes; bags/live-tuning.mcap adds what a
    # node records only once it has been commanded (~/command, ~/command_status).
    files = [recording, REPO / "bags" / "live-tuning.mcap"]
    p = subprocess.run(["node", str(FOX / "node_client.mjs"), "channels", n.url, *map(str, files)],
                       capture_output=True, text=True, timeout=120, cwd=REPO)
    out = n.finish()
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    print(json.dumps(got, indent=1))
    assert got["subprotocol"] == "foxglove.websocket.v1"
    assert got["channels"] == {
        "/flapwing/state": "flapwing_msgs/msg/WingState",
        "/flapwing/aero": "flapwing_msgs/msg/WingAero",
        "/flapwing/power": "flapwing_msgs/msg/WingPower",
        "/flapwing/wingbeat": "flapwing_msgs/msg/WingbeatSummary",
        "/flapwing/command_status": "flapwing_msgs/msg/CommandStatus",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/flapwing/marker": "visualization_msgs/msg/Marker",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
        "/flapwing/scene": "foxglove_msgs/msg/SceneUpdate",
        "/flapwing/command": "flapwing_msgs/msg/WingCommand",
    }, got["channels"]
    assert {"parameters", "parametersSubscribe", "clientPublish", "services"} <= set(got["capabilities"]), got
    assert sorted(s["name"] for s in got["services"]) == ["/flapwing/pause", "/flapwing/reset", "/flapwing/resume"]
    assert all(s["type"] == "std_srvs/srv/Trigger" for s in got["services"]), got["services"]
    # In 1.5 s: the samples, wingbeats, the scene and the latched marker (published before the
    # client came), each decoded with its advertised schema.
    for t in ["/flapwing/state", "/flapwing/aero", "/flapwing/power", "/tf", "/flapwing/wingbeat", "/flapwing/scene",
              "/flapwing/marker"]:
        assert got["received"].get(t, 0) >= 1, (t, got["received"])
    assert got["received"]["/flapwing/marker"] == 1, got["received"]
    assert "0 dropped for slow clients" in out, out


def test_websocket_messages_equal_rclpy_ones(node_ok, ros, start_node, tmp_path):
    n = FoxNode(start_node, "--publish-rate", "200")
    subs = {
        "/flapwing/state": Collect(ros.node, WingState, "/flapwing/state", BE),
        "/flapwing/aero": Collect(ros.node, WingAero, "/flapwing/aero", BE),
        "/flapwing/power": Collect(ros.node, WingPower, "/flapwing/power", BE),
        "/flapwing/wingbeat": Collect(ros.node, WingbeatSummary, "/flapwing/wingbeat", REL),
    }
    try:
        wait_until(lambda: all(len(s.msgs()) > 0 for s in subs.values()), 30.0, what="rclpy to receive every topic")
        events = session(tmp_path, n.url, [{"op": "watch", "topics": list(subs)}, {"op": "wait", "s": 3.0}])
        time.sleep(0.5)
    finally:
        for s in subs.values():
            s.close()
    n.finish()
    keys = {
        "/flapwing/state": lambda m: m["step"],
        "/flapwing/aero": lambda m: (m["header"]["stamp"]["sec"], m["header"]["stamp"]["nanosec"]),
        "/flapwing/power": lambda m: (m["header"]["stamp"]["sec"], m["header"]["stamp"]["nanosec"]),
        "/flapwing/wingbeat": lambda m: m["wingbeat"],
    }
    for topic, sub in subs.items():
        ws = {keys[topic](m): m for m in messages(events, topic)}
        rc = {keys[topic](p): p for p in map(plain, sub.msgs())}
        common = sorted(set(ws) & set(rc))
        print(f"[{topic}] {len(ws)} over the WebSocket, {len(rc)} over DDS, {len(common)} at the same step")
        assert len(common) >= 100, (topic, len(ws), len(rc))
        bad = [k for k in common if ws[k] != rc[k]]
        assert not bad, f"{topic}: {len(bad)} differ, first at {bad[0]}:\n{ws[bad[0]]}\n{rc[bad[0]]}"


def test_parameters_panel_changes_the_motion_and_refuses_bad_values(node_ok, start_node, tmp_path):
    n = FoxNode(start_node)
    beats = SETTLE + WINDOW + 20
    events = session(tmp_path, n.url, [
        {"op": "watch", "topics": ["/flapwing/wingbeat", "/flapwing/command_status"]},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": beats, "s": 60},
        {"op": "params", "names": []},
        {"op": "set", "name": "k_psi", "value": 10, "typed": True},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": beats, "s": 60},
        {"op": "set", "name": "k_psi", "value": -1, "typed": True},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": 20, "s": 30},
        {"op": "set", "name": "k_psi", "value": "NaN"},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": 20, "s": 30},
        {"op": "set", "name": "k_psi", "js_nan": True, "typed": True},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": 40, "s": 30},
        {"op": "params", "names": ["k_psi"]},
    ])
    n.finish()
    # The panel's list: every parameter, k_psi at R3's 8.
    listed = next(e for e in events if e["kind"] == "parameterValues")
    names = {p["name"]: p["value"] for p in listed["parameters"]}
    assert {"k_phi", "k_theta", "k_psi", "m_max", "flap_frequency", "wing_length"} <= set(names), names
    assert names["k_psi"] == 8.0
    # k_psi 10: answered with 10, on ~/command_status, and the wing moves as simulate says.
    answers = [e for e in events if e["kind"] == "parameterValues" and e["id"] != listed["id"]]
    assert [a["parameters"] for a in answers[:1]] == [[{"name": "k_psi", "type": "float64", "value": 10}]], answers
    statuses = messages(events, "/flapwing/command_status")
    assert statuses[0]["accepted"] and statuses[0]["source"] == "parameter" and statuses[0]["field"] == "k_psi", statuses
    assert statuses[0]["coefficients"]["k_psi"] == 10.0
    wb = messages(events, "/flapwing/wingbeat")
    r3, r3_10 = dict(R3), dict(R3, k_psi=10.0)
    ref, ref_10 = simulate(), simulate(k_psi=10)
    for label, want, sim in [("R3", r3, ref), ("R3 k_psi 10", r3_10, ref_10)]:
        w = settled(wb, want)
        L = [b["lift_to_weight"] for b in w]
        rot = [rotation_amplitude_deg(b) for b in w]
        print(f"[{label}] L {min(L):.5f}..{max(L):.5f} (simulate {sim['lift_to_weight']:.5f}), rotation amplitude "
              f"{min(rot):.3f}..{max(rot):.3f} deg (simulate {sim['rotation_amplitude_deg']:.3f})")
        assert all(abs(x - sim["lift_to_weight"]) <= 1e-3 for x in L), (label, L)
        assert all(abs(x - sim["rotation_amplitude_deg"]) <= 0.1 for x in rot), (label, rot)
    assert abs(ref["rotation_amplitude_deg"] - ref_10["rotation_amplitude_deg"]) > 1.0  # a change to see
    # The refusals: each with its reason to the client and on ~/command_status, the value and
    # the motion unchanged.
    errors = [e for e in events if e["kind"] == "status" and e["level"] == 2]
    assert len(errors) == 3, errors
    assert "k_psi" in errors[0]["message"] and "negative" in errors[0]["message"], errors[0]
    assert "k_psi" in errors[1]["message"] and "must be a double" in errors[1]["message"], errors[1]
    assert "Invalid message" in errors[2]["message"], errors[2]  # NaN: JSON null, refused by the SDK
    for a in answers[1:]:
        assert a["parameters"] == [{"name": "k_psi", "type": "float64", "value": 10}], a
    refused = [s for s in statuses[1:] if s["source"] == "parameter"]
    assert [(s["accepted"], s["field"]) for s in refused] == [(False, "k_psi"), (False, "k_psi")], refused
    assert "negative" in refused[0]["reason"] and "must be a double" in refused[1]["reason"], refused
    assert all(s["coefficients"]["k_psi"] == 10.0 for s in refused)
    later = messages(after(events, sent("set", value="-1")), "/flapwing/wingbeat")
    assert len(later) >= 60 and all(same(coeffs(b), r3_10) for b in later), [coeffs(b) for b in later[:3]]
    L = [b["lift_to_weight"] for b in later]
    assert all(abs(x - ref_10["lift_to_weight"]) <= 1e-3 for x in L), L


def test_wing_command_published_over_the_websocket(node_ok, start_node, tmp_path):
    n = FoxNode(start_node)
    b3 = {k: float(v) for k, v in B3.items()}
    events = session(tmp_path, n.url, [
        {"op": "watch", "topics": ["/flapwing/wingbeat", "/flapwing/command_status", "/flapwing/command"]},
        {"op": "publish", "encoding": "json", "msg": b3},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": SETTLE + WINDOW + 20, "s": 60},
        {"op": "publish", "encoding": "json", "msg": dict(b3, m_max=-4.0)},
        {"op": "publish", "encoding": "json", "msg": {"k_phi": 1.0}},
        {"op": "publish", "encoding": "cdr", "msg": {"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": ""},
                                                     **{k: float(v) for k, v in R3.items()}}},
        {"op": "until", "topic": "/flapwing/command_status", "count": 2, "s": 30},
        {"op": "wait", "s": 0.3},
    ])
    out = n.finish()
    statuses = messages(events, "/flapwing/command_status")
    assert [(s["source"], s["accepted"]) for s in statuses] == [("command", True), ("command", False), ("command", True)], \
        statuses
    assert same(coeffs(statuses[0]), b3) and statuses[1]["field"] == "m_max", statuses
    assert same(coeffs(statuses[2]), {k: float(v) for k, v in R3.items()}), statuses[2]
    # The JSON without its fields never reached the loop: refused back to this client.
    errors = [e for e in events if e["kind"] == "status" and e["level"] == 2]
    assert len(errors) == 1 and "missing field" in errors[0]["message"], errors
    # Every command the node took is on its ~/command channel (the echo), as received.
    echoed = messages(events, "/flapwing/command")
    assert [c["m_max"] for c in echoed] == [21.0, -4.0, 21.0] and echoed[2]["header"]["stamp"]["sec"] == 1, echoed
    sim = simulate(**B3)
    w = settled(messages(events, "/flapwing/wingbeat"), b3)
    L = [b["lift_to_weight"] for b in w]
    print(f"[B3 over the WebSocket] L {min(L):.6f}..{max(L):.6f}, simulate {sim['lift_to_weight']:.6f}")
    assert all(abs(x - sim["lift_to_weight"]) <= 1e-3 for x in L), L
    assert "3 commands taken, 1 refused" in out, out


def test_services_over_the_websocket(node_ok, start_node, tmp_path):
    n = FoxNode(start_node)
    events = session(tmp_path, n.url, [
        {"op": "watch", "topics": ["/flapwing/wingbeat", "/flapwing/command_status"]},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": 60, "s": 30},
        {"op": "call", "service": "/flapwing/resume"},
        {"op": "call", "service": "/flapwing/pause"},
        {"op": "call", "service": "/flapwing/pause"},
        {"op": "call", "service": "/flapwing/resume"},
        {"op": "call", "service": "/flapwing/reset"},
        {"op": "until", "topic": "/flapwing/wingbeat", "count": 30, "s": 30},
    ])
    out = n.finish()
    answers = [e["response"] for e in events if e["kind"] == "serviceResponse"]
    print(answers)
    assert [(a["success"], a["message"].split(" at ")[0]) for a in answers] == [
        (False, "not paused"), (True, "paused"), (False, "already paused"), (True, "resumed"), (True, "reset to rest")], \
        answers
    assert "3 service calls succeeded, 2 failed" in out, out
    assert [s["source"] for s in messages(events, "/flapwing/command_status")] == ["pause", "resume", "reset"]
    # After the reset the wing starts from rest: the wingbeat count starts again from 0 (after
    # any summary still on its way from before).
    wb = [b["wingbeat"] for b in messages(after(events, sent("call", service="/flapwing/reset")), "/flapwing/wingbeat")]
    restart = next(i for i in range(len(wb)) if wb[i] == 0)
    assert all(w > 0 for w in wb[:restart]) and wb[restart:] == list(range(len(wb) - restart)), wb[:20]
    assert len(wb) - restart >= 20, wb


def test_diagnostics_errors_are_server_statuses(node_ok, start_node, tmp_path):
    n = FoxNode(start_node, "--record", "/proc/flapwing-cannot-write-here/run.mcap")
    events = session(tmp_path, n.url, [{"op": "wait", "s": 2.5}])
    n.finish()
    st = [e for e in events if e["kind"] == "status" and e.get("id") == "flapwing: recorder"]
    assert st and all(e["level"] == 2 for e in st), events
    assert "not recording" in st[0]["message"], st


def test_twenty_clients_in_a_row_leave_nothing_behind(node_ok, ros, start_node):
    n = FoxNode(start_node)
    beats = Collect(ros.node, WingbeatSummary, "/flapwing/wingbeat", REL)
    try:
        wait_until(lambda: len(beats.msgs()) > 10, 30.0, what="wingbeats over DDS")
        client("count", n.url, 0.5)  # the first connection makes what every later one reuses
        fds = n.fds()
        churn = client("churn", n.url, 20)
        time.sleep(0.5)
        fds_after = n.fds()
        last = client("count", n.url, 1.0)
        time.sleep(0.3)
    finally:
        beats.close()
    out = n.finish()
    print(f"[churn] {churn}; file descriptors {fds} before, {fds_after} after; then {last['messages']} messages")
    assert churn == {**churn, "clients": 20, "messages": 20}, churn
    assert fds_after <= fds + 2, (fds, fds_after)  # 20 clients, not 20 sockets, left nothing
    assert last["messages"] > 100, last
    assert re.search(r"Foxglove on ws://\S+: 22 connection\(s\)", out), out
    # The records of the clients that left are folded away: at most the last one is listed.
    assert len(re.findall(r"^  client \d+: .*\(gone\)$", out, re.M)) <= 1, out
    assert "dropped samples 0 wingbeats 0" in out, out
    idx = [b.wingbeat for b in beats.msgs()]
    assert idx == list(range(idx[0], idx[0] + len(idx))), "a gap in the wingbeats over DDS during the churn"


def test_a_stalled_client_slows_nobody(node_ok, ros, start_node, tmp_path):
    # ~4300 messages/s (~0.9 MB/s). The stalled client's socket buffers fill within seconds,
    # then its queue of 256; the rest of its messages are dropped, counted, for it alone.
    n = FoxNode(start_node, "--foxglove-queue", "256")
    beats = Collect(ros.node, WingbeatSummary, "/flapwing/wingbeat", REL)
    stalled = subprocess.Popen(["node", str(FOX / "ws_client.mjs"), "stall", n.url, "120"], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_until(lambda: len(beats.msgs()) > 10, 30.0, what="wingbeats over DDS")
        events = session(tmp_path, n.url, [{"op": "watch", "topics": ["/flapwing/wingbeat"]}, {"op": "wait", "s": 12.0}])
        time.sleep(0.3)
        out = n.finish()
    finally:
        beats.close()
        stalled.kill()  # it reads nothing, not even the server's goodbye
        stalled.wait(timeout=30)
    per_client = [(int(i), int(s), int(d)) for i, s, d in re.findall(r"client (\d+): (\d+) subscriptions, (\d+) dropped", out)]
    print(f"[stall] per client (id, subscriptions, dropped): {per_client}")
    # The stalled client (subscribed to everything, still connected) lost messages; the reader
    # (gone by then, listed with what it lost) none.
    drops = sorted(d for _, _, d in per_client)
    assert len(per_client) == 2 and drops[0] == 0 and drops[1] > 0, f"the stalled client, and it alone, should " \
                                                                     f"have lost messages:\n{out}"
    dropped = int(re.search(r"(\d+) dropped for slow clients", out).group(1))
    assert dropped == drops[1], out
    seen = [b["wingbeat"] for b in messages(events, "/flapwing/wingbeat")]
    assert len(seen) > 1000 and seen == list(range(seen[0], seen[0] + len(seen))), "the reading client lost wingbeats"
    idx = [b.wingbeat for b in beats.msgs()]
    assert idx == list(range(idx[0], idx[0] + len(idx))), "a gap in the wingbeats over DDS"
    assert "dropped samples 0 wingbeats 0 statuses 0" in out, out


def test_hil_lockstep_sensor_frames_reach_foxglove_at_simulated_time(node_ok, start_node, tmp_path):
    """`--hil udp --lockstep --foxglove` together: the sensor frames a board is answered with are
    on the WebSocket too, field for field, logged at the simulated time, not the wall clock."""
    from test_hil import PARAMS as DC_PARAMS, drive_board, free_udp_port, volts, wait_for_udp

    port = free_udp_port()
    n = FoxNode(start_node, "--name", "hilfox", "--params", DC_PARAMS, "--hil", f"udp://127.0.0.1:{port}",
                "--lockstep")
    board = wait_for_udp(port, n.proc)
    steps = tmp_path / "steps.json"
    steps.write_text(json.dumps([
        {"op": "watch", "topics": ["/hilfox/sensors"]},
        {"op": "until", "topic": "/hilfox/sensors", "count": 500, "s": 120},
    ]))
    # Its output to a file: a pipe nobody reads until the end would hold its exit.
    events_file = tmp_path / "events.json"
    with open(events_file, "w") as sink:
        client = subprocess.Popen(["node", str(FOX / "node_client.mjs"), "session", n.url, str(steps)], cwd=REPO,
                                  stdout=sink, stderr=subprocess.PIPE, text=True)
    # The board paces the wing until the client has seen enough (bounded by the ticks sent).
    answers = {}
    board.exchange(0, 0.0, drive_board.FLAG_ENABLE | drive_board.FLAG_RESTART)
    k = 0
    while client.poll() is None and k < 200_000:
        k += 1
        answers[k] = board.exchange(k, volts(k))
    _, err = client.communicate(timeout=60)
    n.finish()
    assert client.returncode == 0, err[-3000:]
    got = [e for e in json.loads(events_file.read_text().strip().splitlines()[-1])["events"]
           if e["kind"] == "message" and e["topic"] == "/hilfox/sensors"]
    compared = 0
    for e in got:
        m, t_log = e["msg"], int(e["log_time"])
        s = answers.get(int(m["tick"]))
        if s is None:  # the restart probes before the run
            continue
        compared += 1
        for f in ("seq", "time", "phi", "theta", "psi", "current", "lift", "torque", "status"):
            assert m[f] == s[f], (f, m, s)
        # Logged at the simulated time of its own tick (wall-clock log times are ~1.7e18 ns).
        stamp = int(m["header"]["stamp"]["sec"]) * 10**9 + int(m["header"]["stamp"]["nanosec"])
        assert t_log == stamp and abs(stamp - s["time"] * 1e9) < 1e3, (t_log, s["time"], m["header"])
    print(f"[hil + foxglove] {k} ticks driven, {len(got)} sensor frames over the WebSocket, {compared} compared")
    assert compared >= 400, (compared, len(got))
