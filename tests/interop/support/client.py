"""Throw-away rclpy clients of the flapwing node, run as subprocesses by test_node.py.

    python client.py vanish          subscribe to state/wingbeat/command_status, publish no-op R3
                                     commands at 100 Hz, print READY once messages flow, then run
                                     until killed (the test SIGKILLs it)
    python client.py observe SECS    count WingState (best effort) per second for SECS s on a
                                     fresh participant; print OBSERVED [n, n, ...]
    python client.py lag SECS        a slow reliable reader: subscribe to /flapwing/wingbeat
                                     (reliable, transient local, depth 100) and spend 2 ms in
                                     each callback, for SECS s; print LAGGING once subscribed
    python client.py flood RATE SECS publish WingCommand at RATE Hz for SECS s (reliable, depth
                                     100; a mix of two valid commands and a NaN one), then print
                                     SENT <n> <seconds> <refused> and exit

Must run inside the same private network namespace as the test (it inherits it).
"""

import math
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from flapwing_msgs.msg import CommandStatus, WingbeatSummary, WingCommand, WingState

R3 = dict(k_phi=33.92, k_theta=1410.0, k_psi=8.0, m_max=21.0)
BE = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=100)
REL = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)
REL_TL = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def command(node, **c):
    m = WingCommand(**c)
    m.header.stamp = node.get_clock().now().to_msg()
    return m


def wait_matched(node, pub, timeout=15.0):
    t0 = time.monotonic()
    while pub.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.02)
        if time.monotonic() - t0 > timeout:
            print("NOMATCH", flush=True)
            sys.exit(3)


def vanish():
    node = Node("flapwing_vanishing_client")
    counts = dict(state=0, wingbeat=0, status=0)

    def inc(k):
        def cb(_m):
            counts[k] += 1
        return cb

    node.create_subscription(WingState, "/flapwing/state", inc("state"), BE)
    node.create_subscription(WingbeatSummary, "/flapwing/wingbeat", inc("wingbeat"), REL_TL)
    node.create_subscription(CommandStatus, "/flapwing/command_status", inc("status"), REL_TL)
    pub = node.create_publisher(WingCommand, "/flapwing/command", REL)
    wait_matched(node, pub)
    ready = False
    next_pub = next_report = t_start = time.monotonic()
    t_end = time.monotonic() + 60.0  # bounded even if nobody kills it
    while time.monotonic() < t_end:
        now = time.monotonic()
        if now >= next_pub:
            pub.publish(command(node, **R3))
            next_pub = now + 0.01
        rclpy.spin_once(node, timeout_sec=0.002)
        # At --rate max thousands of wingbeat summaries a second swamp this single-threaded
        # client (state samples starve behind them): ready once anything of each kind came.
        if not ready and counts["wingbeat"] >= 10 and (
                (counts["state"] >= 1 and counts["status"] >= 1) or now - t_start > 3.0):
            print(f"READY state={counts['state']} wingbeat={counts['wingbeat']} status={counts['status']}", flush=True)
            ready = True
        if now >= next_report:
            print(f"PROGRESS {counts}", flush=True)
            next_report = now + 2.0
    print("TIMEOUT", flush=True)


def flood(rate, secs):
    node = Node("flapwing_flooding_client")
    pub = node.create_publisher(WingCommand, "/flapwing/command", REL)
    wait_matched(node, pub)
    variants = [dict(R3), dict(R3, k_psi=8.5), dict(R3, k_phi=math.nan)]
    msgs = [command(node, **v) for v in variants]
    print("START", flush=True)
    period = 1.0 / rate
    t0 = time.perf_counter()
    n = refused = 0
    while True:
        now = time.perf_counter()
        if now - t0 >= secs:
            break
        target = t0 + n * period
        if now < target:
            continue  # busy-wait: sleep() cannot pace 100 us
        m = msgs[n % 3]
        m.header.stamp = node.get_clock().now().to_msg()
        try:
            pub.publish(m)
        except Exception:  # rclpy's RCLError: this side's reliable queue is full (backpressure)
            refused += 1
        n += 1
    dt = time.perf_counter() - t0
    print(f"SENT {n - refused} {dt:.3f} {refused}", flush=True)
    # let reliable retransmissions drain before the participant goes away
    t1 = time.monotonic()
    while time.monotonic() - t1 < 1.0:
        rclpy.spin_once(node, timeout_sec=0.05)


def observe(secs):
    node = Node("flapwing_observer")
    n = [0]
    node.create_subscription(WingState, "/flapwing/state", lambda _m: n.__setitem__(0, n[0] + 1), BE)
    out = []
    t0 = last = time.monotonic()
    while time.monotonic() - t0 < secs:
        rclpy.spin_once(node, timeout_sec=0.01)
        if time.monotonic() - last >= 1.0:
            out.append(n[0])
            n[0] = 0
            last += 1.0
    print(f"OBSERVED {out}", flush=True)


def lag(secs):
    node = Node("flapwing_slow_reader")
    n = [0]

    def cb(_m):
        n[0] += 1
        time.sleep(0.002)

    node.create_subscription(WingbeatSummary, "/flapwing/wingbeat", cb, REL_TL)
    t0 = time.monotonic()
    printed = False
    while time.monotonic() - t0 < secs:
        rclpy.spin_once(node, timeout_sec=0.01)
        if not printed and n[0] > 0:
            print("LAGGING", flush=True)
            printed = True
    print(f"DONE {n[0]}", flush=True)


def main():
    rclpy.init()
    try:
        if sys.argv[1] == "vanish":
            vanish()
        elif sys.argv[1] == "lag":
            lag(float(sys.argv[2]))
        elif sys.argv[1] == "observe":
            observe(float(sys.argv[2]))
        elif sys.argv[1] == "flood":
            flood(float(sys.argv[2]), float(sys.argv[3]))
        else:
            raise SystemExit(f"unknown mode {sys.argv[1]}")
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
