#!/usr/bin/env python3
"""The end of the live-tuning sample session (scripts/make-bags.sh): one parameter change
(k_theta = 1500 through the node's SetParameters service), one bad command (rejected), and a
reset through ~/reset, each a second apart. Bounded waits; exits non-zero if one fails."""

import sys
import time

import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from flapwing_msgs.msg import WingCommand


def done(node, fut, what, timeout=10.0):
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    if not fut.done():
        sys.exit(f"{what}: no answer within {timeout} s")
    return fut.result()


def main():
    rclpy.init()
    node = rclpy.create_node("flapwing_session_extras")
    params = AsyncParameterClient(node, "/flapwing")
    if not params.wait_for_services(timeout_sec=10.0):
        sys.exit("parameter services of /flapwing not found")
    res = done(node, params.set_parameters([Parameter("k_theta", value=1500.0)]), "set k_theta")
    print(f"k_theta = 1500: {res.results[0].successful} {res.results[0].reason!r}")
    time.sleep(1.0)
    pub = node.create_publisher(WingCommand, "/flapwing/command", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    t0 = time.monotonic()
    while pub.get_subscription_count() < 1 and time.monotonic() - t0 < 10:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)  # our side matched; give the node's reader time to match us too
    pub.publish(WingCommand(k_phi=33.92, k_theta=-5.0, k_psi=8.0, m_max=21.0))
    print("sent a bad command (k_theta = -5)")
    time.sleep(1.0)
    cli = node.create_client(Trigger, "/flapwing/reset")
    if not cli.wait_for_service(timeout_sec=10.0):
        sys.exit("/flapwing/reset not available")
    r = done(node, cli.call_async(Trigger.Request()), "reset")
    print(f"reset: {r.success} {r.message!r}")
    time.sleep(1.0)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
