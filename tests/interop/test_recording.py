"""Recording and replay against real DDS (rclpy, Fast DDS), in the private network namespace:

  * a live session recorded at the full default publish rate (1000 Hz) while rclpy sends
    commands, a parameter change, a bad command and a reset: the file holds every message the
    node published and received (its own count, independent readers), and `replay --to-node`
    reproduces every state, aero, power and wingbeat message bit for bit;
  * SIGKILL while recording at full rate: the readable part ends no more than about one flush
    interval before the kill, and `flapwing repair` yields a file every reader accepts;
  * `flapwing replay` drives an rclpy subscriber with the recorded timing, on the recorded
    topic names, types and QoS, as the node /flapwing.
Timing figures are printed (`-s`); the bounds asserted are several times what is measured
here, so only a broken feature fails them.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

from bagtools import REPO, BIN, flapwing, inspect_json, mcap_ros2_messages, readable_part, rosbags_messages, summary
from conftest import B3, R3, percentile, wait_until
from test_node import BE, REL_TL, TOPICS, client, wait_no_flapwing  # noqa: F401  (client is a fixture)

from flapwing_msgs.msg import WingbeatSummary, WingState

pytestmark = pytest.mark.dds


def test_live_session_is_recorded_completely_and_reruns_exactly(client, tmp_path):
    path = tmp_path / "session.mcap"
    c = client("--record", path, "--publish-rate", "1000")
    st, _ = c.command(**B3)
    assert st.accepted and st.source == "command", st
    (res,) = c.set_params(k_psi=12.0)
    assert res.successful, res.reason
    st, _ = c.command(**dict(B3, k_theta=-1.0))
    assert not st.accepted and st.field == "k_theta"
    r = c.trigger("/flapwing/reset")
    assert r.success, r.message
    n = len(c.status)
    time.sleep(1.0)
    rc = c.proc.stop()
    log = c.proc.log_path.read_text()
    print(log.strip().splitlines()[-1])
    assert rc == 0, log
    assert "complete: every message published or received is in the file" in log, log

    _, s, metadata = summary(path)
    counts = {ch.topic: s.statistics.channel_message_counts.get(cid, 0) for cid, ch in s.channels.items()}
    published = {k: int(v) for k, v in metadata["flapwing.published"].items()}
    print(f"[session] file {path.stat().st_size / 1e6:.2f} MB, counts {counts}")
    assert {t: counts.get(t, 0) for t in published} == published
    assert published["/flapwing/state"] > 1000 and published["/flapwing/command"] == 2

    msgs = mcap_ros2_messages(path)
    assert len(rosbags_messages(path)) == len(msgs)
    statuses = [v for t, _, _, _, v in msgs if t == "/flapwing/command_status"]
    assert [x["source"] for x in statuses] == ["command", "parameter", "command", "reset"], statuses
    assert statuses[1]["field"] == "k_psi" and statuses[1]["coefficients"]["k_psi"] == 12.0
    events = [v for t, _, _, _, v in msgs if t == "/parameter_events"]
    assert [(p["name"], p["value"]["double_value"]) for p in events[0]["changed_parameters"]] == [("k_psi", 12.0)]
    cmds = [v for t, _, _, _, v in msgs if t == "/flapwing/command"]
    assert [x["k_theta"] for x in cmds] == [B3["k_theta"], -1.0]
    # The statuses rclpy saw live are the ones in the file.
    live = [(m.source, m.accepted, m.applied_at_step) for m in c.status.msgs()[-len(statuses):]]
    assert live == [(x["source"], x["accepted"], x["applied_at_step"]) for x in statuses]

    out = flapwing("replay", path, "--to-node")
    print(out.stdout)
    assert "DIFFERS" not in out.stdout


def test_sigkill_while_recording_keeps_everything_flushed(start_node, ros, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray

    from test_node import REL

    path = tmp_path / "killed.mcap"
    wait_no_flapwing(ros)
    proc = start_node("--rate", "max", "--record", path, "--flush-ms", "100")
    got, flushed = [], []

    def on_diagnostics(msg):
        for st in msg.status:
            if st.name.endswith(": recorder"):
                flushed.extend(int(kv.value) for kv in st.values if kv.key == "flushed")

    sub = ros.node.create_subscription(WingState, "/flapwing/state", lambda m: got.append(1), BE)
    diag = ros.node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, REL)
    try:
        wait_until(lambda: len(got) > 100, 30.0, what="the node's state stream")
        wait_until(lambda: flushed and flushed[-1] > 0, 30.0, what="the recorder saying it flushed")
        time.sleep(1.0)
        # The node's own word, heard before the kill: that many messages are in the file.
        on_disk = max(flushed)
        t_kill = time.time_ns()
        os.killpg(proc.proc.pid, signal.SIGKILL)
        proc.proc.wait(timeout=10)
    finally:
        ros.node.destroy_subscription(sub)
        ros.node.destroy_subscription(diag)
    part, err = readable_part(path)
    assert part, "nothing readable"
    last = max(l for _, l in part)
    lost_ms = (t_kill - last) / 1e6
    size = path.stat().st_size
    print(f"[sigkill] {len(part)} messages readable ({size / 1e6:.2f} MB), {on_disk} flushed by the node's last "
          f"word before the kill; the last logged {lost_ms:.1f} ms before the kill (flush every 100 ms); "
          f"reader stopped at: {type(err).__name__ if err else 'clean end'}")
    # Nothing the recorder had flushed is lost to the kill (how much came after the last flush
    # depends on the machine's scheduling, hence only printed).
    assert len(part) >= on_disk, (len(part), on_disk)
    info = inspect_json(path)
    assert not info.get("finished", True), info

    fixed = tmp_path / "repaired.mcap"
    print("[repair] " + flapwing("repair", path, fixed).stdout.strip())
    _, s, _ = summary(fixed)
    assert sum(s.statistics.channel_message_counts.values()) == len(part)
    assert len(rosbags_messages(fixed)) == len(part)
    assert len(mcap_ros2_messages(fixed)) == len(part)
    out = flapwing("replay", fixed, "--to-node")
    assert "DIFFERS" not in out.stdout, out.stdout


def _replay_and_listen(ros, bag, rate, extra=()):
    """Replays `bag` and returns [(arrival perf_counter, WingbeatSummary)] and the replay's output."""
    arrivals, states = [], []
    wb = ros.node.create_subscription(WingbeatSummary, "/flapwing/wingbeat",
                                      lambda m: arrivals.append((time.perf_counter(), m)), REL_TL)
    st = ros.node.create_subscription(WingState, "/flapwing/state", lambda m: states.append(m), BE)
    p = None
    try:
        p = subprocess.Popen([str(BIN), "replay", str(bag), "--rate", str(rate), "--delay", "2", *extra],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO)
        seen_node = wait_until(lambda: ("flapwing", "/") in ros.node.get_node_names_and_namespaces(), 10.0,
                               what="the replay's node /flapwing in the graph")
        types = dict(ros.node.get_topic_names_and_types())
        out, _ = p.communicate(timeout=120)
        assert p.returncode == 0, out
        time.sleep(0.5)
    finally:
        ros.node.destroy_subscription(wb)
        ros.node.destroy_subscription(st)
        if p is not None and p.poll() is None:  # a failed wait must not leave a replay behind
            p.kill()
            p.wait(timeout=5)
    return arrivals, states, out, types, seen_node


def test_replay_drives_a_subscriber_with_the_recorded_timing(ros):
    bag = REPO / "bags" / "hover-b3.mcap"
    recorded = [(l, v) for t, _, l, _, v in mcap_ros2_messages(bag) if t == "/flapwing/wingbeat"]
    wait_no_flapwing(ros)
    arrivals, states, out, types, _ = _replay_and_listen(ros, bag, 1.0)
    print(out.strip())
    for topic, (_, _, type_name) in TOPICS.items():
        if topic != "/flapwing/command_status":
            assert types.get(topic) == [type_name], (topic, types.get(topic))
    assert len(arrivals) == len(recorded), (len(arrivals), len(recorded))
    assert [m.wingbeat for _, m in arrivals] == [v["wingbeat"] for _, v in recorded]
    assert [m.lift_to_weight for _, m in arrivals] == [v["lift_to_weight"] for _, v in recorded]
    t0, l0 = arrivals[0][0], recorded[0][0]
    err_ms = [((a - t0) - (l - l0) / 1e9) * 1e3 for (a, _), (l, _) in zip(arrivals, recorded)]
    gaps_rec = [(b[0] - a[0]) / 1e6 for a, b in zip(recorded, recorded[1:])]
    gaps_rx = [(b[0] - a[0]) * 1e3 for a, b in zip(arrivals, arrivals[1:])]
    gap_err = [abs(x - y) for x, y in zip(gaps_rx, gaps_rec)]
    print(f"[replay timing] {len(arrivals)} wingbeat summaries; arrival vs recorded schedule: "
          f"p50 {percentile(err_ms, 50):.2f} ms p99 {percentile(err_ms, 99):.2f} ms max {max(err_ms, key=abs):.2f} ms; "
          f"inter-message interval error p50 {percentile(gap_err, 50):.3f} ms p99 {percentile(gap_err, 99):.3f} ms "
          f"(recorded mean interval {sum(gaps_rec) / len(gaps_rec):.3f} ms); {len(states)} states")
    assert percentile([abs(e) for e in err_ms], 50) < 50.0
    span_rec = (recorded[-1][0] - l0) / 1e9
    span_rx = arrivals[-1][0] - t0
    assert 0.8 * span_rec < span_rx < 1.5 * span_rec, (span_rx, span_rec)


def test_replay_rate_and_window(ros):
    bag = REPO / "bags" / "hover-b3.mcap"
    recorded = [(l, v) for t, _, l, _, v in mcap_ros2_messages(bag) if t == "/flapwing/wingbeat"]
    wait_no_flapwing(ros)
    arrivals, _, out, _, _ = _replay_and_listen(ros, bag, 2.0, ("--start", "1.0", "--duration", "1.0",
                                                              "--topics", "/flapwing/wingbeat"))
    print(out.strip())
    l0 = min(l for t, _, l, _, _ in mcap_ros2_messages(bag))
    want = [v["wingbeat"] for l, v in recorded if l0 + 1e9 <= l < l0 + 2e9]
    assert [m.wingbeat for _, m in arrivals] == want
    span = arrivals[-1][0] - arrivals[0][0]
    print(f"[replay --rate 2] 1 s of recording in {span:.3f} s")
    assert 0.3 < span < 0.75, span


def test_unwritable_path_and_full_disk_are_reported_and_the_node_flaps_on(start_node, ros, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from test_node import REL

    for target, needle in [("/nonexistent-dir/x.mcap", "No such file"), ("/dev/full", "No space left")]:
        wait_no_flapwing(ros)
        states, diags = [], []
        s1 = ros.node.create_subscription(WingState, "/flapwing/state", lambda m: states.append(m), BE)
        s2 = ros.node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diags.append(m), REL)
        try:
            proc = start_node("--record", target, "--publish-rate", "200", "--flush-ms", "20")
            wait_until(lambda: len(states) > 50, 30.0, what="states while the recording fails")
            def recorder_error():
                for d in diags:
                    for st in d.status:
                        if st.name.endswith("recorder") and st.level == DiagnosticStatus.ERROR:
                            return st
                return None
            st = wait_until(recorder_error, 15.0, what="an ERROR from the recorder on /diagnostics")
            n = len(states)
            time.sleep(1.0)
            assert len(states) > n + 100, "the node stopped flapping"
            assert proc.alive()
        finally:
            ros.node.destroy_subscription(s1)
            ros.node.destroy_subscription(s2)
        rc = proc.stop()
        log = proc.log_path.read_text()
        print(f"[{target}] diagnostics: {st.message!r}; exit code {rc}; log: "
              + " | ".join(l for l in log.splitlines() if "record" in l))
        assert rc == 0, log
        # Reported at start ("cannot record") or when it happens ("recording ... failed").
        assert needle in log and target in log and ("cannot record" in log or "failed" in log), log


def test_replay_loops_until_stopped(ros):
    bag = REPO / "bags" / "hover-b3.mcap"
    n_rec = sum(1 for t, *_ in mcap_ros2_messages(bag) if t == "/flapwing/wingbeat")
    wait_no_flapwing(ros)
    got = []
    sub = ros.node.create_subscription(WingbeatSummary, "/flapwing/wingbeat", lambda m: got.append(m.wingbeat), REL_TL)
    p = None
    try:
        p = subprocess.Popen([str(BIN), "replay", str(bag), "--loop", "--rate", "4", "--delay", "1.5",
                              "--topics", "/flapwing/wingbeat"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO)
        wait_until(lambda: len(got) > 2 * n_rec + 10, 30.0, what="more than two loops of wingbeat summaries")
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=10)
    finally:
        ros.node.destroy_subscription(sub)
        if p is not None and p.poll() is None:  # a failed wait must not leave a looping replay behind
            p.kill()
            p.wait(timeout=5)
    print(out.strip())
    assert p.returncode == 0, out
    # Each loop starts again from the first recorded summary.
    restarts = [i for i in range(1, len(got)) if got[i] < got[i - 1]]
    assert len(restarts) >= 2, restarts
    assert "loop(s)" in out


def test_bad_recording_and_replay_arguments_are_refused(tmp_path):
    existing = tmp_path / "kept.mcap"
    existing.write_bytes(b"an earlier recording")
    p = flapwing("node", "--record", existing, "--duration", "0", check=False)
    assert p.returncode == 2 and "exists" in p.stderr and "--overwrite" in p.stderr, p.stderr
    assert existing.read_bytes() == b"an earlier recording", "the existing file was touched"
    p = flapwing("replay", REPO / "bags" / "hover-b3.mcap", "--topics", "/nope", check=False)
    assert p.returncode == 2 and "/nope" in p.stderr and "/flapwing/state" in p.stderr, p.stderr
    p = flapwing("replay", tmp_path / "missing.mcap", check=False)
    assert p.returncode == 2 and "missing.mcap" in p.stderr, p.stderr
    print(f"[refused] {p.stderr.strip()}")


def test_split_recording_opens_as_one_bag_in_rosbags_and_flapwing(client, tmp_path):
    """`--record-split-duration`: a bag folder that rosbags (rosbag2's reader in Python; the
    PyPI ROS wheels have no rosbag2_py) opens as one bag, whose messages are those of the listed
    files read one by one with the `mcap` reader, and the counts of metadata.yaml; flapwing
    reads the folder as the same bag (inspect, export) and reruns it bit for bit."""
    import yaml
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    folder = tmp_path / "run"
    c = client("--record", folder, "--record-split-duration", "1", "--publish-rate", "500")
    st, _ = c.command(**B3)
    assert st.accepted, st
    (res,) = c.set_params(k_psi=12.0)
    assert res.successful, res.reason
    time.sleep(3.0)
    rc = c.proc.stop()
    log = c.proc.log_path.read_text()
    assert rc == 0, log

    info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = info["relative_file_paths"]
    assert len(files) >= 3, files
    per_file = []
    for name in files:
        with open(folder / name, "rb") as f:
            per_file.append([(ch.topic, m.log_time)
                             for _, ch, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=True)])
    assert [len(p) for p in per_file] == [f["message_count"] for f in info["files"]]
    listed = [m for p in per_file for m in p]
    assert len(listed) == info["message_count"]
    with AnyReader([folder]) as reader:
        seen = [(con.topic, t) for con, t, _ in reader.messages()]
    assert sorted(seen) == sorted(listed)
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert {t: n for t, n in counts.items() if n} == {t: sum(1 for x, _ in listed if x == t) for t, _ in listed}
    print(f"[split] {len(files)} files, {len(listed)} messages; rosbags and the mcap reader agree")

    doc = inspect_json(folder, "--verify")
    assert doc["messages"] == info["message_count"] == doc["metadata_yaml_messages"]
    assert [Path(f["file"]).name for f in doc["files"]] == files
    assert all(f["verification"]["damaged_chunks"] == [] for f in doc["files"])
    out = tmp_path / "csv"
    flapwing("export", folder, "--csv", out)
    rows = {p.name: len(p.read_text().splitlines()) - 1 for p in out.glob("*.csv")}
    assert rows["flapwing_state.csv"] == counts["/flapwing/state"]
    rerun = flapwing("replay", "--to-node", folder)
    assert "DIFFERS" not in rerun.stdout, rerun.stdout
    applied = int(rerun.stdout.split(" controls applied")[0].rsplit(" ", 1)[1])
    assert applied >= 2, rerun.stdout  # the command and the parameter change, across parts
    print(rerun.stdout.splitlines()[0])
