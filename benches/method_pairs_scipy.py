#!/usr/bin/env python3
"""Which Runge-Kutta pair reaches L and PL to 1e-6 cheapest on the wing? SciPy's RK45
(Dormand-Prince 5(4), flapwing's pair) against DOP853 (Dormand-Prince 8(5,3)), Tsitouras 5(4)
(Tsit5) and Verner's "efficient" 6(5) (Vern6), the last two as custom tableaux, each stepping
blind over the lift switch (the regularised switch, as flapwing's default) and with the switch
located (terminal events at omega_z = 0, restarted on the far side; the regularised switch
only from rest until the state clears its band, and where the motion slides).

The model is benches/scipy_baseline.py's. Prints, per pair and tolerance, the evaluations, the
steps, the wall time and the relative errors of L and PL against DOP853 at rtol 1e-12.

    .venv/bin/python benches/method_pairs_scipy.py [--case r3|b3|...] [--rtols 1e-5,1e-6,1e-7]
        [--methods RK45,Tsit5,Vern6,DOP853] [--blind-only] [--random N [--seed S]]
"""

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.integrate._ivp.rk import RungeKutta

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_baseline as sb  # noqa: E402


class Tsit5(RungeKutta):
    """Tsitouras 5(4), FSAL, 7 stages (Ch. Tsitouras, Comput. Math. Appl. 62 (2011) 770-775),
    with its fourth-order interpolant."""
    order, error_estimator_order, n_stages = 5, 4, 6
    C = np.array([0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0])
    A = np.array([
        [0, 0, 0, 0, 0, 0],
        [0.161, 0, 0, 0, 0, 0],
        [-0.008480655492356989, 0.335480655492357, 0, 0, 0, 0],
        [2.8971530571054935, -6.359448489975075, 4.3622954328695815, 0, 0, 0],
        [5.325864828439257, -11.748883564062828, 7.4955393428898365, -0.09249506636175525, 0,
         0],
        [5.86145544294642, -12.92096931784711, 8.159367898576159, -0.071584973281401,
         -0.028269050394068383, 0]])
    B = np.array([0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742,
                  -3.290069515436081, 2.324710524099774])
    E = np.array([-0.00178001105222577714, -0.0008164344596567469, 0.007880878010261995,
                  -0.1447110071732629, 0.5823571654525552, -0.45808210592918697,
                  0.015151515151515152])
    P = np.array([  # b_i(x) = sum_j P[i, j] x^(j+1)
        [1.0, -2.763706197274826, 2.9132554618219126, -1.0530884977290216],
        [0.0, 0.13169999999999998, -0.2234, 0.1017],
        [0.0, 3.9302962368947516, -5.941033872131505, 2.490627285651253],
        [0.0, -12.411077166933676, 30.33818863028232, -16.548102889244902],
        [0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
        [0.0, -27.896526289197286, 65.09189467479366, -34.87065786149661],
        [0.0, 1.5, -4.0, 2.5]])


def hermite_p(b):
    """The cubic Hermite interpolant on y, f at both ends of the step as SciPy's P (for a pair
    whose own interpolant needs extra stages): enough for the window's means to ~1e-9."""
    p = np.zeros((len(b) + 1, 3))
    p[:-1, 1], p[:-1, 2] = 3 * b, -2 * b
    p[0] += [1.0, -2.0, 1.0]
    p[-1] += [0.0, -1.0, 1.0]
    return p


class Vern6(RungeKutta):
    """Verner's "most efficient" 6(5), 9 stages, FSAL (J. H. Verner, Numer. Algorithms 53
    (2010) 383-396); dense output by cubic Hermite (its own interpolant needs three stages more)."""
    order, error_estimator_order, n_stages = 6, 5, 8
    C = np.array([0.0, 0.06, 0.09593333333333333, 0.1439, 0.4973, 0.9725, 0.9995, 1.0])
    A = np.zeros((8, 8))
    A[1, 0] = 0.06
    A[2, :2] = [0.019239962962962962, 0.07669337037037037]
    A[3, :3] = [0.035975, 0.0, 0.107925]
    A[4, :4] = [1.318683415233148, 0.0, -5.042058063628562, 4.220674648395414]
    A[5, :5] = [-41.87259166432751, 0.0, 159.43256216313749, -122.11921356501003,
                5.531743066200054]
    A[6, :6] = [-54.430156935316504, 0.0, 207.06725136501846, -158.61081378459, 6.991816585950242,
                -0.018597231062203234]
    A[7, :7] = [-54.66374178728198, 0.0, 207.95280625538937, -159.2889574744995,
                7.018743740796944, -0.018338785905045722, -0.0005119484997882099]
    B = np.array([0.03438957868357036, 0.0, 0.0, 0.25826245556335037, 0.42093711896735373,
                  4.40539646966931, -176.48311902429865, 172.36413340141507])
    E = np.array([0.014710097800254537, 0.0, 0.0, -0.033151232611697925, 0.04853110633560249,
                  -3.5988172446704234, 176.48311902429865, -172.97125289059287,
                  0.056861139440475694])
    P = hermite_p(B)


METHODS = {"RK45": "RK45", "DOP853": "DOP853", "Tsit5": Tsit5, "Vern6": Vern6}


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
    ap.add_argument("--methods", default="RK45,DOP853")
    ap.add_argument("--blind-only", action="store_true", help="skip the located runs")
    ap.add_argument("--random", type=int, metavar="N",
                    help="N cases of Table 4.1's box (scipy_baseline's --random) instead of --case")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.random:
        cases = [(f"random {i} k = {c[0]:.2f} {c[1]:.1f} {c[2]:.2f}", c)
                 for i, c in enumerate(sb.random_cases(a.random, a.seed))]
    else:
        cases = [(a.case, sb.CASES[a.case])]
    for name, coeffs in cases:
        compare(name, coeffs, a)


def compare(name, coeffs, a):
    ref = run(coeffs, "DOP853", 1e-12, False)
    print(f"case {name}: reference DOP853 at rtol 1e-12: L {ref[0]:.10f}, PL {ref[1]:.10f}")
    for locate in (False,) if a.blind_only else (False, True):
        for method in a.methods.split(","):
            for rtol in (float(r) for r in a.rtols.split(",")):
                lift, pl, nfev, steps, wall = run(coeffs, METHODS[method], rtol, locate)
                print(f"{'located' if locate else 'blind  '} {method:6s} rtol {rtol:.0e}: "
                      f"{nfev:6d} evaluations, {steps:5d} steps, {wall:6.2f} s; "
                      f"L {abs(lift / ref[0] - 1):.1e}, PL {abs(pl / ref[1] - 1):.1e}",
                      flush=True)


if __name__ == "__main__":
    main()
