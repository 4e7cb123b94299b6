#!/usr/bin/env python3
"""Where one case's whole-process time goes: start-up, set-up and output, and the case's work.

Runs, in turn and RUNS times each (interleaved, so a drift of the machine's speed hits all alike):
an empty process (`/bin/true`), `flapwing --version` (start-up: exec, dynamic loading,
relocations, the runtime, clap), `flapwing simulate --json` of the case for 2 wingbeats (start-up
plus set-up, analysis and output of almost no work) and for the protocol's 40, and reads each
finished child's own accounting (`wait4`: user + system CPU, minor page faults). Prints the
medians and the differences, and `flapwing bench`'s in-process figures for the same case.

    python3 benches/process_cost.py [--runs 101] [--exe target/release/flapwing]
            [--k-phi K --k-theta K --k-psi K --m-max M]          # default: R3

CPU time, not wall time, is the figure to compare on a shared machine: a short process's wall
time under load is mostly waiting for a processor.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time


def run_once(cmd):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        sys.exit(f"{' '.join(cmd)} failed (status {status})")
    return ru.ru_utime + ru.ru_stime, wall, ru.ru_minflt


def main():
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=101)
    ap.add_argument("--exe", default=os.path.join(repo, "target", "release", "flapwing"))
    ap.add_argument("--k-phi", default="33.92")
    ap.add_argument("--k-theta", default="1410.0")
    ap.add_argument("--k-psi", default="8.0")
    ap.add_argument("--m-max", default="21.0")
    args = ap.parse_args()
    case = ["--k-phi", args.k_phi, "--k-theta", args.k_theta, "--k-psi", args.k_psi,
            "--m-max", args.m_max]
    sim = [args.exe, "simulate", "--json", *case]
    commands = {
        "empty process (/bin/true)": ["/bin/true"],
        "flapwing --version": [args.exe, "--version"],
        "simulate --json, 2 wingbeats": sim + ["--beats", "2", "--eval-beats", "1"],
        "simulate --json, 40 wingbeats": sim,
    }
    samples = {name: [] for name in commands}
    for i in range(args.runs + 2):
        for name, cmd in commands.items():
            r = run_once(cmd)
            if i >= 2:  # two warm-up rounds
                samples[name].append(r)
    med = {}
    print(f"{args.runs} runs each, interleaved; medians")
    print(f"{'':34} {'CPU ms':>8} {'wall ms':>8} {'faults':>7}")
    for name, rs in samples.items():
        cpu, wall, flt = (statistics.median(x) for x in zip(*rs))
        med[name] = cpu
        print(f"{name:34} {1e3 * cpu:8.3f} {1e3 * wall:8.3f} {flt:7.0f}")
    names = list(commands)
    print(f"start-up beyond an empty process      {1e3 * (med[names[1]] - med[names[0]]):8.3f}")
    print(f"set-up, 2 wingbeats and output        {1e3 * (med[names[2]] - med[names[1]]):8.3f}")
    print(f"the other 38 wingbeats                {1e3 * (med[names[3]] - med[names[2]]):8.3f}")
    bench = subprocess.run([args.exe, "bench", *case], check=True, capture_output=True,
                           text=True).stdout
    print("in-process (flapwing bench):")
    for line in bench.splitlines():
        if line.strip().startswith(("simulate", "integration alone", "analysis", "solver work")):
            print("  " + line.strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
