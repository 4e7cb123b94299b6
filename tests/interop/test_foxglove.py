"""Foxglove's own decoders (what Foxglove Studio uses: @mcap/core, @foxglove/rosmsg and
@foxglove/rosmsg2-serialization, run by tests/foxglove/run.sh under Node.js) read every message
of the sample recordings, and a fresh `flapwing simulate --mcap` file, with the right values:

  * tests/foxglove/decode_bags.mjs checks the file itself (ros2 profile, cdr/ros2msg, every
    schema parses, every message decodes using its whole payload, indexed == streamed, counts ==
    statistics == flapwing.published) and dumps every decoded message as JSON lines;
  * here the dump is compared, message by message and value by value, with what the Python
    `mcap_ros2` decoder gives for the same messages: topic, schema, log and publish time, and
    every field; floats exactly (NaN equals NaN, -0.0 differs from 0.0);
  * a crashed copy (cut mid-chunk) is streamed and yields exactly the messages that the Python
    streaming reader recovers.

No DDS. Node and the npm packages are installed BEFORE the interop tests run in their
loopback-only namespace (scripts/test.sh runs `tests/foxglove/run.sh --install-only`); here
run.sh finds node_modules in place and needs no network. Skipped, with the reason, only if
Node.js is absent and cannot be installed.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import time

import pytest

from bagtools import REPO, flapwing, mcap_ros2_messages, readable_part, same

RUN = REPO / "tests" / "foxglove" / "run.sh"
BAGS = sorted((REPO / "bags").glob("*.mcap"))
SPECIAL = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf, "-0": -0.0}


def _run(*args, timeout=300):
    return subprocess.run([str(RUN), *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=REPO)


@pytest.fixture(scope="module")
def foxglove():
    """run.sh, once node and the pinned npm packages are in place (installing them if it can)."""
    p = _run("--install-only", timeout=600)
    if p.returncode == 3 and shutil.which("node") is None:
        pytest.skip(f"Node.js is absent and could not be installed: {p.stderr.strip()}")
    assert p.returncode == 0, (
        f"tests/foxglove/run.sh --install-only exited {p.returncode} (node: {shutil.which('node')}); "
        f"outside a network namespace it installs the npm packages:\n{p.stdout}\n{p.stderr}")
    return RUN


def foxglove_dump(path, tmp_path):
    out = tmp_path / f"{path.stem}.foxglove.jsonl"
    t0 = time.monotonic()
    p = _run("--dump", out, path)
    took = time.monotonic() - t0
    assert p.returncode == 0, f"Foxglove's decoders refused {path.name} (exit {p.returncode}):\n{p.stdout}\n{p.stderr}"
    print(f"\n[foxglove] {p.stdout.strip()} (run.sh {took:.2f} s)")
    with open(out) as f:
        return [json.loads(line) for line in f]


def revive(fx, like):
    """A value of the Foxglove dump back in Python's types, guided by mcap_ros2's value `like`:
    int64/uint64 (BigInt, dumped as decimal strings) -> int, "NaN"/"Infinity"/"-Infinity"/"-0"
    -> float, JSON numbers of float fields -> float. Anything of another kind is left as it is,
    so that `same` reports it."""
    if isinstance(like, dict) and isinstance(fx, dict):
        return {k: revive(v, like[k]) if k in like else v for k, v in fx.items()}
    if isinstance(like, list) and isinstance(fx, list) and len(like) == len(fx):
        return [revive(v, w) for v, w in zip(fx, like)]
    if isinstance(like, bool):
        return fx
    if isinstance(like, int):
        return int(fx) if isinstance(fx, str) and re.fullmatch(r"-?[0-9]+", fx) else fx
    if isinstance(like, float):
        if isinstance(fx, str) and fx in SPECIAL:
            return SPECIAL[fx]
        if isinstance(fx, (int, float)) and not isinstance(fx, bool):
            return float(fx)
    return fx


def differences(a, b, where=""):
    """Paths at which two plain values differ (same's notion of equality), for the message."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                yield f"{where}.{k}: {'missing in Foxglove' if k not in b else 'only in Foxglove'}"
            else:
                yield from differences(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, f"{where}[{i}]")
    elif not same(a, b):
        yield f"{where}: mcap_ros2 {a!r} ({type(a).__name__}), Foxglove {b!r} ({type(b).__name__})"


def compare(path, dump):
    """Foxglove's dump (log-time order, ties in file order) against mcap_ros2 (file order)."""
    t0 = time.monotonic()
    ours = mcap_ros2_messages(path)
    py_s = time.monotonic() - t0
    ours = sorted(ours, key=lambda m: m[2])  # stable: ties stay in file order, as in @mcap/core
    assert len(dump) == len(ours), f"{path.name}: Foxglove decoded {len(dump)} messages, mcap_ros2 {len(ours)}"
    bad, fields = [], 0
    for i, (row, (topic, schema, log_time, publish_time, value)) in enumerate(zip(dump, ours)):
        head = (row["topic"], row["schema"], int(row["log_time"]), int(row["publish_time"]))
        if head != (topic, schema, log_time, publish_time):
            bad.append(f"message {i}: Foxglove {head}, mcap_ros2 {(topic, schema, log_time, publish_time)}")
        else:
            theirs = revive(row["value"], value)
            if not same(value, theirs):
                diffs = list(differences(value, theirs))
                bad.append(f"message {i} {topic} log_time {log_time}: " + "; ".join(diffs[:5])
                           + (f" (+{len(diffs) - 5} more)" if len(diffs) > 5 else ""))
        fields += count_leaves(value)
        if len(bad) >= 10:
            break
    assert not bad, f"{path.name}: Foxglove and mcap_ros2 disagree:\n  " + "\n  ".join(bad)
    print(f"[foxglove] {path.name}: {len(dump)} messages, {fields} values equal to mcap_ros2's "
          f"(mcap_ros2 decode {py_s:.2f} s)")
    return fields


def count_leaves(x):
    if isinstance(x, dict):
        return sum(count_leaves(v) for v in x.values())
    if isinstance(x, list):
        return sum(count_leaves(v) for v in x)
    return 1


def test_the_dump_keeps_what_json_cannot_hold():
    """The comparison's own conversions: BigInt strings, the special floats, -0.0, typed arrays."""
    like = {"u": 2**64 - 1, "f": [1.0, 0.0, 0.0, 0.0, 0.0, 2.5], "b": [0, 255], "s": "NaN", "t": True}
    fx = {"u": "18446744073709551615", "f": [1, "NaN", "Infinity", "-Infinity", "-0", 2.5], "b": [0, 255], "s": "NaN", "t": True}
    got = revive(fx, like)
    assert got["u"] == 2**64 - 1 and got["s"] == "NaN" and got["t"] is True
    assert math.isnan(got["f"][1]) and got["f"][2] == math.inf and got["f"][3] == -math.inf
    assert math.copysign(1.0, got["f"][4]) == -1.0 and isinstance(got["f"][0], float)
    assert not same(0.0, got["f"][4]) and same(math.nan, got["f"][1])
    assert not same({"x": 1}, revive({"x": "1.5"}, {"x": 1}))  # a non-integer string is no int


@pytest.mark.parametrize("bag", BAGS, ids=[b.name for b in BAGS])
def test_foxglove_decodes_every_message_as_mcap_ros2_does(bag, foxglove, tmp_path):
    compare(bag, foxglove_dump(bag, tmp_path))


def test_foxglove_decodes_a_fresh_simulate_recording(foxglove, tmp_path):
    """The golden files may lag the code: a file the current binary writes."""
    path = tmp_path / "fresh-r3.mcap"
    flapwing("simulate", "--beats", "4", "--eval-beats", "2", "--mcap", path)
    compare(path, foxglove_dump(path, tmp_path))


def test_foxglove_streams_a_crashed_recording(foxglove, tmp_path):
    """Cut mid-file (a crash): Foxglove falls back to streaming and recovers exactly the messages
    of the complete chunks, the same ones the Python streaming reader recovers."""
    src = REPO / "bags" / "live-tuning.mcap"
    data = src.read_bytes()
    cut = tmp_path / "crashed.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    want, err = readable_part(cut)
    assert err is not None and 0 < len(want) < 7709, (len(want), err)
    out = tmp_path / "crashed.jsonl"
    p = _run("--dump", out, cut)
    assert p.returncode == 0, f"exit {p.returncode}:\n{p.stdout}\n{p.stderr}"
    assert "streamed, not indexed" in p.stdout and "unfinished: no footer" in p.stdout, p.stdout
    print(f"\n[foxglove] {p.stdout.strip()}")
    got = [(r["topic"], int(r["log_time"])) for r in map(json.loads, out.read_text().splitlines())]
    assert got == want


def _small_file(path, *, profile="ros2", schema_text="float64 x\nint64 y\n", schema_encoding="ros2msg",
                message_encoding="cdr", payload=None):
    """One-schema, one-channel, two-message file written by the Python `mcap` writer."""
    import struct

    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile=profile, library="test_foxglove")
        sid = w.register_schema(name="test_msgs/msg/Pair", encoding=schema_encoding, data=schema_text.encode())
        cid = w.register_channel(topic="/pair", message_encoding=message_encoding, schema_id=sid)
        for i, (x, y) in enumerate([(1.5, -(2**63)), (math.nan, 2**62)]):
            data = payload if payload is not None else b"\x00\x01\x00\x00" + struct.pack("<dq", x, y)
            w.add_message(channel_id=cid, log_time=10 + i, publish_time=10 + i, sequence=i, data=data)
        w.finish()


@pytest.mark.parametrize("case, kwargs, error", [
    ("good", {}, None),
    ("no-profile", dict(profile=""), 'header profile is "", not "ros2"'),
    ("json-messages", dict(message_encoding="json"), 'message encoding "json", not "cdr"'),
    ("ros1-schema", dict(schema_encoding="ros1msg"), 'encoding "ros1msg", not "ros2msg"'),
    ("schema-too-short", dict(schema_text="float64 x\n"), "decoder used 12 of 20 bytes"),
    ("schema-too-long", dict(schema_text="float64 x\nint64 y\nint32 z\n"), "MessageReader failed"),
    ("big-endian", dict(payload=b"\x00\x00\x00\x00" + bytes(16)), "not little-endian CDR"),
])
def test_the_foxglove_check_refuses_bad_files(case, kwargs, error, foxglove, tmp_path):
    """decode_bags.mjs fails, naming the problem, on what a ROS 2 reader would get wrong."""
    path = tmp_path / f"{case}.mcap"
    _small_file(path, **kwargs)
    out = tmp_path / f"{case}.jsonl"
    p = _run("--dump", out, path)
    if error is None:
        assert p.returncode == 0, p.stderr
        rows = [json.loads(line) for line in out.read_text().splitlines()]
        assert [r["value"] for r in rows] == [{"x": 1.5, "y": str(-(2**63))}, {"x": "NaN", "y": str(2**62)}]
    else:
        assert p.returncode == 1 and error in p.stderr, (p.returncode, p.stdout, p.stderr)
