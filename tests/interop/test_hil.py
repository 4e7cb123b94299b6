"""Hardware in the loop against the real `flapwing node` (docs/hil.md): a board emulated here
drives the hummingbird's DC motor over each link (UDP, a pseudo-terminal as the serial line,
ROS 2 from rclpy), in lockstep and on the wall clock; the node's recording of a HIL run is
rerun bit for bit by `flapwing replay --to-node`.

Starts DDS: runs only inside the private loopback-only network namespace (scripts/test-
interop.sh). Every wait is bounded by what arrives; nothing asserts on speed.
"""

from __future__ import annotations

import json
import os
import re
import struct
import subprocess
import sys
import termios
import threading
import time
import tty
import zlib
from pathlib import Path

import pytest

from conftest import DEFAULT_BIN, REPO, qos, wait_until


from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from flapwing_msgs.msg import CommandStatus, DriveSample, SensorFrame
from rosgraph_msgs.msg import Clock

sys.path.insert(0, str(REPO / "examples"))
import drive_board  # noqa: E402  (the stdlib board: its frame code is what is tested here)

pytestmark = pytest.mark.dds

# Not /flapwing: a node's endpoints stay in the DDS graph for a while after it exits, and
# test_node.py counts the publishers of /flapwing/state.
NAME = "hil"

PARAMS = REPO / "params" / "hummingbird-dc.yaml"
BIN = os.environ.get("FLAPWING_BIN", str(DEFAULT_BIN))
BE1 = qos(False, 1)
BE = qos(False, 1000)
REL_TL = qos(True, 1000, latched=True)
REL = qos(True, 1000)


@pytest.fixture(scope="module", autouse=True)
def graph_left_clean(ros):
    """After the module: the HIL nodes gone from the graph (bounded) before other tests run."""
    yield
    t0 = time.monotonic()
    while (NAME, "/") in ros.node.get_node_names_and_namespaces() and time.monotonic() - t0 < 30:
        time.sleep(0.1)


def free_udp_port() -> int:
    import socket

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def volts(k: int) -> float:
    import math

    return 9.0 * math.sin(2 * math.pi * 34.0 * k / 1000.0)


def lockstep_run(board: drive_board.Board, ticks: int) -> list[bytes]:
    """Restart, then `ticks` ticks of a 9 V sine; the sensor frames' bytes, in order. The board's
    seq starts again at 0: how many tries the node's start took must not change the frames."""
    board.seq = 0
    out = [board.exchange(0, 0.0, drive_board.FLAG_ENABLE | drive_board.FLAG_RESTART)]
    out += [board.exchange(k, volts(k)) for k in range(1, ticks)]
    return [struct.pack("<IQdddddddI", *(s[n] for n in (
        "seq", "tick", "time", "phi", "theta", "psi", "current", "lift", "torque", "status"))) for s in out]


def wait_for_udp(port: int, node, timeout=60.0):
    """The node binds before it starts DDS; wait until a restart frame is answered."""
    board = drive_board.Board(("127.0.0.1", port), timeout=0.2)

    def answered():
        assert node.alive(), node.log_tail()
        try:
            board.exchange(0, 0.0, drive_board.FLAG_ENABLE | drive_board.FLAG_RESTART, tries=1)
            return True
        except SystemExit:
            return False

    wait_until(answered, timeout, what="the node's HIL link to answer")
    return board


def rerun(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([BIN, "replay", "--to-node", str(path)], capture_output=True, text=True, timeout=600)


def assert_rerun_identical(path: Path):
    p = rerun(path)
    print(p.stdout)
    assert p.returncode == 0, p.stdout + p.stderr
    assert re.search(r"flapwing_msgs/SensorFrame\s+(\d+) recorded\s+\1 compared\s+\1 identical", p.stdout), p.stdout


def test_udp_lockstep_is_deterministic_across_runs_and_reruns_bit_for_bit(start_node, tmp_path):
    runs = []
    for i in range(2):
        port = free_udp_port()
        record = tmp_path / f"lockstep{i}.mcap"
        node = start_node("--name", NAME, "--params", PARAMS, "--hil", f"udp://127.0.0.1:{port}", "--lockstep",
                          "--record", record, duration=120)
        board = wait_for_udp(port, node)
        runs.append(lockstep_run(board, 2000))
        assert node.stop() == 0, node.log_tail()
        log = node.log_path.read_text()
        assert "complete: every message published or received is in the file" in log, log[-2000:]
        assert_rerun_identical(record)
    assert runs[0] == runs[1], "two runs with the same frames gave different sensor frames"
    # A 9 V sine at 34 Hz moves the stroke: the encoder sees it.
    phis = [struct.unpack_from("<d", b, 20)[0] for b in runs[0]]
    assert max(phis) - min(phis) > 0.5


def test_wall_clock_watchdog_trips_reports_and_resumes(ros, start_node, tmp_path):
    port = free_udp_port()
    record = tmp_path / "wall.mcap"
    statuses, diags = [], []
    lock = threading.Lock()
    subs = [
        ros.node.create_subscription(CommandStatus, "/hil/command_status",
                                     lambda m: (lock.acquire(), statuses.append(m), lock.release()), REL_TL),
        ros.node.create_subscription(DiagnosticArray, "/diagnostics",
                                     lambda m: (lock.acquire(), diags.append(m), lock.release()), REL),
    ]
    try:
        node = start_node("--name", NAME, "--params", PARAMS, "--hil", f"udp://127.0.0.1:{port}", "--watchdog-ms", "20",
                          "--record", record, duration=120)
        import socket

        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        wing = ("127.0.0.1", port)
        bits = set()

        def drive(seconds):
            t0 = time.monotonic()
            seq = 0
            while time.monotonic() - t0 < seconds:
                seq += 1
                s.sendto(drive_board.drive_frame(seq, 0, volts(seq)), wing)
                time.sleep(0.001)
                while True:
                    try:
                        f = drive_board.sensor_frame(s.recvfrom(128)[0])
                    except BlockingIOError:
                        break
                    if f:
                        bits.add(f["status"])

        # Frames until the node answers, then quiet until the watchdog trips.
        wait_until(lambda: (drive(0.05), any(b == 0 for b in bits))[1], 60, what="sensor frames")
        drive(0.5)

        def events():
            with lock:
                return [m.field for m in statuses if m.source == "hil"]

        wait_until(lambda: "watchdog" in events(), 60, what="the watchdog on ~/command_status")
        with lock:
            trip = next(m for m in statuses if m.source == "hil" and m.field == "watchdog")
        assert not trip.accepted and "safe state" in trip.reason

        def hil_error():
            with lock:
                return any(st.level == DiagnosticStatus.ERROR and st.name.endswith("hil link")
                           for d in diags for st in d.status)

        wait_until(hil_error, 60, what="/diagnostics ERROR for the hil link")
        drive(0.3)
        wait_until(lambda: "resumed" in events(), 60, what="resumed on ~/command_status")
        assert node.stop() == 0, node.log_tail()
    finally:
        for sub in subs:
            ros.node.destroy_subscription(sub)
    assert 1 in {b & 1 for b in bits}
    assert_rerun_identical(record)


@pytest.mark.parametrize("mode", ["wall", "lockstep"])
def test_split_recording_of_a_hil_run_is_complete_and_reruns_bit_for_bit(start_node, tmp_path, mode):
    """`--record` split by `--record-split-duration` while a board drives the node over UDP: a
    folder whose files (as metadata.yaml lists them, each read alone) hold every drive and sensor
    frame the node counted, spread over the parts; `inspect` reads the folder as one recording;
    `replay --to-node` reruns it and compares every sensor frame byte for byte. On the wall clock
    the board goes quiet in the middle, so a watchdog trip and its resume are in the run too."""
    import yaml
    from mcap.reader import make_reader

    port = free_udp_port()
    folder = tmp_path / f"split-{mode}"
    lockstep = ["--lockstep"] if mode == "lockstep" else []
    node = start_node("--name", NAME, "--params", PARAMS, "--hil", f"udp://127.0.0.1:{port}", *lockstep,
                      "--record", folder, "--record-split-duration", "1", duration=120)
    board = wait_for_udp(port, node)
    if lockstep:
        # Restarted by wait_for_udp: tick 0 is done. Ticks for 3.5 s of wall time (3+ parts).
        k, t0 = 1, time.monotonic()
        while time.monotonic() - t0 < 3.5:
            assert board.exchange(k, volts(k))["tick"] == k
            k += 1
    else:
        s = board.sock
        s.setblocking(False)

        def drive(seconds, seq):
            t0 = time.monotonic()
            while time.monotonic() - t0 < seconds:
                seq += 1
                s.sendto(drive_board.drive_frame(seq, 0, volts(seq)), board.wing)
                time.sleep(0.001)
                while True:
                    try:
                        s.recvfrom(128)
                    except BlockingIOError:
                        break
            return seq

        seq = drive(1.6, 1000)
        time.sleep(0.2)  # ten watchdog times: a trip
        drive(1.6, seq)
    assert node.stop() == 0, node.log_tail()
    log = node.log_path.read_text()
    assert "complete: every message published or received is in the file" in log, log[-2000:]
    # The node's own counts, from its summary line ("recorded ...: /hil/drive N ... ").
    drives, sensors = (int(re.search(rf"{t} (\d+)\b", log)[1]) for t in ("/hil/drive", "/hil/sensors"))
    assert drives > 1000 and sensors > 1000, log[-2000:]

    info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = info["relative_file_paths"]
    assert len(files) >= 3, files
    per_file = []
    for name in files:
        with open(folder / name, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            # Each part stands alone: the run's metadata record, with the HIL configuration.
            assert any(md.name == "flapwing" and "hil" in md.metadata for md in reader.iter_metadata()), name
            per_file.append([ch.topic for _, ch, _ in reader.iter_messages()])
    count = lambda topic, msgs: sum(1 for t in msgs if t == topic)  # noqa: E731
    assert sum(count("/hil/drive", p) for p in per_file) == drives
    assert sum(count("/hil/sensors", p) for p in per_file) == sensors
    assert sum(1 for p in per_file if count("/hil/sensors", p)) >= 3, "sensor frames in one part only"

    doc = json.loads(subprocess.run([BIN, "inspect", "--json", "--verify", str(folder)], capture_output=True,
                                    text=True, timeout=300, check=True).stdout)
    assert doc["messages"] == info["message_count"] == doc["metadata_yaml_messages"]
    assert [Path(f["file"]).name for f in doc["files"]] == files
    assert all(f["verification"]["damaged_chunks"] == [] for f in doc["files"])
    topics = {t["name"]: t["messages"] for t in doc["topics"]}
    assert (topics["/hil/drive"], topics["/hil/sensors"]) == (drives, sensors), topics

    p = rerun(folder)
    print(p.stdout)
    assert p.returncode == 0, p.stdout + p.stderr
    m = re.search(r"flapwing_msgs/SensorFrame\s+(\d+) recorded\s+\1 compared\s+\1 identical", p.stdout)
    assert m and int(m[1]) == sensors, p.stdout
    assert "DIFFERS" not in p.stdout, p.stdout
    print(f"[split {mode}] {len(files)} files, {drives} drive frames, {sensors} sensor frames rerun identical")


def test_ros_link_from_rclpy_in_lockstep_with_clock(ros, start_node):
    from rclpy.parameter import Parameter

    node = start_node("--name", NAME, "--params", PARAMS, "--hil", "ros", "--lockstep", duration=120)
    # A node with use_sim_time follows the wing's /clock.
    follower = ros.rclpy.create_node("sim_time_follower", context=ros.context,
                                     parameter_overrides=[Parameter("use_sim_time", value=True)])
    ros.executor.add_node(follower)
    got, clocks = {}, []
    lock = threading.Lock()

    def on_sensor(m):
        with lock:
            got[m.tick] = m

    subs = [ros.node.create_subscription(SensorFrame, "/hil/sensors", on_sensor, BE),
            ros.node.create_subscription(Clock, "/clock", lambda m: clocks.append(m), BE)]
    pub = ros.node.create_publisher(DriveSample, "/hil/drive", BE1)
    try:
        def ask(tick, u0, flags=DriveSample.FLAG_ENABLE, timeout=60.0):
            msg = DriveSample(seq=tick, tick=tick, u0=u0, u1=0.0, flags=flags)
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                assert node.alive(), node.log_tail()
                pub.publish(msg)  # best effort: sent again until the reply for it is seen
                t1 = time.monotonic() + 0.05
                while time.monotonic() < t1:
                    with lock:
                        if tick in got:
                            return got[tick]
                    time.sleep(0.001)
            raise AssertionError(f"no SensorFrame for tick {tick}")

        first = ask(0, 0.0, DriveSample.FLAG_ENABLE | DriveSample.FLAG_RESTART)
        assert first.tick == 0 and first.header.frame_id == "hil/body"
        for k in range(1, 300):
            r = ask(k, volts(k))
            assert r.tick == k and abs(r.time - (k + 1) / 1000.0) < 1e-12
            # Lockstep: stamped with simulated time.
            assert r.header.stamp.sec * 10**9 + r.header.stamp.nanosec == (k + 1) * 10**6
        # Over max_drive (18 V): refused, answered with the last reply and bit 1.
        with lock:
            got.pop(299, None)
        r = ask(299, 50.0)
        assert r.status & SensorFrame.STATUS_LIMIT
        wait_until(lambda: clocks and clocks[-1].clock.nanosec == 300 * 10**6, 30, what="/clock at 0.3 s")
        wait_until(lambda: follower.get_clock().now().nanoseconds == 300 * 10**6, 30,
                   what="a use_sim_time node at 0.3 s")
    finally:
        ros.executor.remove_node(follower)
        follower.destroy_node()
        for sub in subs:
            ros.node.destroy_subscription(sub)
        ros.node.destroy_publisher(pub)


def cobs_encode(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    return bytes(out + bytes([len(block) + 1]) + block + b"\x00")


def cobs_decode(packet: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(packet):
        code = packet[i]
        out += packet[i + 1:i + code]
        i += code
        if code < 0xFF and i < len(packet):
            out.append(0)
    return bytes(out)


def test_serial_link_through_a_pty(start_node):
    controller, device = os.openpty()
    tty.setraw(controller)
    tty.setraw(device)
    path = os.ttyname(device)
    node = start_node("--name", NAME, "--params", PARAMS, "--hil", f"serial://{path}?baud=921600", "--lockstep", duration=120)
    buf = bytearray()

    def exchange(tick, u0, flags=drive_board.FLAG_ENABLE, timeout=60.0):
        os.write(controller, cobs_encode(drive_board.drive_frame(tick, tick, u0, 0.0, flags)))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert node.alive(), node.log_tail()
            import select

            if select.select([controller], [], [], 0.2)[0]:
                buf.extend(os.read(controller, 4096))
            while 0 in buf:
                i = buf.index(0)
                packet, rest = bytes(buf[:i]), buf[i + 1:]
                buf[:] = rest
                f = drive_board.sensor_frame(cobs_decode(packet)) if packet else None
                if f and f["tick"] == tick:
                    return f
            if not select.select([controller], [], [], 0)[0]:
                os.write(controller, cobs_encode(drive_board.drive_frame(tick, tick, u0, 0.0, flags)))
        raise AssertionError(f"no sensor frame for tick {tick} on {path}")

    try:
        first = exchange(0, 0.0, drive_board.FLAG_ENABLE | drive_board.FLAG_RESTART)
        assert first["tick"] == 0
        for k in range(1, 500):
            assert exchange(k, volts(k))["tick"] == k
        # Noise on the line: counted as malformed, flagged on the next reply.
        os.write(controller, b"\x05\x01\x02\x00")
        assert exchange(500, volts(500))["status"] & 4
    finally:
        node.stop()
        os.close(controller)
        os.close(device)
