"""The node's `<node>: memory` line on /diagnostics (issue #15 §4): its resident memory and its
heap's bytes in use and freed-but-held by glibc's arenas, so that a soak tells live growth from
the allocator's (docs/soak.md). The figures are checked against each other and against the
node's own /proc entry, never against time.
"""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from diagnostic_msgs.msg import DiagnosticArray

from conftest import qos, wait_until

pytestmark = pytest.mark.dds

KEYS = ("resident_bytes", "heap_in_use_bytes", "heap_free_held_bytes", "heap_arena_bytes")


def vm_rss_bytes(pid: int) -> int | None:
    """VmRSS of pid or of its flapwing child (the node may run under a wrapper)."""
    for p in [pid] + [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]:
        status = Path(f"/proc/{p}/status").read_text()
        if "Name:\tflapwing" in status:
            return next(int(l.split()[1]) * 1024 for l in status.splitlines() if l.startswith("VmRSS:"))
    return None


def test_memory_line_reports_resident_and_heap(ros, start_node):
    node = start_node("--rate", "1.0", duration=120)
    lock = threading.Lock()
    lines: list[dict[str, int]] = []

    def on_diag(msg):
        for s in msg.status:
            if s.name.endswith(": memory"):
                with lock:
                    lines.append({kv.key: int(kv.value) for kv in s.values})

    diag = ros.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos(True, 10))
    try:
        wait_until(lambda: len(lines) >= 3, 60.0, 0.05, "three memory lines on /diagnostics")
        rss_now = vm_rss_bytes(node.proc.pid)
    finally:
        ros.node.destroy_subscription(diag)
    with lock:
        last = lines[-1]
    print(f"[memory] {last}, VmRSS read here {rss_now}")
    assert all(k in last for k in KEYS), last
    # A running node holds megabytes: a figure of zero would be a line that reads nothing.
    assert last["resident_bytes"] > 1 << 20, last
    assert last["heap_in_use_bytes"] > 1 << 20, last
    # The arenas hold what is in them, in use or free (large chunks are mmap'd outside them).
    assert last["heap_arena_bytes"] >= last["heap_free_held_bytes"], last
    if rss_now is not None:
        # The same process: the line's figure and /proc's, a second apart, within a factor of 2.
        assert rss_now / 2 < last["resident_bytes"] < rss_now * 2, (last, rss_now)
