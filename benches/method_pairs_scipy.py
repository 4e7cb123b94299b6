#!/usr/bin/env python3
"""Which Runge-Kutta pair reaches L and PL to 1e-6 cheapest on the wing? SciPy's RK45
(Dormand-Prince 5(4), flapwing's pair) against DOP853 (Dormand-Prince 8(5,3)), each stepping
blind over the lift switch (the regularised switch, as flapwing's default) and with the switch
located (terminal events at omega_z = 0, restarted on the far side; the regularised switch
only from rest until the state clears its band, and where the motion slides).

The model is benches/scipy_baseline.py's. Prints, per pair and tolerance, the evaluations, the
steps, the wall time and the relative errors of L and PL against DOP853 at rtol 1e-12.

    .venv/bin/python benches/method_pairs_scipy.py [--case r3|b3|...] [--rtols 1e-5,1e-6,1e-7]
"""

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_baseline as sb  # noqa: E402


def model(coeffs):
    """scipy_baseline's model with the lift side forceable: side[0] = +1, -1, or 0 (its own
    regularised switch)."""
    side = [0]
    src = Path(sb.__file__).read_text().replace(
        "s = math.tanh(wz / (delta * w))",
        "s = SIDE[0] if SIDE[0] else math.tanh(wz / (delta * w))")
    ns = {"__name__": "variant", "SIDE": side}
    exec(compile(src, sb.__file__, "exec"), ns)
    rhs, outputs, info = ns["make_model"](*coeffs)
    return rhs, outputs, info, side


def window_means(segments, outputs, info, side):
    """L and PL over t = [30, 40) at 512 samples per beat, each sample on its segment's side."""
    t_s = np.arange(30 * 512, 40 * 512) / 512
    lift = power = 0.0
    j = 0
    for t in t_s:
        while segments[j][1] < t:
            j += 1
        _, _, sol, s = segments[j]
        side[0] = s
        l, p = outputs(float(t), list(sol(t)))
        lift += l
        power += p
    side[0] = 0
    return lift / len(t_s) / info["half_weight_n"], lift / power


def run(coeffs, method, rtol, locate):
    rhs, outputs, info, side = model(coeffs)
    t, y, nfev, steps, segments = 0.0, np.zeros(6), 0, 0, []
    t0 = time.perf_counter()
    while t < sb.BEATS:
        events = None
        if locate and side[0] == 0:
            def clear(t, y):
                return abs(y[5]) - 20 * sb.SWITCH_WIDTH * math.hypot(y[3], y[5]) - 1e-300
            clear.terminal, clear.direction = True, 1
            events = clear
        elif locate:
            sign = side[0]

            def cross(t, y):
                return y[5] * sign
            cross.terminal, cross.direction = True, -1
            events = cross
        sol = solve_ivp(rhs, (t, float(sb.BEATS)), y, method=method, rtol=rtol,
                        atol=rtol * 1e-3, dense_output=True, max_step=sb.MAX_STEP, events=events)
        nfev += sol.nfev
        steps += len(sol.t) - 1
        segments.append((t, sol.t[-1], sol.sol, side[0]))
        if sol.status == 1:
            te, ye = sol.t_events[0][0], sol.y_events[0][0].copy()
            if side[0] == 0:
                side[0] = 1 if ye[5] > 0 else -1
            else:
                ye[5] = 0.0
                side[0] = -side[0]
                nfev += 1
                if rhs(te, ye)[5] * side[0] <= 0:
                    side[0] = 0  # both sides push onto the surface: slide on the blend
            t, y = te, ye
        else:
            t = sol.t[-1]
    wall = time.perf_counter() - t0
    side[0] = 0
    lift, pl = window_means(segments, outputs, info, side)
    return lift, pl, nfev, steps, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=sorted(sb.CASES), default="r3")
    ap.add_argument("--rtols", default="1e-5,1e-6,1e-7")
    a = ap.parse_args()
    coeffs = sb.CASES[a.case]
    ref = run(coeffs, "DOP853", 1e-12, False)
    print(f"case {a.case}: reference DOP853 at rtol 1e-12: L {ref[0]:.10f}, PL {ref[1]:.10f}")
    for locate in (False, True):
        for method in ("RK45", "DOP853"):
            for rtol in (float(r) for r in a.rtols.split(",")):
                lift, pl, nfev, steps, wall = run(coeffs, method, rtol, locate)
                print(f"{'located' if locate else 'blind  '} {method:6s} rtol {rtol:.0e}: "
                      f"{nfev:6d} evaluations, {steps:5d} steps, {wall:6.2f} s; "
                      f"L {abs(lift / ref[0] - 1):.1e}, PL {abs(pl / ref[1] - 1):.1e}",
                      flush=True)


if __name__ == "__main__":
    main()
