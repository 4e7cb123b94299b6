#!/usr/bin/env python3
"""An emulated drive board for flapwing's hardware-in-the-loop link, with Python's standard
library only (socket, struct, zlib): the template a lab copies into its own bench scripts.
docs/hil.md has the wire format; examples/drive_board.rs is the same board in Rust.

  target/release/flapwing node --params params/hummingbird-dc.yaml \\
      --hil udp://127.0.0.1:9870 --lockstep &
  python3 examples/drive_board.py --seconds 10 --target-deg 60

In lockstep at the node's control rate (1 kHz by default): it sends tick k's voltage
V = A sin(2 pi f t), waits for tick k's sensor frame (sending the same frame again if the reply
is lost), estimates the stroke amplitude from the encoder each wingbeat (half the peak-to-peak
of phi over one drive period) and closes a PI loop on A that brings the amplitude to the
target. One line per simulated second.
"""

import argparse
import math
import socket
import struct
import sys
import zlib

# Drive frame, board -> wing, 40 bytes: magic, seq, tick, u0, u1, flags, then the CRC-32 of
# the 36 bytes before it (zlib.crc32). Little-endian, no padding.
DRIVE = struct.Struct("<4sIQddI")
# Sensor frame, wing -> board, 80 bytes: magic, seq, tick, time, phi, theta, psi, current,
# lift, torque, status, then the CRC-32 of the 76 bytes before it.
SENSOR = struct.Struct("<4sIQdddddddI")
FLAG_ENABLE = 1
FLAG_RESTART = 2
STATUS_BITS = ["watchdog", "limit", "malformed", "diverged", "wrong_tick"]


def drive_frame(seq, tick, u0, u1=0.0, flags=FLAG_ENABLE):
    body = DRIVE.pack(b"FWD1", seq & 0xFFFFFFFF, tick, u0, u1, flags)
    return body + struct.pack("<I", zlib.crc32(body))


def sensor_frame(data):
    """The sensor frame's fields as a dict, or None if the datagram is not one."""
    if len(data) != 80 or data[:4] != b"FWS1":
        return None
    (crc,) = struct.unpack_from("<I", data, 76)
    if zlib.crc32(data[:76]) != crc:
        return None
    names = ("seq", "tick", "time", "phi", "theta", "psi", "current", "lift", "torque", "status")
    return dict(zip(names, SENSOR.unpack_from(data)[1:]))


def status_names(bits):
    return [n for i, n in enumerate(STATUS_BITS) if bits >> i & 1] or ["ok"]


class Board:
    """One lockstep exchange per tick over UDP."""

    def __init__(self, wing, timeout):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(timeout)
        self.wing = wing
        self.seq = 0

    def exchange(self, tick, volts, flags=FLAG_ENABLE, tries=50):
        """Sends tick `tick`'s frame and returns the wing's answer for it."""
        frame = drive_frame(self.seq, tick, volts, 0.0, flags)
        self.seq += 1
        for _ in range(tries):
            self.sock.sendto(frame, self.wing)
            try:
                while True:
                    data, _ = self.sock.recvfrom(128)
                    s = sensor_frame(data)
                    if s is None:
                        continue
                    if s["tick"] == tick:
                        return s
                    if s["status"] & 16:
                        raise SystemExit(f"the wing refused tick {tick}: it is at tick {s['tick']}")
            except socket.timeout:
                continue  # the frame or its reply was lost: the same frame again
        raise SystemExit(f"no answer from {self.wing} for tick {tick}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wing", default="127.0.0.1:9870", help="the node's --hil udp address")
    ap.add_argument("--rate", type=float, default=1000.0, help="the node's --control-rate, Hz")
    ap.add_argument("--frequency", type=float, default=34.0, help="drive frequency, Hz")
    ap.add_argument("--target-deg", type=float, default=60.0, help="stroke amplitude to hold")
    ap.add_argument("--volts", type=float, default=6.0, help="starting voltage amplitude")
    ap.add_argument("--max-volts", type=float, default=18.0, help="the driver's rail")
    ap.add_argument("--kp", type=float, default=0.05, help="V per degree of amplitude error")
    ap.add_argument("--ki", type=float, default=0.5, help="V per degree-second")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds to run")
    args = ap.parse_args()

    host, port = args.wing.rsplit(":", 1)
    board = Board((host, int(port)), timeout=0.2)
    # Tick 0 with the restart flag: the wing is at rest and the board's count starts here.
    s = board.exchange(0, 0.0, FLAG_ENABLE | FLAG_RESTART)
    amplitude, integral = args.volts, 0.0
    beat_min, beat_max, beat_start = math.inf, -math.inf, 0.0
    estimate = float("nan")
    next_report = 1.0
    # Each line reports the second since the last: mean lift, rms current.
    lift_sum, i2_sum, n_line = 0.0, 0.0, 0
    for tick in range(1, int(args.seconds * args.rate)):
        t = tick / args.rate
        volts = amplitude * math.sin(2 * math.pi * args.frequency * t)
        s = board.exchange(tick, volts)
        lift_sum, i2_sum, n_line = lift_sum + s["lift"], i2_sum + s["current"] ** 2, n_line + 1
        phi = math.degrees(s["phi"])
        beat_min, beat_max = min(beat_min, phi), max(beat_max, phi)
        if t - beat_start >= 1.0 / args.frequency:
            # One wingbeat seen: its amplitude, and one step of the PI loop.
            estimate = 0.5 * (beat_max - beat_min)
            error = args.target_deg - estimate
            dt = t - beat_start
            integral += error * dt
            amplitude = args.volts + args.kp * error + args.ki * integral
            if not 0.0 <= amplitude <= args.max_volts:
                amplitude = min(max(amplitude, 0.0), args.max_volts)
                integral -= error * dt  # anti-windup: hold the integral at the rail
            beat_min, beat_max, beat_start = math.inf, -math.inf, t
        if s["time"] >= next_report - 1e-9:
            next_report += 1.0
            print(
                f"t {s['time']:6.2f} s  amplitude {estimate:6.2f} deg (target {args.target_deg:.1f})"
                f"  drive {amplitude:6.3f} V  current rms {math.sqrt(i2_sum / n_line):.3f} A"
                f"  mean lift {lift_sum / n_line * 1e3:+7.2f} mN  status {','.join(status_names(s['status']))}",
                flush=True,
            )
            lift_sum, i2_sum, n_line = 0.0, 0.0, 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
