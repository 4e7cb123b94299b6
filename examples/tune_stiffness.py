#!/usr/bin/env python3
"""Tune the wing's hinge stiffness live, from rclpy, toward the largest power loading that
still lifts the insect (lift_to_weight >= 1).

A plain golden-section search over k_psi (and, with --k-phi, alternating rounds over k_phi: a
coordinate search), driven only by the running node's topics:

  * each evaluation publishes a WingCommand on /flapwing/command and waits for its
    CommandStatus on /flapwing/command_status (a rejection counts as infeasible);
  * then it skips --settle wingbeat summaries (/flapwing/wingbeat) computed with the new
    coefficients (the transient) and averages the next --average;
  * the objective is the power loading PL if L >= --min-lift and the pattern is regular, else
    PL - 10 (min_lift - L) (and -1 more if erratic), so the search is pushed back into the
    feasible region. Golden-section assumes one optimum per coordinate; fine here (docs: the
    thesis's R3 neighbourhood), but it is a demo, not a global optimiser.

Stops after --iterations evaluations, then puts the best feasible coefficients in force
(--no-apply-best to leave the last ones) and prints them. Every wait is bounded (--timeout).

Run it next to the node, in a private network namespace (see examples/README.md):

    scripts/netns-run.sh sh -c 'target/release/flapwing node --rate max --duration 120 & n=$!; \\
        .venv/bin/python examples/tune_stiffness.py; kill -INT $n; wait $n'
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from flapwing_msgs.msg import CommandStatus, WingbeatSummary, WingCommand

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
FIELDS = ("k_phi", "k_theta", "k_psi", "m_max")


class Tuner(Node):
    def __init__(self, ns: str):
        super().__init__("flapwing_tuner")
        latched = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.cond = threading.Condition()
        self.summaries: list[WingbeatSummary] = []
        self.statuses: list[CommandStatus] = []
        # Best effort on purpose: at --rate max the node publishes thousands of summaries a
        # second, more than one Python reader takes; a lagging *reliable* reader makes the node's
        # writer wait for it (and has stalled the node's whole output). A few lost summaries
        # do not matter here: only --settle + --average consecutive-enough ones are needed.
        self.create_subscription(WingbeatSummary, f"{ns}/wingbeat", self._on_summary,
                                 QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT,
                                            history=HistoryPolicy.KEEP_LAST, depth=100))
        self.create_subscription(CommandStatus, f"{ns}/command_status", self._on_status, latched)
        self.pub = self.create_publisher(
            WingCommand, f"{ns}/command",
            QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100))

    def _on_summary(self, m):
        with self.cond:
            self.summaries.append(m)
            if len(self.summaries) > 5000:
                del self.summaries[:1000]
            self.cond.notify_all()

    def _on_status(self, m):
        with self.cond:
            self.statuses.append(m)
            self.cond.notify_all()

    def wait_for(self, pred, timeout, what):
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                v = pred()
                if v:
                    return v
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no {what} within {timeout:.0f} s")
                self.cond.wait(min(left, 0.1))

    def command(self, c: dict, timeout: float) -> tuple[CommandStatus, float]:
        with self.cond:
            n = len(self.statuses)
        m = WingCommand(**{k: float(c[k]) for k in FIELDS})
        m.header.stamp = self.get_clock().now().to_msg()
        t0 = time.perf_counter()
        self.pub.publish(m)
        st = self.wait_for(lambda: len(self.statuses) > n and self.statuses[n], timeout, "CommandStatus")
        return st, time.perf_counter() - t0

    def measure(self, c: dict, settle: int, average: int, timeout: float, after_index: int):
        """Mean L and PL of `average` summaries with coefficients c, after `settle` of them."""

        def matching():
            return [s for s in self.summaries[after_index:] if all(
                math.isclose(getattr(s.coefficients, k), c[k], rel_tol=1e-12) for k in FIELDS)]

        need = settle + average
        window = self.wait_for(lambda: len(matching()) >= need and matching()[settle:need], timeout,
                               f"{need} wingbeat summaries with {c}")
        L = sum(s.lift_to_weight for s in window) / len(window)
        PL = sum(s.power_loading for s in window) / len(window)
        erratic = any(s.pattern == WingbeatSummary.PATTERN_ERRATIC for s in window)
        return L, PL, window[-1].pattern, erratic


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--node", default="/flapwing", help="the node's namespace+name (default /flapwing)")
    ap.add_argument("--iterations", type=int, default=12, help="evaluations in all (default 12)")
    ap.add_argument("--round", type=int, default=6, help="evaluations per golden-section round (default 6)")
    ap.add_argument("--k-psi-range", type=float, nargs=2, default=(2.0, 40.0), metavar=("LO", "HI"))
    ap.add_argument("--k-phi", action="store_true", help="also tune k_phi (alternating rounds)")
    ap.add_argument("--k-phi-range", type=float, nargs=2, default=(20.0, 160.0), metavar=("LO", "HI"))
    ap.add_argument("--min-lift", type=float, default=1.0, help="constraint L >= this (default 1)")
    ap.add_argument("--settle", type=int, default=30, help="wingbeats skipped after a command (default 30)")
    ap.add_argument("--average", type=int, default=10, help="wingbeats averaged (default 10)")
    ap.add_argument("--timeout", type=float, default=60.0, help="bound on every wait, s (default 60)")
    ap.add_argument("--no-apply-best", action="store_true", help="leave the last evaluated coefficients")
    a = ap.parse_args(argv)

    rclpy.init()
    tuner = Tuner(a.node)
    ex = SingleThreadedExecutor()
    ex.add_node(tuner)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    try:
        return run(tuner, a)
    except TimeoutError as e:
        print(f"tune_stiffness: {e}; is `flapwing node` running in this network namespace and "
              f"ROS_DOMAIN_ID the same?", file=sys.stderr)
        return 1
    finally:
        ex.shutdown(timeout_sec=2.0)
        spin.join(timeout=2.0)
        tuner.destroy_node()
        rclpy.try_shutdown()


def run(tuner: Tuner, a) -> int:
    t_start = time.monotonic()
    first = tuner.wait_for(lambda: tuner.summaries and tuner.summaries[-1], a.timeout, "wingbeat summary from the node")
    tuner.wait_for(lambda: tuner.pub.get_subscription_count() >= 1, a.timeout, "subscriber on the command topic")
    base = {k: getattr(first.coefficients, k) for k in FIELDS}
    print(f"start: k_phi {base['k_phi']:.3f} k_theta {base['k_theta']:.1f} k_psi {base['k_psi']:.3f} "
          f"m_max {base['m_max']:.2f}; maximise PL subject to L >= {a.min_lift}; {a.iterations} evaluations, "
          f"settle {a.settle} + average {a.average} wingbeats each", flush=True)

    current = dict(base)
    best = None  # (PL, L, coefficients)
    step = [0]

    def evaluate(name, value):
        c = dict(current, **{name: value})
        with tuner.cond:
            idx = len(tuner.summaries)
        t0 = time.monotonic()
        st, lat = tuner.command(c, a.timeout)
        if not st.accepted:
            step[0] += 1
            print(f"step {step[0]:2d}  {name} {value:8.3f}  REJECTED ({st.field}: {st.reason})", flush=True)
            return -math.inf
        L, PL, pattern, erratic = tuner.measure(c, a.settle, a.average, a.timeout, idx)
        feasible = L >= a.min_lift and not erratic
        J = PL if feasible else PL - 10.0 * max(0.0, a.min_lift - L) - (1.0 if erratic else 0.0)
        nonlocal best
        if feasible and (best is None or PL > best[0]):
            best = (PL, L, dict(c))
        step[0] += 1
        bt = f"best PL {best[0]:.4f} at k_phi {best[2]['k_phi']:.2f} k_psi {best[2]['k_psi']:.3f}" if best else "no feasible point yet"
        print(f"step {step[0]:2d}  k_phi {c['k_phi']:7.2f}  k_psi {c['k_psi']:7.3f}  L {L:.4f}  PL {PL:.4f} s/m  "
              f"{pattern:<15s} {'ok ' if feasible else 'L<1' if L < a.min_lift else 'bad'}  J {J:+.4f}  | {bt}  "
              f"(status {lat * 1e3:.1f} ms, eval {time.monotonic() - t0:.2f} s)", flush=True)
        return J

    def golden(name, lo, hi, n):
        """Maximises evaluate(name, .) over [lo, hi] with n >= 2 evaluations; returns the argmax seen."""
        x1, x2 = hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo)
        f1, f2 = evaluate(name, x1), evaluate(name, x2)
        done = 2
        while done < n and step[0] < a.iterations:
            if f1 >= f2:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - GOLDEN * (hi - lo)
                f1 = evaluate(name, x1)
            else:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + GOLDEN * (hi - lo)
                f2 = evaluate(name, x2)
            done += 1
        return x1 if f1 >= f2 else x2

    names = ["k_psi", "k_phi"] if a.k_phi else ["k_psi"]
    ranges = {"k_psi": list(a.k_psi_range), "k_phi": list(a.k_phi_range)}
    J0 = evaluate("k_psi", current["k_psi"])  # step 1: the starting point, as a baseline
    start_pl = best[0] if best else None
    r = 0
    while a.iterations - step[0] >= 2:
        name = names[r % len(names)]
        n = max(2, min(a.round, a.iterations - step[0]))
        current[name] = golden(name, *ranges[name], n)
        # next round on this coordinate: a narrower bracket around the result
        lo, hi = ranges[name]
        w = (hi - lo) * 0.5
        ranges[name] = [max(lo, current[name] - w / 2), min(hi, current[name] + w / 2)]
        r += 1

    if best is None:
        print(f"no feasible point found (L >= {a.min_lift}) in {step[0]} evaluations")
        final = base
    else:
        final = best[2]
        print(f"best: k_phi {final['k_phi']:.3f} k_psi {final['k_psi']:.3f} (k_theta {final['k_theta']:.1f}, "
              f"m_max {final['m_max']:.2f}): PL {best[0]:.4f} s/m, L {best[1]:.4f}"
              + (f" (start: PL {start_pl:.4f})" if start_pl is not None else f" (start infeasible, J {J0:+.4f})")
              + f"; {step[0]} evaluations, {time.monotonic() - t_start:.1f} s")
    if not a.no_apply_best:
        st, lat = tuner.command(final, a.timeout)
        print(f"applied best: accepted={st.accepted} at step {st.applied_at_step} ({lat * 1e3:.1f} ms)")
    return 0 if best is not None else 2


if __name__ == "__main__":
    sys.exit(main())
