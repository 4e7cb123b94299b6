"""Reading MCAP recordings with the independent readers ROS users have (no DDS here):
the `mcap` + `mcap-ros2-support` decoder, `rosbags`, and rclpy's own typesupport on the raw
payloads. Shared by test_bag_files.py and test_recording.py. The `mcap` readers check every CRC
(`validate_crcs=True`): a damaged file is an error here, never data."""

from __future__ import annotations

import array
import dataclasses
import io
import json
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = REPO / "target" / "release" / "flapwing"


def flapwing(*args, check=True, timeout=300):
    """Runs the flapwing binary; returns the CompletedProcess (text)."""
    p = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=REPO)
    if check and p.returncode != 0:
        raise AssertionError(f"flapwing {' '.join(map(str, args))} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


def plain(x):
    """Any reader's message (rclpy, mcap_ros2 dynamic class, rosbags dataclass) as plain dicts,
    lists and scalars, so that the three can be compared value for value."""
    if hasattr(x, "get_fields_and_field_types"):  # rclpy
        out = {}
        for k, t in x.get_fields_and_field_types().items():
            v = getattr(x, k)
            # rclpy gives a `byte` field as a one-byte bytes object, the others an int.
            out[k] = v[0] if t == "octet" and isinstance(v, bytes) and len(v) == 1 else plain(v)
        return out
    if dataclasses.is_dataclass(x) and not isinstance(x, type):  # rosbags
        # rosbags lists __msgtype__ and the constants (upper case) as fields too.
        return {f.name: plain(getattr(x, f.name)) for f in dataclasses.fields(x)
                if not f.name.startswith("__") and not f.name.isupper()}
    slots = getattr(type(x), "__slots__", None)
    if slots and type(x).__module__.startswith("mcap_ros2"):  # mcap_ros2 dynamic class
        return {k: plain(getattr(x, k)) for k in slots}
    if isinstance(x, (bytes, bytearray)):
        return list(x)
    if isinstance(x, (list, tuple, array.array)):
        return [plain(v) for v in x]
    if hasattr(x, "tolist"):  # numpy
        return plain(x.tolist())
    if isinstance(x, bool):
        return x
    if isinstance(x, int):
        return x
    return x


def mcap_ros2_messages(path):
    """[(topic, schema name, log_time, publish_time, plain value)] in file order, decoded by
    mcap_ros2 from the schema text in the file."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = []
    with open(path, "rb") as f:
        r = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in r.iter_decoded_messages(log_time_order=False):
            out.append((channel.topic, schema.name, message.log_time, message.publish_time, plain(decoded)))
    return out


def summary(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        r = make_reader(f, validate_crcs=True)
        return r.get_header(), r.get_summary(), {m.name: dict(m.metadata) for m in r.iter_metadata()}


def rosbags_messages(path):
    """[(topic, msgtype, log_time, plain value)] in file order (rosbags' typestore is built from
    the schema text in the file)."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([Path(path)]) as reader:
        for con, t, raw in reader.messages():
            out.append((con.topic, con.msgtype, t, plain(reader.deserialize(raw, con.msgtype))))
    return out


def raw_messages(path):
    """[(topic, schema name, raw CDR)] in file order, no decoding."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return [(c.topic, s.name, m.data)
                for s, c, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=False)]


def rclpy_decode(schema_name, data):
    """rclpy's typesupport on a raw payload (schema name pkg/msg/Type)."""
    import importlib

    from rclpy.serialization import deserialize_message

    pkg, _, name = schema_name.split("/")
    cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    return plain(deserialize_message(data, cls))


def same(a, b) -> bool:
    """Value equality where NaN equals NaN and -0.0 differs from 0.0 (bit-level intent)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def readable_part(path):
    """What a streaming reader recovers from a crashed file: (messages, error or None)."""
    from mcap.stream_reader import StreamReader
    from mcap.reader import NonSeekingReader

    msgs, err = [], None
    with open(path, "rb") as f:
        try:
            reader = NonSeekingReader(f, validate_crcs=True)
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                msgs.append((channel.topic, message.log_time))
        except Exception as exc:  # the end of a crashed file
            err = exc
    return msgs, err


def inspect_json(path, *flags):
    return json.loads(flapwing("inspect", "--json", *flags, path).stdout)

