"""SciPy baseline for the 1000-case sweep of thesis §3.2, on a sample of the grid.

Runs `scipy_baseline.simulate` (the same model in SciPy, RK45 at rtol 1e-6) on every K-th case of
the grid k_theta 30..2010 step 20 x k_psi 2..20 step 2 (flapwing's case order: k_theta fastest),
prints the time of the sample and the single-core time extrapolated to all 1000 cases, and, given
a flapwing sweep CSV, the largest relative difference in L over the sampled regular cases. With
--run-rust it first runs the whole default sweep with target/release/flapwing (all cores), times
the process and reads its peak memory, compares with that CSV, and prints the ratio of the
extrapolated SciPy time on as many processes as flapwing had cores to flapwing's.

    .venv/bin/python benches/sweep_sample_scipy.py --every 53 [--rust-csv sweep.csv | --run-rust]
"""

import argparse
import csv
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_baseline as sb  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--every", type=int, default=53, help="sample every K-th case (default 53, co-prime with the 100 k_theta values so the sample spreads over both axes)")
    ap.add_argument("--rust-csv", type=Path, help="flapwing sweep CSV of the same grid")
    ap.add_argument("--run-rust", action="store_true",
                    help="run the default sweep with target/release/flapwing first (timed)")
    a = ap.parse_args()
    rust_wall = None
    if a.run_rust:
        exe = Path(__file__).resolve().parent.parent / "target" / "release" / "flapwing"
        a.rust_csv = Path(tempfile.mkdtemp()) / "sweep.csv"
        t0 = time.perf_counter()
        subprocess.run([str(exe), "sweep", "--out", str(a.rust_csv)], check=True,
                       capture_output=True)
        rust_wall = time.perf_counter() - t0
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"flapwing sweep (1000 cases, {os.cpu_count()} cores): {rust_wall:.2f} s wall, "
              f"peak memory {peak_mib:.0f} MiB", flush=True)
    grid = [(33.92, 30.0 + 20.0 * (i % 100), 2.0 + 2.0 * (i // 100), 21.0) for i in range(1000)]
    rust = {}
    if a.rust_csv:
        for row in csv.DictReader(a.rust_csv.open()):
            rust[int(row["index"])] = row
    t0 = time.perf_counter()
    worst = 0.0
    n = 0
    for i in range(0, 1000, a.every):
        res, _, _ = sb.simulate(grid[i], "inertia-implied")
        n += 1
        line = f"case {i:4d} k_theta {grid[i][1]:6.0f} k_psi {grid[i][2]:4.0f}: L {res['lift_to_weight']:.6f}  {res['wall_total_s']:.2f} s  {res['nfev']} evaluations"
        if i in rust and rust[i]["pattern"] != "erratic":
            d = abs(float(rust[i]["lift_to_weight"]) - res["lift_to_weight"]) / abs(res["lift_to_weight"])
            worst = max(worst, d)
            line += f"  (flapwing L rel. diff {d:.1e})"
        print(line, flush=True)
    total = time.perf_counter() - t0
    print(f"SciPy: {n} sampled cases in {total:.1f} s, {total / n:.2f} s per case;"
          f" 1000 cases extrapolate to {1000 * total / n:.0f} s on one core")
    if rust:
        print(f"largest relative difference in L against flapwing over sampled regular cases: {worst:.1e}")
    if rust_wall:
        cores = os.cpu_count() or 1
        scipy_parallel = 1000 * total / n / cores
        print(f"SciPy on {cores} processes (extrapolated): {scipy_parallel:.0f} s; "
              f"flapwing {rust_wall:.2f} s: ratio {scipy_parallel / rust_wall:.0f}")


if __name__ == "__main__":
    main()
