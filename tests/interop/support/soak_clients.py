"""The rclpy clients of the soak (benches/soak.sh), each a subprocess in the soak's private
network namespace. Each prints progress lines and, at the end, one line `RESULT {json}`.

    python soak_clients.py tune SECS HZ      alternate valid WingCommands and SetParameters
                                             (k_psi, k_phi, m_max) at HZ; wait for the answer of
                                             each on ~/command_status before the next one
    python soak_clients.py inject SECS HZ    publish well-formed WingCommands with bad values
                                             (NaN, inf, negative stiffness, out of range) at HZ
                                             and count the rejections on ~/command_status
    python soak_clients.py churn SECS [TOPIC...]  create subscriptions to every topic (or
                                             those named), read for a moment, destroy them;
                                             again and again
    python soak_clients.py observe SECS      a fresh participant reading /flapwing/state for
                                             SECS s (the soak starts these and kills some)
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray
from flapwing_msgs.msg import CommandStatus, WingAero, WingbeatSummary, WingCommand, WingPower, WingState
from tf2_msgs.msg import TFMessage

R3 = dict(k_phi=33.92, k_theta=1410.0, k_psi=8.0, m_max=21.0)
# Well-formed commands with values the node must refuse (Table 4.1 bounds, finiteness).
BAD = [dict(R3, k_phi=math.nan), dict(R3, k_theta=-1.0), dict(R3, k_phi=500.0), dict(R3, k_psi=math.inf),
       dict(R3, k_psi=-8.0), dict(R3, m_max=-0.5), dict(R3, m_max=41.0), dict(R3, k_theta=60000.0),
       dict(R3, k_phi=10.0), dict(R3, m_max=-math.inf)]
# Valid values the tuner cycles through (never the same value twice in a row).
K_PSI = [8.0, 9.5, 11.31, 10.0]
K_PHI = [33.92, 40.0, 36.0]
M_MAX = [21.0, 20.0, 22.0]

BE = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=100)
REL = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000)
REL_TL = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def say(*a):
    print(*a, flush=True)


class Spinner:
    """A node spun by a background thread (the main thread paces the sending)."""

    def __init__(self, name):
        self.node = Node(name)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.thread.join(timeout=5.0)
        self.node.destroy_node()


def wait_for(pred, timeout, period=0.005):
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            return False
        time.sleep(period)
    return True


def wait_matched(pub, timeout=30.0):
    if not wait_for(lambda: pub.get_subscription_count() >= 1, timeout, 0.05):
        say("NOMATCH")
        sys.exit(3)


def command_msg(node, c):
    m = WingCommand(**{k: float(v) for k, v in c.items()})
    m.header.stamp = node.get_clock().now().to_msg()
    return m


def udp_errors():
    """The UDP receive and send buffer errors so far in this network namespace (the soak's own),
    from /proc/net/snmp: a datagram dropped on loopback shows here."""
    try:
        rows = [l.split() for l in open("/proc/net/snmp") if l.startswith("Udp:")]
        got = dict(zip(rows[0][1:], map(int, rows[1][1:])))
    except (OSError, IndexError, ValueError):
        return None
    return {k: got.get(k) for k in ("RcvbufErrors", "SndbufErrors", "InErrors")}


def utc(t):
    """Wall time `t` (s) as UTC, to the millisecond."""
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def same(a, b):
    return all(math.isclose(a[k], b[k], rel_tol=1e-12, abs_tol=1e-12) for k in a)


def coeffs(st):
    c = st.coefficients
    return dict(k_phi=c.k_phi, k_theta=c.k_theta, k_psi=c.k_psi, m_max=c.m_max)


def tune(secs, hz):
    """Each action waits for its own answer: an accepted command status with the coefficients
    sent, or a successful SetParameters with the accepted parameter status naming it. The
    status history is 100 deep and the injector fills it at 1 kHz: a reader that lags by 0.1 s
    misses statuses (as its QoS says). Then the parameters in force (which follow commands)
    tell whether the change took effect: counted apart, as `in_force_without_status`."""
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.parameter import parameter_value_to_python

    s = Spinner("flapwing_soak_tuner")
    lock = threading.Lock()
    statuses = []  # accepted command/parameter statuses (the injector's are all rejections)
    # When each of `statuses` reached this reader's DDS (rmw's reception stamp, ns) and on_status
    # (wall s): a delay between them is this process's executor, before them DDS's delivery.
    arrived = []

    # Over every status (the injector's too), in callback (sequence) order: how far the callback
    # ran behind DDS's reception; samples received earlier than the one before them (that one
    # came late, a repair, while they waited behind it); sequence numbers never delivered.
    dds = dict(callback_lag_max_ms=0.0, behind_a_repair=0, seq_gaps=0, seq_skipped=0, last_rx=None, last_seq=None)

    def on_status(st, info):
        now = time.time()
        rx, seq = info.get("received_timestamp"), info.get("publication_sequence_number")
        with lock:
            if rx:
                dds["callback_lag_max_ms"] = max(dds["callback_lag_max_ms"], round((now - rx * 1e-9) * 1e3, 1))
                if dds["last_rx"] is not None and dds["last_rx"] - rx > 50_000_000:
                    dds["behind_a_repair"] += 1
                dds["last_rx"] = rx
            if seq is not None and dds["last_seq"] is not None and seq > dds["last_seq"] + 1:
                dds["seq_gaps"] += 1
                dds["seq_skipped"] += seq - dds["last_seq"] - 1
            dds["last_seq"] = seq
            if st.accepted and st.source in ("command", "parameter"):
                statuses.append(st)
                arrived.append((rx, now))

    s.node.create_subscription(CommandStatus, "/flapwing/command_status", on_status, REL_TL)
    pub = s.node.create_publisher(WingCommand, "/flapwing/command", REL)
    params = AsyncParameterClient(s.node, "/flapwing")
    wait_matched(pub)
    if not params.wait_for_services(timeout_sec=30.0):
        say("NOPARAMS")
        sys.exit(3)
    time.sleep(0.5)  # transient-local history first
    with lock:
        statuses.clear()
        arrived.clear()

    def found(ours, n0):
        """The index of the first status from `n0` that is `ours`, or None."""
        with lock:
            return next((i for i in range(n0, len(statuses)) if ours(statuses[i])), None)

    def note_status(slow, i, wall0):
        """Into `slow`: when the node stamped status `i` (applied), when this reader's DDS
        received it and when on_status ran, in ms after the action began (None: no status seen,
        the answer from in force)."""
        with lock:
            st, (rx, at) = (statuses[i], arrived[i]) if i is not None else (None, (None, None))
        slow["status_stamp_ms"] = None if st is None else \
            round((st.header.stamp.sec + st.header.stamp.nanosec * 1e-9 - wall0) * 1e3, 1)
        slow["status_received_ms"] = round((rx * 1e-9 - wall0) * 1e3, 1) if rx else None
        slow["status_arrived_ms"] = None if at is None else round((at - wall0) * 1e3, 1)

    def in_force(want, timeout=10.0):
        names = list(want)
        fut = params.get_parameters(names)
        if not wait_for(fut.done, timeout) or fut.exception() is not None:
            return False
        got = [parameter_value_to_python(v) for v in fut.result().values]
        return all(isinstance(g, float) and math.isclose(g, want[n]) for n, g in zip(names, got))

    r = dict(commands_sent=0, commands_answered=0, params_sent=0, params_answered=0, params_refused=0,
             in_force_without_status=0, unanswered=[], last_answered_s=None, slow_answers=0)
    ms = []
    state = dict(R3)
    cycle = itertools.count()
    ks, kp, mm = itertools.cycle(K_PSI[1:] + K_PSI[:1]), itertools.cycle(K_PHI[1:] + K_PHI[:1]), \
        itertools.cycle(M_MAX[1:] + M_MAX[:1])
    t_start = time.monotonic()
    t_end = t_start + secs
    next_at = t_start
    next_report = t_start + 60.0
    while time.monotonic() < t_end:
        i = next(cycle)
        kind = ("command", "k_psi", "command", "k_phi", "command", "m_max")[i % 6]
        t0 = time.monotonic()
        wall0 = time.time()
        slow = dict(at_utc=utc(wall0), kind=kind)
        why = None
        with lock:
            n0 = len(statuses)
        if kind == "command":
            state = dict(state, k_psi=next(ks))
            want = dict(state)
            pub.publish(command_msg(s.node, want))
            r["commands_sent"] += 1

            def ours(st):
                return st.source == "command" and same(coeffs(st), want)

            ok = wait_for(lambda: found(ours, n0) is not None, 3.0)
            note_status(slow, found(ours, n0), wall0)
            if not ok and in_force(want):
                r["in_force_without_status"] += 1
                ok = True
            r["commands_answered"] += ok
        else:
            value = next({"k_psi": ks, "k_phi": kp, "m_max": mm}[kind])
            fut = params.set_parameters([Parameter(kind, value=float(value))])
            r["params_sent"] += 1
            done = wait_for(fut.done, 10.0)
            slow["set_response_ms"] = round((time.time() - wall0) * 1e3, 1)
            res = fut.result().results[0] if done and fut.exception() is None else None
            if res is None:
                why = "no SetParameters response in 10 s"
            elif not res.successful:
                r["params_refused"] += 1
                why = f"refused: {res.reason}"
            else:
                state = dict(state, **{kind: value})

            def ours(st):
                return st.source == "parameter" and st.field == kind and \
                    math.isclose(getattr(st.coefficients, kind), value)

            ok = res is not None and res.successful and wait_for(lambda: found(ours, n0) is not None, 3.0)
            note_status(slow, found(ours, n0), wall0)
            if res is not None and res.successful and not ok and in_force({kind: value}):
                r["in_force_without_status"] += 1
                ok = True
            r["params_answered"] += ok
        took = (time.monotonic() - t0) * 1e3
        if took > 1000.0:
            # With its UTC time, to match against the node's log (file splits) and the churn.
            r["slow_answers"] += 1
            with lock:
                seen = {k: v for k, v in dds.items() if not k.startswith("last_")}
            say("SLOW " + json.dumps(dict(slow, ms=round(took, 1), answered=bool(ok), udp_errors=udp_errors(),
                                          statuses_so_far=seen)))
        if ok:
            ms.append(took)
            r["last_answered_s"] = round(t0 - t_start, 1)
        elif len(r["unanswered"]) < 20:
            r["unanswered"].append(dict(kind=kind, at_s=round(t0 - t_start, 1), why=why, state=state))
        with lock:
            del statuses[:max(0, len(statuses) - 100)]
            del arrived[:max(0, len(arrived) - 100)]
        if time.monotonic() >= next_report:
            say(f"PROGRESS commands {r['commands_answered']}/{r['commands_sent']} "
                f"parameters {r['params_answered']}/{r['params_sent']}")
            next_report += 60.0
        next_at += 1.0 / hz
        time.sleep(max(0.0, next_at - time.monotonic()))
    ms.sort()
    r["answer_ms_median"] = ms[len(ms) // 2] if ms else None
    r["answer_ms_max"] = ms[-1] if ms else None
    r["statuses"] = {k: v for k, v in dds.items() if not k.startswith("last_")}
    r["udp_errors"] = udp_errors()
    say("RESULT " + json.dumps(r))
    s.close()


# How far the injector may fall behind its deadlines before it gives up the slots it missed: a
# Python stall would otherwise end in a burst at full speed, past the 1000 samples the node's
# reader and this writer keep (keep last), which is a test of the burst, not of 1 kHz.
MAX_LAG_S = 0.1


def inject(secs, hz):
    """Paced by sleeping to absolute deadlines (not busy-waiting: the machine is shared); slots
    missed by more than MAX_LAG_S are skipped and counted, not sent in a burst. Each rejected
    command status seen is counted (the tuner's commands are all accepted)."""
    s = Spinner("flapwing_soak_injector")
    seen = dict(rejected=0, queue_full=0, wrong=0)

    def on_status(st):
        if st.source == "command" and not st.accepted:
            seen["rejected"] += 1
            if "queue full" in st.reason:
                seen["queue_full"] += 1
            elif not st.field or not st.reason:
                seen["wrong"] += 1

    s.node.create_subscription(CommandStatus, "/flapwing/command_status", on_status, REL)
    pub = s.node.create_publisher(WingCommand, "/flapwing/command", REL)
    wait_matched(pub)
    time.sleep(0.5)
    seen["rejected"] = 0
    msgs = [command_msg(s.node, c) for c in BAD]
    n = refused = skipped = 0
    slot = 0  # deadlines are t0 + slot / hz
    t0 = time.monotonic()
    next_report = t0 + 60.0
    while True:
        now = time.monotonic()
        if now - t0 >= secs:
            break
        target = t0 + slot / hz
        if now < target:
            time.sleep(target - now)
            continue
        if now - target > MAX_LAG_S:
            behind = int((now - t0) * hz) - slot
            skipped += behind
            slot += behind
        slot += 1
        m = msgs[n % len(msgs)]
        m.header.stamp = s.node.get_clock().now().to_msg()
        try:
            pub.publish(m)
        except Exception:  # rclpy's RCLError: this side's reliable queue is full
            refused += 1
        n += 1
        if now >= next_report:
            say(f"PROGRESS sent {n - refused} seen rejected {seen['rejected']} skipped {skipped}")
            next_report += 60.0
    dt = time.monotonic() - t0
    wait_for(lambda: seen["rejected"] >= n - refused, 10.0, 0.05)  # the last answers in flight
    say("RESULT " + json.dumps(dict(sent=n - refused, refused=refused, skipped=skipped, seconds=round(dt, 3),
                                    rate_hz=round((n - refused) / dt, 1), seen_rejected=seen["rejected"],
                                    seen_queue_full=seen["queue_full"],
                                    seen_without_field_or_reason=seen["wrong"])))
    s.close()


TOPICS = [("/flapwing/state", WingState, BE), ("/flapwing/aero", WingAero, BE), ("/flapwing/power", WingPower, BE),
          ("/flapwing/wingbeat", WingbeatSummary, REL_TL), ("/flapwing/command_status", CommandStatus, REL_TL),
          ("/tf", TFMessage, REL), ("/diagnostics", DiagnosticArray, REL)]


def churn(secs, only=None):
    """Subscribers of every topic made and destroyed in one participant, over and over (spun
    on this thread: destroying a subscription under another thread's wait set is not allowed);
    a cycle counts as served if the state stream reached the new subscriber."""
    node = Node("flapwing_soak_churn")
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def spin_for(t, until=lambda: False):
        end = time.monotonic() + t
        while time.monotonic() < end and not until():
            executor.spin_once(timeout_sec=0.02)

    cycles = served = 0
    t_end = time.monotonic() + secs
    while time.monotonic() < t_end:
        got = {t: 0 for t, _, _ in TOPICS}

        def inc(t):
            def cb(_m):
                got[t] += 1
            return cb

        # A name the node does not publish gets a WingState subscription: discovery alone.
        chosen = TOPICS if only is None else [next((x for x in TOPICS if x[0] == t), (t, WingState, BE)) for t in only]
        got.update({t: 0 for t, _, _ in chosen})
        subs = [node.create_subscription(ty, t, inc(t), q) for t, ty, q in chosen]
        watched = chosen[0][0] if only is not None else "/flapwing/state"
        published = any(t == watched for t, _, _ in TOPICS)
        spin_for(10.0 if published else 0.5, lambda: got[watched] > 0)
        spin_for(0.5)
        for sub in subs:
            node.destroy_subscription(sub)
        cycles += 1
        served += got[watched] > 0 or not published
        spin_for(0.5)
    say("RESULT " + json.dumps(dict(cycles=cycles, served=served)))
    executor.shutdown(timeout_sec=2.0)
    node.destroy_node()


def observe(secs):
    s = Spinner("flapwing_soak_observer")
    n = [0]
    s.node.create_subscription(WingState, "/flapwing/state", lambda _m: n.__setitem__(0, n[0] + 1), BE)
    time.sleep(secs)
    say("RESULT " + json.dumps(dict(states=n[0])))
    s.close()


def main():
    rclpy.init()
    try:
        mode = sys.argv[1]
        if mode == "churn" and len(sys.argv) > 3:  # churn SECS TOPIC...: only these topics
            churn(float(sys.argv[2]), sys.argv[3:])
            return
        args = [float(a) for a in sys.argv[2:]]
        {"tune": tune, "inject": inject, "churn": churn, "observe": observe}[mode](*args)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
