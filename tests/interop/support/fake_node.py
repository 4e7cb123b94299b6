"""A stand-in for `flapwing node`, in rclpy, used only to develop and self-check the test
harness (QoS, waits, subprocess clients) while the real node did not exist. It has the node's
interface but NO wing model: wingbeat figures come from a lookup of the thesis values and a toy
formula, relaxed geometrically over wingbeats. Passing tests against it prove nothing about
flapwing. Use:

    FLAPWING_NODE_CMD="$PWD/.venv/bin/python $PWD/tests/interop/support/fake_node.py" scripts/test-interop.sh
"""

import argparse
import math
import time

import rclpy
import rclpy.executors
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from flapwing_msgs.msg import CommandStatus, WingAero, WingbeatSummary, WingCommand, WingPower, WingState
from geometry_msgs.msg import TransformStamped
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

BOUNDS = dict(k_phi=(20.0, 200.0), k_theta=(30.0, 50000.0), k_psi=(2.0, 50.0), m_max=(0.0, 40.0))
R3 = dict(k_phi=33.92, k_theta=1410.0, k_psi=8.0, m_max=21.0)
KNOWN = [  # coefficients -> (L, PL) from `flapwing simulate --json`
    (R3, (1.5672, 0.2883)),
    (dict(R3, k_psi=16.0), (1.4020, 0.3290)),
    (dict(k_phi=120.24, k_theta=1388.6, k_psi=11.31, m_max=21.0), (0.9324, 0.3465)),
]
MG = 2.0e-6 * 9.81


def qos(reliable, depth, tl=False):
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      history=HistoryPolicy.KEEP_LAST, depth=depth,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if tl else DurabilityPolicy.VOLATILE)


def validate(c):
    for k, (lo, hi) in BOUNDS.items():
        v = c[k]
        if not math.isfinite(v):
            return k, f"{k} must be finite, got {v}"
        if not lo <= v <= hi:
            return k, f"{k} = {v} outside [{lo}, {hi}]"
    return None


def target(c):
    for k, v in KNOWN:
        if all(math.isclose(c[n], k[n]) for n in k):
            return v
    d = c["k_psi"] - 8.0
    e = c["k_phi"] - 33.92
    return 1.5672 - 0.004 * d * d - 0.0085 * e, 0.2883 + 0.012 * d - 0.0006 * d * d + 0.0007 * e


class Fake(Node):
    def __init__(self, a):
        super().__init__("flapwing")
        self.c = dict(R3)
        if a.params:
            import yaml  # noqa: only with --params

            with open(a.params) as f:
                self.c.update({k: float(v) for k, v in yaml.safe_load(f)["flapwing"]["ros__parameters"].items()
                               if k in BOUNDS})
        for k, v in self.c.items():
            self.declare_parameter(k, v)
        self.declare_parameter("flap_frequency", 240.0)
        self.add_on_set_parameters_callback(self.on_params)
        self.pub_state = self.create_publisher(WingState, "~/state", qos(False, 10))
        self.pub_aero = self.create_publisher(WingAero, "~/aero", qos(False, 10))
        self.pub_power = self.create_publisher(WingPower, "~/power", qos(False, 10))
        self.pub_wb = self.create_publisher(WingbeatSummary, "~/wingbeat", qos(True, 100, True))
        self.pub_st = self.create_publisher(CommandStatus, "~/command_status", qos(True, 100, True))
        self.pub_tf = self.create_publisher(TFMessage, "/tf", qos(True, 100))
        self.pub_marker = self.create_publisher(Marker, "~/marker", qos(True, 1, True))
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos(True, 10))
        self.create_subscription(WingCommand, "~/command", self.on_command, qos(True, 100))
        self.create_service(Trigger, "~/reset", self.on_reset)
        self.create_service(Trigger, "~/pause", lambda q, r: self.set_paused(True, r))
        self.create_service(Trigger, "~/resume", lambda q, r: self.set_paused(False, r))
        self.paused = False
        self.step = 0
        self.wingbeat = 0
        self.L, self.PL = 0.0, 0.0
        self.beat_period = 0.002 if a.rate == "max" else 1.0 / 240.0
        self.create_timer(self.beat_period, self.on_beat)
        self.create_timer(1.0 / a.publish_rate, self.on_sample)
        self.create_timer(1.0, self.on_diag)
        m = Marker(ns="wing", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
        m.header.frame_id = "right_wing"
        m.pose.orientation.w = 1.0
        m.scale.x = 1e-4
        m.color.a = 1.0
        self.pub_marker.publish(m)

    def stamp(self):
        t = self.step / (200 * 240.0)
        from builtin_interfaces.msg import Time

        return Time(sec=int(t), nanosec=int((t % 1) * 1e9))

    def set_paused(self, p, r):
        self.paused = p
        r.success = True
        r.message = "paused" if p else "resumed"
        return r

    def on_reset(self, q, r):
        self.wingbeat = 0
        self.L = self.PL = 0.0
        r.success = True
        r.message = "reset to rest"
        return r

    def apply(self, c):
        bad = validate(c)
        st = CommandStatus(header=None or CommandStatus().header)
        st.header.stamp = self.stamp()
        if bad:
            st.accepted, st.field, st.reason = False, bad[0], bad[1]
        else:
            self.c = dict(c)
            st.accepted = True
        st.applied_at_step = self.step
        for k, v in self.c.items():
            setattr(st.coefficients, k, v)
        self.pub_st.publish(st)
        return bad

    def on_command(self, m):
        c = dict(k_phi=m.k_phi, k_theta=m.k_theta, k_psi=m.k_psi, m_max=m.m_max)
        if self.apply(c) is None:
            self.set_parameters([rclpy.parameter.Parameter(k, value=v) for k, v in c.items()])

    def on_params(self, params):
        c = dict(self.c)
        for p in params:
            if p.name in c:
                if not isinstance(p.value, float):
                    return SetParametersResult(successful=False, reason=f"{p.name} must be a double")
                c[p.name] = p.value
        if c == self.c:
            return SetParametersResult(successful=True)
        bad = self.apply(c)
        return SetParametersResult(successful=bad is None, reason=bad[1] if bad else "")

    def on_beat(self):
        if self.paused:
            return
        self.step += 200
        Lt, PLt = target(self.c)
        self.L = Lt + (self.L - Lt) * 0.8
        self.PL = PLt + (self.PL - PLt) * 0.8
        s = WingbeatSummary(wingbeat=self.wingbeat, lift_to_weight=self.L, power_loading=self.PL,
                            pattern=WingbeatSummary.PATTERN_FIGURE_OF_EIGHT)
        s.header.stamp = self.stamp()
        s.header.frame_id = "right_wing"
        d = math.radians
        s.stroke_max, s.stroke_min = d(85.43), -d(85.43)
        s.deviation_max, s.deviation_min = d(9.32), -d(5.16)
        s.rotation_max, s.rotation_min = d(71.37), -d(71.37)
        for f in (s.stroke, s.deviation, s.rotation):
            f.frequency = 2 * math.pi
        for k, v in self.c.items():
            setattr(s.coefficients, k, v)
        self.pub_wb.publish(s)
        self.wingbeat += 1

    def on_sample(self):
        if not self.paused:
            self.step += 1
        tau = (self.step % 200) / 200.0
        ph = 2 * math.pi * tau
        hdr = dict(stamp=self.stamp(), frame_id="right_wing")
        st = WingState(stroke=1.49 * math.cos(ph), rotation=1.2 * math.sin(ph), stroke_rate=-1.49 * 2 * math.pi * 240 * math.sin(ph),
                       stroke_cycle=tau, wingbeat=self.wingbeat, step=self.step)
        st.header.stamp, st.header.frame_id = hdr["stamp"], hdr["frame_id"]
        self.pub_state.publish(st)
        cf = self.L * (1 - math.cos(2 * ph))
        a = WingAero(force_coefficient=cf, angle_of_attack=0.5)
        a.force.z = a.force_translational.z = cf * MG / 2
        a.header.stamp, a.header.frame_id = hdr["stamp"], hdr["frame_id"]
        self.pub_aero.publish(a)
        p = WingPower(input_torque=1e-7, input_power=1e-7 * st.stroke_rate, power_loading=1.0)
        p.header.stamp, p.header.frame_id = hdr["stamp"], hdr["frame_id"]
        self.pub_power.publish(p)
        t = TransformStamped(child_frame_id="right_wing")
        t.header.frame_id = "body"
        t.header.stamp = hdr["stamp"]
        t.transform.rotation.w = 1.0
        self.pub_tf.publish(TFMessage(transforms=[t]))

    def on_diag(self):
        arr = DiagnosticArray()
        arr.status.append(DiagnosticStatus(level=DiagnosticStatus.OK, name="flapwing: loop", message="fake",
                                           values=[KeyValue(key="wingbeats", value=str(self.wingbeat))]))
        self.pub_diag.publish(arr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cmd")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--rate", default="1.0")
    ap.add_argument("--params")
    ap.add_argument("--publish-rate", type=float, default=200.0)
    ap.add_argument("--help-node", action="store_true")
    a = ap.parse_args()
    rclpy.init()
    n = Fake(a)
    t_end = time.monotonic() + a.duration
    try:
        while rclpy.ok() and time.monotonic() < t_end:
            rclpy.spin_once(n, timeout_sec=0.05)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        n.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
