"""A client the node lost for longer than its lease is heard again when it comes back (issue #15
§4: from minute 30 of the hour-long soak of 2026-12-17 the node heard none of its three
long-lived clients). The tuner of the soak (tests/interop/support/soak_clients.py), an rclpy
participant with Fast DDS's 20 s lease, is stopped (SIGSTOP) for STOP_S seconds, so that the
node's RustDDS times it out, then continued: every command and parameter change it sends
afterwards must be answered, as before the stop. Unpatched, RustDDS restored the client's
endpoints from its discovery attic but never matched the node's readers and writers with them
again, so nothing it sent after the stop was heard (vendor/README.md, fix 3).

Nothing here is timed: the pauses only make the lease run out; what is checked is answers.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO

pytestmark = pytest.mark.dds

CLIENTS = REPO / "tests" / "interop" / "support" / "soak_clients.py"
BEFORE_S = 15.0  # the tuner's first answers
STOP_S = 30.0  # past the 20 s lease (RustDDS allows no tolerance)
AFTER_S = 35.0  # enough for several answers once it is matched again (3 s and 10 s waits)


def test_a_client_timed_out_by_its_lease_is_heard_again(start_node, tmp_path):
    node = start_node("--rate", "1.0", duration=BEFORE_S + STOP_S + AFTER_S + 60)
    log = open(tmp_path / "tune.log", "w")
    secs = BEFORE_S + STOP_S + AFTER_S
    tuner = subprocess.Popen([sys.executable, str(CLIENTS), "tune", str(secs), "4"], stdout=log,
                             stderr=subprocess.STDOUT, cwd=REPO)
    try:
        time.sleep(BEFORE_S)
        tuner.send_signal(signal.SIGSTOP)
        time.sleep(STOP_S)
        tuner.send_signal(signal.SIGCONT)
        tuner.wait(timeout=secs + 120)
    finally:
        if tuner.poll() is None:
            tuner.kill()
        log.close()
    out = (tmp_path / "tune.log").read_text()
    print(out[-3000:])
    results = [json.loads(line[len("RESULT "):]) for line in out.splitlines() if line.startswith("RESULT ")]
    assert results, f"the tuner wrote no result:\n{out[-3000:]}"
    r = results[0]
    assert node.alive(), node.log_tail()
    # The tuner's times count from the end of its set-up (matching, services), which came
    # before the stop or during it: it was continued at BEFORE_S + STOP_S or earlier on its clock.
    resumed = BEFORE_S + STOP_S
    assert r["commands_answered"] > 0 and r["params_answered"] > 0, r
    late = [u for u in r["unanswered"] if u["at_s"] > resumed + 10.0]
    assert not late, f"unanswered after the client came back: {late}"
    assert r["last_answered_s"] is not None and r["last_answered_s"] > resumed + 5.0, r
