"""Subscriptions that come and go leave nothing behind in the node (issue #15 §4: the hour-long
soak's node grew about 20 kB per subscription created and destroyed on a topic it publishes).
An rclpy participant creates and destroys subscriptions in rounds, on a topic the node publishes
and on one it does not; the node's `<node>: discovery` line on /diagnostics must count them while
they live (so that the counts are seen to move) and come back to the baseline after: remote
readers, remote writers and topic records (RustDDS kept one record of topic data per remote
endpoint it had ever discovered: vendor/README.md, fix 4), the discovery readers' instances (one
per remote endpoint that ever existed: fix 7), the endpoints kept for participants lost to
their lease (none here) and the samples in the SEDP topics' caches (every announcement and
dispose, read or not, up to 4096 a topic: fix 9). The line's `cached_samples` (all topics)
is not compared: the caches of other topics fill up to their limits and stay there. Entries
are counted, nothing is timed.
"""

from __future__ import annotations

import threading

import pytest

from diagnostic_msgs.msg import DiagnosticArray
from flapwing_msgs.msg import WingState

from conftest import qos, wait_until

pytestmark = pytest.mark.dds

REL = qos(True, 10)
BE = qos(False, 10)
ROUNDS, PER_ROUND = 3, 20
KEYS = ("remote_readers", "remote_writers", "topic_records", "discovery_instances", "attic_endpoints",
        "sedp_samples")


def test_subscriptions_that_come_and_go_leave_no_discovery_state(ros, start_node):
    node = start_node("--rate", "1.0", duration=600)
    lock = threading.Lock()
    latest: dict[str, int] = {}
    reports = [0]

    def on_diag(msg):
        for s in msg.status:
            if s.name.endswith(": discovery"):
                with lock:
                    latest.update({kv.key: int(kv.value) for kv in s.values})
                    reports[0] += 1

    diag = ros.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, REL)

    def counts():
        with lock:
            return {k: latest[k] for k in KEYS} if all(k in latest for k in KEYS) else None

    def after(n):
        """The counts of a report at least n reports after now."""
        with lock:
            want = reports[0] + n
        wait_until(lambda: reports[0] >= want, 60.0, 0.05, f"{n} more /diagnostics reports")
        return counts()

    try:
        wait_until(counts, 60.0, 0.05, "the node's discovery line on /diagnostics")
        # Baseline: two reports in a row that agree (our participant's endpoints all discovered).
        base = wait_until(lambda: (lambda a, b: a if a == b else None)(after(1), after(1)), 60.0,
                          0.0, "steady discovery counts")
        print(f"[churn] baseline {base}")
        for r in range(ROUNDS):
            subs = [ros.node.create_subscription(WingState, topic, lambda m: None, qos)
                    for i in range(PER_ROUND // 2)
                    for topic, qos in (("/flapwing/state", BE), ("/flapwing/churn_unpublished", REL))]
            wait_until(lambda: (counts() or {}).get("remote_readers", 0) >= base["remote_readers"] + PER_ROUND,
                       60.0, 0.05, f"round {r}: the node discovering {PER_ROUND} subscriptions")
            grown = counts()
            print(f"[churn] round {r}: {grown}")
            assert grown["topic_records"] > base["topic_records"], (base, grown)
            assert grown["discovery_instances"] >= base["discovery_instances"] + PER_ROUND, (base, grown)
            for s in subs:
                ros.node.destroy_subscription(s)
            wait_until(lambda: (counts() or {}).get("remote_readers") == base["remote_readers"], 60.0, 0.05,
                       f"round {r}: the node forgetting the subscriptions")
        end = wait_until(lambda: (lambda a, b: a if a == b else None)(after(1), after(1)), 60.0, 0.0,
                         "steady discovery counts")
        print(f"[churn] after {ROUNDS * PER_ROUND} subscriptions: {end}")
        assert end == base, f"left behind: baseline {base}, after {end}"
        assert node.alive(), node.log_tail()
    finally:
        ros.node.destroy_subscription(diag)
