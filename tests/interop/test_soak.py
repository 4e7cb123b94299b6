"""The soak of benches/soak.sh, three minutes of it (issue #15 §4): the node recording at
--rate 1.0 while a tuner alternates commands and parameter changes, an injector sends bad
commands at 1 kHz, subscribers come and go and participants leave with and without a goodbye.

It fails if:
  - any command sent did not reach the node, or reached it without an answer (counted in the
    recording: every /flapwing/command has its CommandStatus), or a tuning change is neither
    answered nor in force;
  - the recording is unfinished, damaged (`inspect --verify`), incomplete by the node's own
    count, or does not rerun to identical bytes (`replay --to-node`);
  - memory: the node's peak RSS after the first minute exceeds its RSS at one minute by more
    than GROWTH_BOUND_MB. Measured over minutes 1-3 on 2026-12-18, with RustDDS's caches of
    remote endpoints bounded (vendor/README.md, fixes 5, 7, 9, 10; docs/soak.md): 0.6 MB in this
    test (load 10), 1.4 MB in a 22-minute soak (load 14-20), 1.9 MB in the hour before fixes 7-10
    (22 MB on 2026-12-17, before fix 5, when the churn grew the node 6-10 MB a minute). The
    bound is four times the largest of those and holds a recorder split's step (about 4 MB at
    most seen) with room: it fails a leak per message (5000 messages a second leaking 100 bytes
    each is 30 MB a minute) or a churn leak of 20 kB per subscription (the soak makes about 300
    a minute), never the noise of a shared machine. Memory, not time: nothing here is timed.

Runs benches/soak.sh in its own nested network namespace (no other test's participants).
"""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from conftest import REPO, require_netns

pytestmark = pytest.mark.dds

MINUTES = 3
GROWTH_BOUND_MB = 8.0


def test_three_minute_soak(tmp_path):
    require_netns()
    env = dict(os.environ, SOAK_MAX_GROWTH_MB=str(GROWTH_BOUND_MB), SOAK_WARMUP_MIN="1")
    env.pop("FLAPWING_SOAK_STAGE", None)
    p = subprocess.run([str(REPO / "benches" / "soak.sh"), str(MINUTES), str(tmp_path)], env=env, cwd=REPO,
                       capture_output=True, text=True, timeout=MINUTES * 60 + 600)
    print(p.stdout[-4000:])
    summary = tmp_path / "summary.json"
    assert summary.exists(), f"the soak wrote no summary (exit {p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    s = json.loads(summary.read_text())
    c, r, m = s["commands"], s["recording"], s["memory"]
    assert c["sent"] > 0 and c["received"] == c["sent"], c
    assert c["answered"] == c["received"], c
    assert r["finished"] is True and r["verify_exit"] == 0, r
    assert r["rerun_exit"] == 0 and r["rerun_compared"] > 0 and r["rerun_identical"] == r["rerun_recorded"], r
    assert m["growth_after_warmup_kb"] < GROWTH_BOUND_MB * 1024, m
    assert s["ok"], s["failures"]
    assert p.returncode == 0, p.stderr[-3000:]
