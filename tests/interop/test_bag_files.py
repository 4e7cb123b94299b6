"""Every MCAP file the project writes, read by the readers ROS users already have (no DDS):

  * the sample recordings in bags/ (two from `flapwing node --record`, one from
    `flapwing simulate --mcap`) and a fresh `simulate --mcap` file;
  * the Python `mcap` + `mcap-ros2-support` decoder and `rosbags` decode every message from the
    schema text in the file, and agree value for value;
  * rclpy's own typesupport deserialises the raw payloads to the same values;
  * node recordings hold exactly the counts the node reported (its `flapwing.published` record);
  * a crashed file (cut mid-chunk) is unreadable to `make_reader` and rosbags, and `flapwing
    repair` makes it readable to all of them;
  * `flapwing inspect` and `flapwing export` agree with the Python readers;
  * a file with a damaged chunk is refused by the Python reader (CRC check) and by `flapwing
    export`; `export --skip-damaged` gives every message of the other chunks, value for value.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from bagtools import (REPO, flapwing, inspect_json, mcap_ros2_messages, raw_messages, rclpy_decode,
                      readable_part, rosbags_messages, same, summary)

BAGS = sorted((REPO / "bags").glob("*.mcap"))
NODE_BAGS = [b for b in BAGS if not b.name.startswith("simulate")]


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("sim") / "r3.mcap"
    flapwing("simulate", "--beats", "6", "--eval-beats", "2", "--mcap", path)
    return path


def files(sim_bag):
    return BAGS + [sim_bag]


def test_the_sample_recordings_are_there():
    names = {b.name for b in BAGS}
    assert {"hover-b3.mcap", "live-tuning.mcap", "simulate-b3.mcap"} <= names, names
    total = sum(b.stat().st_size for b in BAGS)
    print(f"[bags] {len(BAGS)} files, {total / 1e6:.2f} MB")
    assert total < 5e6


@pytest.mark.parametrize("which", ["hover-b3", "live-tuning", "simulate-b3", "fresh-simulate"])
def test_readers_agree_on_every_message(which, sim_bag):
    path = sim_bag if which == "fresh-simulate" else REPO / "bags" / f"{which}.mcap"
    header, s, metadata = summary(path)
    assert header.profile == "ros2"
    for sch in s.schemas.values():
        assert sch.encoding == "ros2msg" and "/msg/" in sch.name, sch
    for ch in s.channels.values():
        assert ch.message_encoding == "cdr"
        assert ch.metadata["offered_qos_profiles"].startswith("- history: 1\n"), ch.metadata
    n = sum(s.statistics.channel_message_counts.values())

    a = mcap_ros2_messages(path)
    b = rosbags_messages(path)
    raw = raw_messages(path)
    assert len(a) == len(b) == len(raw) == n, (len(a), len(b), len(raw), n)
    # Same order (file order), same values.
    for (ta, sa, la, _, va), (tb, mb, lb, vb), (tr, sr, data) in zip(a, b, raw):
        assert ta == tb == tr and la == lb and sa == sr
        assert same(va, vb), f"{ta}: mcap_ros2 {str(va)[:300]} != rosbags {str(vb)[:300]}"
    # rclpy on the raw bytes: every type, the first and last 50 messages of each topic.
    by_topic = {}
    for i, (t, _, _) in enumerate(raw):
        by_topic.setdefault(t, []).append(i)
    checked = 0
    for t, idx in by_topic.items():
        for i in idx[:50] + idx[-50:]:
            assert same(rclpy_decode(raw[i][1], raw[i][2]), a[i][4]), f"{t} message {i}"
            checked += 1
    print(f"[{which}] {n} messages on {len(by_topic)} topics: mcap_ros2 == rosbags on all, rclpy on {checked}")

    # Values that must hold, whoever decodes them.
    states = [v for t, s_, _, _, v in a if s_ == "flapwing_msgs/msg/WingState"]
    assert states and all(math.isfinite(v["stroke"]) and math.isfinite(v["rotation"]) for v in states)
    steps = [v["step"] for v in states]
    assert steps == sorted(steps)
    beats = [v for t, s_, _, _, v in a if s_ == "flapwing_msgs/msg/WingbeatSummary"]
    assert beats and all(v["pattern"] and 0.0 < v["lift_to_weight"] < 10.0 for v in beats)

    md = metadata["flapwing"]
    assert md["software"] == "flapwing" and md["version"]
    assert "ros__parameters" in md["parameters_yaml"]
    if which in ("hover-b3", "live-tuning"):
        # The node's own count per topic, written at its exit, equals the file's.
        published = metadata["flapwing.published"]
        counts = {ch.topic: s.statistics.channel_message_counts.get(cid, 0) for cid, ch in s.channels.items()}
        for topic, want in published.items():
            assert counts.get(topic, 0) == int(want), f"{topic}: {counts.get(topic, 0)} in the file, node said {want}"


def test_live_tuning_holds_commands_parameters_and_statuses():
    a = mcap_ros2_messages(REPO / "bags" / "live-tuning.mcap")
    cmds = [v for t, _, _, _, v in a if t == "/flapwing/command"]
    statuses = [v for t, _, _, _, v in a if t == "/flapwing/command_status"]
    events = [v for t, _, _, _, v in a if t == "/parameter_events"]
    assert len(cmds) >= 6, cmds
    assert any(c["k_theta"] < 0 for c in cmds), "the bad command is recorded too"
    sources = [s["source"] for s in statuses]
    assert sources.count("command") == len(cmds)
    assert "parameter" in sources and "reset" in sources, sources
    bad = [s for s in statuses if s["source"] == "command" and not s["accepted"]]
    assert len(bad) == 1 and bad[0]["field"] == "k_theta", bad
    assert events and events[0]["changed_parameters"][0]["name"] == "k_theta"
    assert events[0]["changed_parameters"][0]["value"]["double_value"] == 1500.0
    # Received messages: logged when received, after they were sent.
    recv = [(l, p) for t, _, l, p, _ in a if t in ("/flapwing/command", "/parameter_events")]
    assert all(l >= p for l, p in recv), recv


def test_repair_makes_a_crashed_file_readable_everywhere(tmp_path):
    from mcap.reader import make_reader

    src = REPO / "bags" / "live-tuning.mcap"
    data = src.read_bytes()
    cut = tmp_path / "crashed.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    part, err = readable_part(cut)
    assert err is not None and 0 < len(part) < len(raw_messages(src))
    with pytest.raises(Exception):
        with open(cut, "rb") as f:
            list(make_reader(f).iter_messages())
    with pytest.raises(Exception):
        rosbags_messages(cut)
    info = inspect_json(cut)
    print(f"[crashed] inspect: {({k: info[k] for k in info if k not in ('topics', 'metadata')})}")

    fixed = tmp_path / "repaired.mcap"
    out = flapwing("repair", cut, fixed).stdout
    print(f"[repair] {out.strip()}")
    _, s, metadata = summary(fixed)
    assert sum(s.statistics.channel_message_counts.values()) == len(part)
    assert len(rosbags_messages(fixed)) == len(part)
    assert len(mcap_ros2_messages(fixed)) == len(part)
    assert "flapwing" in metadata
    # Same messages, same times.
    assert [(t, l) for t, _, l, _, _ in mcap_ros2_messages(fixed)] == part


def test_inspect_counts_match_the_python_summary():
    for path in BAGS:
        _, s, _ = summary(path)
        info = inspect_json(path)
        want = {ch.topic: s.statistics.channel_message_counts.get(cid, 0) for cid, ch in s.channels.items()}
        got = {t["name"]: t["messages"] for t in info["topics"]}
        assert got == want, (path.name, got, want)


def test_export_csv_matches_decoded_values(tmp_path):
    path = REPO / "bags" / "hover-b3.mcap"
    out = tmp_path / "csv"
    flapwing("export", path, "--csv", out)
    a = mcap_ros2_messages(path)
    states = [(l, v) for t, _, l, _, v in a if t == "/flapwing/state"]
    with open(out / "flapwing_state.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(states)
    for row, (log, v) in zip(rows, states):
        assert int(row["log_time_ns"]) == log
        assert float(row["stroke"]) == v["stroke"] and float(row["angular_velocity.z"]) == v["angular_velocity"]["z"]
        assert int(row["step"]) == v["step"]
    print(f"[export] {len(rows)} rows of /flapwing/state equal the decoded values; files: "
          f"{sorted(p.name for p in out.iterdir())}")


def test_a_damaged_chunk_is_refused_here_and_by_python_and_skipped_only_when_asked(tmp_path):
    from mcap.stream_reader import CRCValidationError

    src = REPO / "bags" / "hover-b3.mcap"
    data = bytearray(src.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = bytes((b ^ (i * 37 | 1)) & 0xFF for i, b in enumerate(data[mid:mid + 64]))
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(CRCValidationError):
        mcap_ros2_messages(bad)
    p = flapwing("export", bad, "--csv", tmp_path / "stop", check=False)
    assert p.returncode == 1 and "damaged chunk at byte" in p.stderr, p.stderr
    assert not (tmp_path / "stop").exists()
    v = flapwing("inspect", "--verify", "--json", bad, check=False)
    assert v.returncode == 1
    [chunk] = json.loads(v.stdout)["verification"]["damaged_chunks"]

    out = tmp_path / "csv"
    p = flapwing("export", bad, "--csv", out, "--skip-damaged")
    assert f"skipped damaged chunk at byte {chunk['offset']} " in p.stderr, p.stderr
    whole = mcap_ros2_messages(src)
    inside = [m for m in whole if chunk["start_ns"] <= m[2] <= chunk["end_ns"]]
    assert len(inside) >= chunk["messages"]
    states = {l: v for t, _, l, _, v in whole if t == "/flapwing/state"}
    with open(out / "flapwing_state.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    n = 0
    for path in out.iterdir():
        with open(path, newline="") as f:
            n += sum(1 for _ in csv.DictReader(f))
    assert n == len(whole) - chunk["messages"], (n, len(whole), chunk)
    for row in rows:
        v = states[int(row["log_time_ns"])]
        assert float(row["stroke"]) == v["stroke"] and int(row["step"]) == v["step"]
    print(f"[damage] chunk at byte {chunk['offset']} ({chunk['messages']} messages) refused by Python and "
          f"flapwing; --skip-damaged exported the other {n} messages")
