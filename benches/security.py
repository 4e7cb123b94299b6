#!/usr/bin/env python3
"""DDS Security's cost, secure against plain, side by side: the Fast DDS client
(tests/security/fastdds_client.cpp) against `flapwing node`, both with the enclaves of a
scripts/make-keystore.sh keystore (/tuner, /flapwing) or both without, in alternating pairs
(ABBA) so that both see the same host load. Per run, on a fresh domain and a fresh node:

  discovery   the client's participant creation -> its first ~/state sample (s)
  latency     command -> its ~/command_status, one command at a time (ms; the first command,
              which waits for matching, is left out)
  node CPU    the node's user+system CPU while the client reads ~/state (% of one core)

    benches/security.py [--pairs 4] [--commands 200] [--listen 10] [--rate 1.0]

Needs root (it runs itself in scripts/netns-run.sh's private namespace), a node built with
`--features security` (target/release/flapwing) and openssl, g++, libfastrtps-dev
(scripts/build-fastdds-client.sh installs the last two). Prints one line per run, then the
medians and secure/plain ratios.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NODE = os.path.join(ROOT, "target", "release", "flapwing")
TICK = os.sysconf("SC_CLK_TCK")


def fields(line):
    word, *rest = line.split()
    return word, dict(kv.split("=", 1) for kv in rest if "=" in kv)


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        # Fields after the parenthesised command: utime and stime are the 12th and 13th.
        after = f.read().rsplit(")", 1)[1].split()
    return (int(after[11]) + int(after[12])) / TICK


def percentile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))]


def one_run(args, client, keystore, secure, domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.pop("ROS_SECURITY_ENABLE", None)
    cmd = [NODE, "node", "--rate", args.rate, "--duration", "600"]
    if secure:
        cmd += ["--enclave", os.path.join(keystore, "enclaves", "flapwing")]
    node = subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        if not node.stdout.readline():
            raise RuntimeError("the node did not start")
        # Keep draining stdout so that the node never blocks on a full pipe.
        threading.Thread(target=node.stdout.read, daemon=True).start()
        time.sleep(1.0)
        ccmd = [client, "--domain", str(domain), "--commands", str(args.commands + 1),
                "--listen", str(args.listen), "--timeout", "300"]
        if secure:
            ccmd += ["--enclave", os.path.join(keystore, "enclaves", "tuner")]
        c = subprocess.Popen(ccmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        out = {"lat": []}
        for line in c.stdout:
            word, f = fields(line)
            if word == "first_state":
                out["discovery"] = float(f["seconds"])
            elif word == "listen_start":
                cpu0, t0 = cpu_seconds(node.pid), time.monotonic()
            elif word == "listen_end":
                out["cpu"] = 100 * (cpu_seconds(node.pid) - cpu0) / (time.monotonic() - t0)
                out["samples_per_s"] = int(f["samples"]) / float(f["seconds"])
            elif word == "status" and int(f["index"]) > 0:
                out["lat"].append(float(f["latency_ms"]))
        err = c.stderr.read()
        if c.wait() != 0:
            raise RuntimeError(f"client failed: {err.strip()}")
        return out
    finally:
        node.kill()
        node.wait()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--commands", type=int, default=200)
    ap.add_argument("--listen", type=float, default=10.0)
    ap.add_argument("--rate", default="1.0")
    args = ap.parse_args()
    if os.environ.get("FLAPWING_IN_NETNS") != "1":
        env = dict(os.environ, FLAPWING_IN_NETNS="1")
        sys.exit(subprocess.call([os.path.join(ROOT, "scripts", "netns-run.sh"),
                                  sys.executable, *sys.argv], env=env))
    client = os.path.join(ROOT, subprocess.check_output(
        [os.path.join(ROOT, "scripts", "build-fastdds-client.sh")], text=True).strip())
    tmp = tempfile.mkdtemp(prefix="flapwing-bench-security-")
    try:
        keystore = os.path.join(tmp, "ks")
        subprocess.check_call([os.path.join(ROOT, "scripts", "make-keystore.sh"), keystore],
                              stdout=subprocess.DEVNULL)
        runs = {False: [], True: []}
        domain = 100
        for pair in range(args.pairs):
            order = (False, True) if pair % 2 == 0 else (True, False)
            for secure in order:
                domain += 1
                r = one_run(args, client, keystore, secure, domain)
                runs[secure].append(r)
                print(f"{'secure' if secure else 'plain '} pair {pair}: discovery "
                      f"{r['discovery']:.3f} s, latency p50 {percentile(r['lat'], 0.5):.3f} ms "
                      f"p99 {percentile(r['lat'], 0.99):.3f} ms, node CPU {r['cpu']:.1f} % "
                      f"({r['samples_per_s']:.0f} states/s read), load "
                      f"{os.getloadavg()[0]:.1f}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    def summary(secure):
        rs = runs[secure]
        lat = [x for r in rs for x in r["lat"]]
        return {
            "discovery (s, median of runs)": statistics.median(r["discovery"] for r in rs),
            "latency p50 (ms, all commands)": percentile(lat, 0.5),
            "latency p99 (ms, all commands)": percentile(lat, 0.99),
            "node CPU (% of a core, median)": statistics.median(r["cpu"] for r in rs),
        }

    plain, secure = summary(False), summary(True)
    print(f"== {args.pairs} pairs, {args.commands} commands each, --rate {args.rate}, "
          f"listen {args.listen} s: plain | secure | secure/plain")
    for k in plain:
        print(f"{k}: {plain[k]:.3f} | {secure[k]:.3f} | {secure[k] / plain[k]:.2f}")


if __name__ == "__main__":
    main()
