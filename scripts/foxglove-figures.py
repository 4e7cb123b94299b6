#!/usr/bin/env python3
"""The figures of `flapwing node --foxglove` (README, Foxglove section), measured with the
WebSocket clients of tests/foxglove (Foxglove's own @foxglove/ws-protocol):

  cpu      the node at real time and the default publish rate (1000 Hz) for SECONDS, with one
           client subscribed to every channel, and the same run with no client: the CPU of the
           whole process and of the server's thread, from the node's exit summary;
  latency  N parameter sets over the WebSocket (k_psi 9, 10, 9, ...): request -> the answer
           (the value in force, after the loop applied it) and request -> its CommandStatus on
           the /flapwing/command_status channel, p50/p99;
  threads  the same runs as cpu, PAIRS times in turn: every thread of the node, by name, in %
           of a core between 2 s after the start and 1 s before the end (/proc/PID/task/*/
           schedstat, ns), with the client and without; medians over the pairs;
  rtf      the node free-running (--rate max) for SECONDS, with a client subscribed to every
           channel and without, PAIRS times in turn: its real-time factor.

It starts DDS (the node), so it runs in the private loopback-only network namespace:

    scripts/netns-run.sh .venv/bin/python scripts/foxglove-figures.py [--seconds 20] [--pairs 3] [--sets 200]

The machine is shared: figures move with its load; the paired runs keep the comparison fair.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("FLAPWING_BIN", REPO / "target" / "release" / "flapwing"))
FOX = REPO / "tests" / "foxglove"


def start(*args):
    log = tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False)
    p = subprocess.Popen([str(BIN), "node", "--foxglove", "127.0.0.1:0", *map(str, args)], stdout=log,
                         stderr=subprocess.STDOUT, cwd=REPO)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        m = re.search(r"serving Foxglove on (ws://\S+)", Path(log.name).read_text())
        if m:
            return p, log.name, m.group(1)
        if p.poll() is not None:
            break
        time.sleep(0.05)
    p.kill()
    sys.exit(f"the node did not start: {Path(log.name).read_text()}")


def finish(p, log):
    p.wait(timeout=120)
    out = Path(log).read_text()
    if p.returncode != 0:
        sys.exit(f"the node exited {p.returncode}:\n{out}")
    return out


def summary(out):
    rtf = float(re.search(r"simulated s, RTF ([0-9.]+)\)", out).group(1))
    m = re.search(r"process ([0-9.]+) %, server thread ([0-9.]+) % of a core", out)
    return {"rtf": rtf, "process_pct": float(m.group(1)), "server_thread_pct": float(m.group(2))}


def count_client(url, seconds):
    return subprocess.Popen(["node", str(FOX / "ws_client.mjs"), "count", url, str(seconds)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def run(seconds, client, *args):
    p, log, url = start("--duration", seconds, *args)
    c = count_client(url, seconds - 1.5) if client else None
    if c:
        got = json.loads(c.communicate(timeout=seconds + 60)[0].strip().splitlines()[-1])
    s = summary(finish(p, log))
    if c:
        s["messages_received"] = got["messages"]
    return s


def cpu(seconds):
    print(f"== CPU: --rate 1, publish rate 1000 Hz, {seconds} s")
    for client in (True, False):
        s = run(seconds, client)
        who = "one client subscribed to everything" if client else "no client"
        print(f"   {who:38}: process {s['process_pct']:.1f} %, server thread {s['server_thread_pct']:.1f} % of a core"
              + (f" ({s['messages_received']} messages received)" if client else ""))


def thread_times(pid):
    """{tid: (name, seconds on a CPU)} for every thread of `pid` now."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            name = (task / "comm").read_text().strip()
            ns = int((task / "schedstat").read_text().split()[0])
        except (OSError, ValueError, IndexError):
            continue
        out[task.name] = (name, ns * 1e-9)
    return out


def thread_run(seconds, client):
    """% of a core by thread name over the middle of one run (a thread that started or ended
    inside the window counts from its first or to its last sight)."""
    p, log, url = start("--duration", seconds)
    c = count_client(url, seconds - 1.0) if client else None
    time.sleep(2.0)
    t0, a = time.monotonic(), thread_times(p.pid)
    time.sleep(seconds - 3.0)
    t1, b = time.monotonic(), thread_times(p.pid)
    if c:
        c.communicate(timeout=seconds + 60)
    finish(p, log)
    by_name = {}
    for tid, (name, sec) in b.items():
        by_name[name] = by_name.get(name, 0.0) + sec - a.get(tid, (name, 0.0))[1]
    return {n: 100.0 * v / (t1 - t0) for n, v in by_name.items()}


def threads(seconds, pairs):
    print(f"== CPU by thread, --rate 1, publish rate 1000 Hz, {seconds} s runs, {pairs} pairs in turn "
          f"(load {os.getloadavg()[0]:.1f})")
    with_c, without = [], []
    for _ in range(pairs):
        with_c.append(thread_run(seconds, True))
        without.append(thread_run(seconds, False))
    names = sorted({n for r in with_c + without for n in r},
                   key=lambda n: -statistics.median(r.get(n, 0.0) for r in with_c))
    print(f"   {'thread':16} {'client':>8} {'none':>8}   (% of a core, median; runs with a client)")
    for n in names:
        a = [r.get(n, 0.0) for r in with_c]
        b = [r.get(n, 0.0) for r in without]
        if max(a + b) < 0.05:
            continue
        print(f"   {n:16} {statistics.median(a):8.2f} {statistics.median(b):8.2f}   "
              f"({', '.join(f'{x:.2f}' for x in a)})")
    tot = lambda rs: statistics.median(sum(r.values()) for r in rs)  # noqa: E731
    print(f"   {'all threads':16} {tot(with_c):8.2f} {tot(without):8.2f}   (load now {os.getloadavg()[0]:.1f})")


def percentile(xs, q):
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, int(round(q / 100 * len(s) + 0.5)) - 1))]


def latency(n):
    print(f"== parameter set -> answer / -> CommandStatus over the WebSocket, {n} sets, --rate 1")
    p, log, url = start("--duration", 600)
    steps = [{"op": "watch", "topics": ["/flapwing/command_status"]}, {"op": "wait", "s": 0.5}]
    for i in range(n):
        steps.append({"op": "set", "name": "k_psi", "value": 9.0 + i % 2, "typed": True})
        steps.append({"op": "wait", "s": 0.02})  # its CommandStatus arrives meanwhile
    f = Path(tempfile.mkstemp(suffix=".json")[1])
    f.write_text(json.dumps(steps))
    r = subprocess.run(["node", str(FOX / "node_client.mjs"), "session", url, str(f)], capture_output=True, text=True,
                       cwd=REPO, timeout=600)
    p.terminate()
    finish(p, log)
    if r.returncode != 0:
        sys.exit(r.stderr)
    events = json.loads(r.stdout.strip().splitlines()[-1])["events"]
    to_answer, to_status = [], []
    for i, e in enumerate(events):
        if e["kind"] != "sent" or e["op"] != "set":
            continue
        rest = events[i + 1:]
        answer = next(x for x in rest if x["kind"] == "parameterValues" and x["id"] == e["id"])
        status = next(x for x in rest if x["kind"] == "message" and x["topic"] == "/flapwing/command_status")
        to_answer.append(answer["t"] - e["t"])
        to_status.append(status["t"] - e["t"])
    for what, xs in [("answer", to_answer), ("CommandStatus", to_status)]:
        print(f"   -> {what:14}: p50 {percentile(xs, 50):.2f} ms, p99 {percentile(xs, 99):.2f} ms, max {max(xs):.2f} ms "
              f"({len(xs)} sets)")


def rtf(seconds, pairs):
    print(f"== free-running RTF (--rate max), {seconds} s runs, {pairs} pairs in turn")
    with_c, without = [], []
    for _ in range(pairs):
        with_c.append(run(seconds, True, "--rate", "max"))
        without.append(run(seconds, False, "--rate", "max"))
    for what, runs in [("with a client", with_c), ("without", without)]:
        r = [s["rtf"] for s in runs]
        print(f"   {what:14}: RTF median {statistics.median(r):.3f} (runs {', '.join(f'{x:.3f}' for x in r)})")
    ratios = [a["rtf"] / b["rtf"] for a, b in zip(with_c, without)]
    print(f"   ratio with/without, pair by pair: median {statistics.median(ratios):.3f} "
          f"({', '.join(f'{x:.3f}' for x in ratios)})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--sets", type=int, default=200)
    ap.add_argument("which", nargs="*", default=["cpu", "latency", "rtf"],
                    help="cpu, latency, rtf (the default: all three), threads")
    a = ap.parse_args()
    if "cpu" in a.which:
        cpu(a.seconds)
    if "threads" in a.which:
        threads(a.seconds, a.pairs)
    if "latency" in a.which:
        latency(a.sets)
    if "rtf" in a.which:
        rtf(min(a.seconds, 10.0), a.pairs)


if __name__ == "__main__":
    main()
