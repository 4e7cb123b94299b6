#!/usr/bin/env python3
"""SciPy baseline of the flapwing model: benchmark reference and independent check.

The same model as the Rust crate (Yi Qin 2014, three-Euler-angle flapping wing with
quasi-steady blade-element aerodynamics), written the plain way: a scalar `rhs(t, y)` for
`scipy.integrate.solve_ivp`, nothing vectorised over time. The specification is the Rust code
(src/model/*.rs, src/analysis/protocol.rs and summary.rs) and params/defaults.yaml.

Non-dimensional time t_hat = f t, state y = [phi, theta, psi, wx_hat, wy_hat, wz_hat] with
w_hat = w / f (wing-frame angular velocity), torques divided by I_xx f^2.

Usage:
    python benches/scipy_baseline.py [--case r3|r1|r2|r4|a3|b3] [--k-phi K] [--k-theta K]
        [--k-psi K] [--m-max M] [--chord inertia-implied|printed-r1] [--json] [--compare-rust]
        [--rust-runs N] [--scipy-runs N] [--exe PATH] [--vs-exe PATH] [--random N [--seed S]]

Times: SciPy's run (model set-up, integration, sampling) inside this interpreter, wall and CPU
(`time.process_time`); flapwing as a whole `simulate --json` process, wall and CPU (the child's
own user + system time, `os.wait4`). The CPU ratio is the one to quote on a loaded machine.
`--vs-exe` times a second flapwing binary (e.g. the release before) in turn with the first, in
the same run, so that both ratios share SciPy's figure and the machine's state.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
from statistics import median

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares
from scipy.special import betaln

# One whole process's CPU (the child's own accounting, wait4), wall time and faults.
from process_cost import run_once

TAU = 2.0 * math.pi

# ---------------------------------------------------------------------------------------------
# Parameters (params/defaults.yaml, SI)
# ---------------------------------------------------------------------------------------------

CASES = {  # (k_phi, k_theta, k_psi, m_max); Tables 3.1, 4.2, 4.3
    "r1": (33.92, 70.0, 2.0, 21.0),
    "r2": (33.92, 210.0, 14.0, 21.0),
    "r3": (33.92, 1410.0, 8.0, 21.0),
    "r4": (33.92, 1800.0, 4.0, 21.0),
    "a3": (113.68, 50000.0, 21.5, 21.0),
    "b3": (120.24, 1388.6, 11.31, 21.0),
}

FLAP_FREQUENCY = 240.0  # f, Hz
INSECT_MASS = 2.0e-6  # m, kg
GRAVITY = 9.81  # g, m/s^2
WING_LENGTH = 3.0e-3  # R, m
MEAN_CHORD = 0.97e-3  # c_bar, m
WING_THICKNESS = 4.5e-7  # h, m
WING_DENSITY = 1200.0  # rho_w, kg/m^3
R1_HAT = 0.45  # printed r1_hat
COM_SPAN = 1.5e-3  # r_com, m
COM_CHORD = 0.485e-3  # c_com, m
# Table 2.1 inertia (value column moved back one row): TABLE_2_1_INERTIA, kg m^2
IXX, IYY, IZZ, IYZ = 6.77e-15, 6.53e-16, 5.82e-15, 1.64e-15
AIR_DENSITY = 1.23  # kg/m^3
C_RD = 5.0  # rotational damping coefficient
Z0_HAT = 0.0  # rotation axis position (leading edge)
SWITCH_WIDTH = 1e-3  # delta of the regularised lift switch

BEATS = 40
EVAL_BEATS = 10
SAMPLES_PER_BEAT = 512
RTOL, ATOL, MAX_STEP = 1e-6, 1e-9, 0.05

WING_MASS = WING_DENSITY * WING_THICKNESS * MEAN_CHORD * WING_LENGTH  # m_w = rho_w h c R


# ---------------------------------------------------------------------------------------------
# Morphology (thesis §2.3)
# ---------------------------------------------------------------------------------------------

def chord_moment(p, q, n, m):
    """Integral of c_hat^n r_hat^m over [0, 1] for the Beta chord c_hat = r^(p-1)(1-r)^(q-1)/B."""
    return math.exp(betaln(n * (p - 1.0) + m + 1.0, n * (q - 1.0) + 1.0) - n * betaln(p, q))


def plate_inertia(p, q):
    """(I_yy, I_zz, I_yz) of a thin uniform plate with this chord (eqs. 2.25-2.30)."""
    m, r, c = WING_MASS, WING_LENGTH, MEAN_CHORD
    iyy = m * c * c / 3.0 * chord_moment(p, q, 3, 0)
    izz = m * r * r * chord_moment(p, q, 1, 2)
    iyz = m * c * r / 2.0 * chord_moment(p, q, 2, 1)
    return iyy, izz, iyz


def chord_inertia_implied():
    """Beta chord whose plate inertia best fits Table 2.1 (least squares on relative errors)."""
    def resid(x):
        iyy, izz, iyz = plate_inertia(x[0], x[1])
        return [iyy / IYY - 1.0, izz / IZZ - 1.0, iyz / IYZ - 1.0]

    sol = least_squares(resid, [1.5, 1.5], bounds=([1.0, 1.0], [np.inf, np.inf]),
                        method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return float(sol.x[0]), float(sol.x[1])


def chord_printed_r1(r1=R1_HAT):
    """Eqs. 2.18, 2.22-2.23: r2 = 0.929 r1^0.732, (p, q) by the method of moments."""
    r2 = 0.929 * r1 ** 0.732
    k = r1 * (1.0 - r1) / (r2 * r2 - r1 * r1) - 1.0
    return r1 * k, (1.0 - r1) * k


# ---------------------------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------------------------

def make_model(k_phi, k_theta, k_psi, m_max, chord="inertia-implied"):
    """Returns (rhs, outputs, info): rhs(t_hat, y) -> dy/dt_hat; outputs(t_hat, y) -> (F_Z, P_in)
    in SI; info: the derived constants."""
    if chord == "inertia-implied":
        p, q = chord_inertia_implied()
    elif chord == "printed-r1":
        p, q = chord_printed_r1()
    else:
        raise ValueError(f"unknown chord reading {chord!r}")

    f = FLAP_FREQUENCY
    rho, r, c = AIR_DENSITY, WING_LENGTH, MEAN_CHORD
    c1_r2 = chord_moment(p, q, 1, 2)
    c1_r3 = chord_moment(p, q, 1, 3)
    c2_r2 = chord_moment(p, q, 2, 2)
    c2_r1 = chord_moment(p, q, 2, 1)
    c4_r0 = chord_moment(p, q, 4, 0)
    c3_r1 = chord_moment(p, q, 3, 1)
    c_rot = math.pi * (0.75 - Z0_HAT)  # eq. 2.58
    k_force = 0.5 * rho * c * r ** 3 * c1_r2
    k_mxz = 0.5 * rho * c * r ** 4 * c1_r3
    k_my = 0.5 * rho * c * c * r ** 3 * c2_r2
    k_rot = c_rot * rho * c * c * r * r * c2_r1
    k_rd_y = C_RD * rho * c ** 4 * r * c4_r0 / 8.0
    k_rd_z = C_RD * rho * c ** 3 * r * r * c3_r1 / 6.0

    # Non-dimensional inertia J = I / I_xx, y-z block and its inverse.
    jyy, jzz, jyz = IYY / IXX, IZZ / IXX, IYZ / IXX
    det = jyy * jzz - jyz * jyz
    inv_yy, inv_yz, inv_zz = jzz / det, -jyz / det, jyy / det
    torque_scale = 1.0 / (IXX * f * f)  # SI torque -> internal
    wing_weight = WING_MASS * GRAVITY
    gy, gz = COM_SPAN, -COM_CHORD  # r_g = (0, r_com, -c_com)
    m_max_si = TAU * m_max * IXX * f * f  # eq. 2.84
    half_weight = 0.5 * INSECT_MASS * GRAVITY
    alpha_cl = math.radians(7.2)
    alpha_cd = math.radians(9.82)
    delta = SWITCH_WIDTH

    def aero(wx, wy, wz):
        """Aerodynamic force (Fx, Fz) and moment (Mx, My, Mz), wing frame, SI; w in rad/s."""
        rd = -abs(wy) * wy
        mx, my, mz = 0.0, k_rd_y * rd, k_rd_z * rd  # rotational damping (A.5, A.7)
        w2 = wx * wx + wz * wz
        if w2 <= 0.0:
            return 0.0, 0.0, mx, my, mz
        w = math.sqrt(w2)
        alpha = math.acos(min(1.0, max(-1.0, wx / w)))  # angle of attack in [0, pi]
        cl = 0.225 + 1.58 * math.sin(2.13 * alpha - alpha_cl)
        cd = 1.92 - 1.55 * math.cos(2.04 * alpha - alpha_cd)
        s = math.tanh(wz / (delta * w))  # regularised sign(wz), lift direction 'physical'
        fx = w * (cd * wz + s * cl * wx)  # W^2 (C_D e_D + C_L e_L), x
        fz = w * (-cd * wx + s * cl * wz)  # ... z
        d_cop = 0.82 / math.pi * abs(alpha) + 0.05  # eq. 2.51
        force_x = k_force * fx + k_rot * w * wy  # translational + rotational force
        force_z = k_force * fz
        mx += k_mxz * fz
        my += -k_my * d_cop * fx
        mz += -k_mxz * fx
        return force_x, force_z, mx, my, mz

    def rhs(t, y):
        phi, theta, psi, wx, wy, wz = y.tolist() if hasattr(y, "tolist") else y
        st, ct = math.sin(theta), math.cos(theta)
        sp, cp = math.sin(psi), math.cos(psi)
        # Joint axes in the wing frame: e_Z (stroke), e_x' (deviation), e_y (rotation).
        ezx, ezy, ezz = -sp * ct, st, cp * ct
        exx, exz = cp, sp
        # Aerodynamic moment, SI.
        _, _, amx, amy, amz = aero(wx * f, wy * f, wz * f)
        # Gravity: r_g x F_g, F_g = -m_w g e_Z.
        fgx, fgy, fgz = -wing_weight * ezx, -wing_weight * ezy, -wing_weight * ezz
        gmx = gy * fgz - gz * fgy
        gmy = gz * fgx
        gmz = -gy * fgx
        # Total torque, internal units: (aero + gravity) scaled, springs, input (2pi M cos 2pi t e_Z).
        drive = TAU * m_max * math.cos(TAU * t)
        mx = (amx + gmx) * torque_scale - k_phi * phi * ezx - k_theta * theta * exx + drive * ezx
        my = (amy + gmy) * torque_scale - k_phi * phi * ezy - k_psi * psi + drive * ezy
        mz = (amz + gmz) * torque_scale - k_phi * phi * ezz - k_theta * theta * exz + drive * ezz
        # Euler: J w' = M - w x J w, J = [[1,0,0],[0,jyy,jyz],[0,jyz,jzz]].
        jwx, jwy, jwz = wx, jyy * wy + jyz * wz, jyz * wy + jzz * wz
        bx = mx - (wy * jwz - wz * jwy)
        by = my - (wz * jwx - wx * jwz)
        bz = mz - (wx * jwy - wy * jwx)
        # Euler-angle rates from w (inverse of eqs. 2.7-2.9).
        dphi = (wz * cp - wx * sp) / ct
        return [dphi, wx * cp + wz * sp, wy - dphi * st,
                bx, inv_yy * by + inv_yz * bz, inv_yz * by + inv_zz * bz]

    def outputs(t, y):
        """Lift F_Z = F_aero . e_Z (N, one wing) and input power M_max cos(2 pi t) phi_dot (W)."""
        phi, theta, psi, wx, wy, wz = y
        st, ct = math.sin(theta), math.cos(theta)
        sp, cp = math.sin(psi), math.cos(psi)
        fx, fz, _, _, _ = aero(wx * f, wy * f, wz * f)
        lift = fx * (-sp * ct) + fz * (cp * ct)  # F_y = 0
        phi_dot = (wz * cp - wx * sp) / ct * f
        return lift, m_max_si * math.cos(TAU * t) * phi_dot

    info = {
        "chord": chord, "chord_beta_p": p, "chord_beta_q": q,
        "chord_r1_hat": chord_moment(p, q, 1, 1),
        "chord_r2_hat": math.sqrt(chord_moment(p, q, 1, 2)),
        "wing_mass_kg": WING_MASS, "half_weight_n": half_weight,
        "torque_amplitude_n_m": m_max_si,
    }
    return rhs, outputs, info


# ---------------------------------------------------------------------------------------------
# Protocol (thesis §3.1) and summary
# ---------------------------------------------------------------------------------------------

def simulate(coeffs, chord):
    t_start = time.perf_counter()
    c_start = time.process_time()
    rhs, outputs, info = make_model(*coeffs, chord=chord)
    y0 = np.zeros(6)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, float(BEATS)), y0, method="RK45", rtol=RTOL, atol=ATOL,
                    dense_output=True, max_step=MAX_STEP)
    t_integrate = time.perf_counter() - t0
    # Evaluation window [30, 40): t_hat = k / 512, 40 excluded.
    k0, k1 = (BEATS - EVAL_BEATS) * SAMPLES_PER_BEAT, BEATS * SAMPLES_PER_BEAT
    t_s = np.arange(k0, k1) / SAMPLES_PER_BEAT
    ys = sol.sol(t_s)
    lift_sum, power_sum = 0.0, 0.0
    for j, t in enumerate(t_s):
        lift, power = outputs(float(t), ys[:, j].tolist())
        lift_sum += lift
        power_sum += power
    n = len(t_s)
    mean_lift, mean_power = lift_sum / n, power_sum / n
    phi = ys[0]
    t_total = time.perf_counter() - t_start
    c_total = time.process_time() - c_start
    result = {
        "case": None,
        "coefficients": dict(zip(("k_phi", "k_theta", "k_psi", "m_max"), coeffs)),
        "status": sol.status, "message": sol.message,
        "lift_to_weight": mean_lift / info["half_weight_n"],
        "power_loading_s_per_m": mean_lift / mean_power,
        "stroke_amplitude_deg": math.degrees(0.5 * (phi.max() - phi.min())),
        "mean_lift_n": mean_lift, "mean_input_power_w": mean_power,
        "nfev": int(sol.nfev), "njev": int(sol.njev), "steps": len(sol.t) - 1,
        "wall_integrate_s": t_integrate, "wall_total_s": t_total, "cpu_total_s": c_total,
        "us_per_rhs_in_solver": 1e6 * t_integrate / sol.nfev,
        "model": info,
    }
    return result, rhs, sol


def time_rhs(rhs, y, t=35.3, calls=20000):
    """Microseconds per rhs call, best of three batches of `calls`."""
    y = np.asarray(y, dtype=float)
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(calls):
            rhs(t, y)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / calls


def default_exe():
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return os.path.join(repo, "target", "release", "flapwing")


def simulate_timed(coeffs, chord, runs):
    """SciPy's run `runs` times: the last result, with the median wall and CPU seconds."""
    walls, cpus = [], []
    for _ in range(max(runs, 1)):
        res, rhs, sol = simulate(coeffs, chord)
        walls.append(res["wall_total_s"])
        cpus.append(res["cpu_total_s"])
    res["wall_total_s"], res["cpu_total_s"] = median(walls), median(cpus)
    res["scipy_runs"] = len(walls)
    return res, rhs, sol


def rust_command(coeffs, chord, exe=None):
    exe = exe or default_exe()
    return [exe, "simulate", "--json", "--k-phi", repr(coeffs[0]), "--k-theta", repr(coeffs[1]),
            "--k-psi", repr(coeffs[2]), "--m-max", repr(coeffs[3]), "--chord-model", chord]


def rust_summary(coeffs, chord, exe=None):
    out = subprocess.run(rust_command(coeffs, chord, exe), check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out)


def time_rust(coeffs, chord, runs, exes):
    """Median (wall, CPU) seconds of the whole `flapwing simulate --json` process over `runs`
    runs of each of `exes`, run in turn."""
    cmds = [rust_command(coeffs, chord, exe) for exe in exes]
    times = [([], []) for _ in cmds]
    for _ in range(runs):
        for cmd, (walls, cpus) in zip(cmds, times):
            cpu, wall, _ = run_once(cmd)
            walls.append(wall)
            cpus.append(cpu)
    return [(median(w), median(c)) for w, c in times]


def exes_of(args):
    return [args.exe or default_exe()] + ([args.vs_exe] if args.vs_exe else [])


def ratio_line(res, timed, exes):
    """SciPy's run over each binary's whole process, wall and CPU."""
    parts = []
    for exe, (wall, cpu) in zip(exes, timed):
        parts.append(f"{os.path.basename(os.path.dirname(exe)) or '.'}/{os.path.basename(exe)} "
                     f"{1e3 * wall:.1f} ms wall, {1e3 * cpu:.1f} ms CPU: ratio "
                     f"{res['wall_total_s'] / wall:.0f} wall, {res['cpu_total_s'] / cpu:.0f} CPU")
    return "; ".join(parts)


def random_cases(n, seed):
    """n cases drawn uniformly from Table 4.1's category-B box (M_max = 21)."""
    rng = np.random.default_rng(seed)
    return [(float(rng.uniform(20, 200)), float(rng.uniform(30, 7000)),
             float(rng.uniform(2, 50)), 21.0) for _ in range(n)]


def compare_random(n, seed, chord, runs, scipy_runs, exes):
    """SciPy against the whole Rust process, case by case, on a random sample of the box."""
    ratios = [([], []) for _ in exes]
    for i, coeffs in enumerate(random_cases(n, seed)):
        res, _, _ = simulate_timed(coeffs, chord, scipy_runs)
        rs = rust_summary(coeffs, chord, exes[0])
        timed = time_rust(coeffs, chord, runs, exes)
        for (walls, cpus), (wall, cpu) in zip(ratios, timed):
            walls.append(res["wall_total_s"] / wall)
            cpus.append(res["cpu_total_s"] / cpu)
        d = abs(rs["lift_to_weight"] / res["lift_to_weight"] - 1.0)
        print(f"random {i:2d} k = {coeffs[0]:6.2f} {coeffs[1]:7.1f} {coeffs[2]:5.2f}: "
              f"SciPy {res['wall_total_s']:.3f} s wall, {res['cpu_total_s']:.3f} s CPU; "
              f"{ratio_line(res, timed, exes)}; L rel. diff {d:.1e} ({rs['pattern']})",
              flush=True)
    for exe, (walls, cpus) in zip(exes, ratios):
        walls.sort()
        cpus.sort()
        print(f"{exe}: median ratio over {n} random cases {median(walls):.0f} wall "
              f"(min {walls[0]:.0f}, max {walls[-1]:.0f}), {median(cpus):.0f} CPU "
              f"(min {cpus[0]:.0f}, max {cpus[-1]:.0f})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=sorted(CASES), default="r3")
    ap.add_argument("--k-phi", type=float)
    ap.add_argument("--k-theta", type=float)
    ap.add_argument("--k-psi", type=float)
    ap.add_argument("--m-max", type=float)
    ap.add_argument("--chord", choices=["inertia-implied", "printed-r1"], default="inertia-implied")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--compare-rust", action="store_true",
                    help="also run target/release/flapwing, print the relative differences and "
                         "the ratio of the times (SciPy's run against the whole Rust process)")
    ap.add_argument("--rust-runs", type=int, default=11,
                    help="timed runs of the Rust process (the median is used; default 11)")
    ap.add_argument("--random", type=int, metavar="N",
                    help="instead of one case: N cases drawn from Table 4.1's category-B box "
                         "(M_max 21), each against the Rust process")
    ap.add_argument("--seed", type=int, default=1, help="seed of --random (default 1)")
    ap.add_argument("--scipy-runs", type=int, default=1,
                    help="runs of SciPy per case (the median is used; default 1)")
    ap.add_argument("--exe", help="the flapwing binary (default target/release/flapwing)")
    ap.add_argument("--vs-exe", help="a second flapwing binary timed in turn with the first")
    args = ap.parse_args(argv)
    if args.random:
        compare_random(args.random, args.seed, args.chord, args.rust_runs, args.scipy_runs,
                       exes_of(args))
        return 0

    coeffs = list(CASES[args.case])
    for i, key in enumerate(("k_phi", "k_theta", "k_psi", "m_max")):
        v = getattr(args, key)
        if v is not None:
            coeffs[i] = v
    coeffs = tuple(coeffs)

    result, rhs, sol = simulate_timed(coeffs, args.chord, args.scipy_runs)
    result["case"] = args.case
    result["us_per_rhs_microbench"] = time_rhs(rhs, sol.sol(35.3))
    result["versions"] = {"python": sys.version.split()[0], "numpy": np.__version__,
                          "scipy": __import__("scipy").__version__}
    if args.compare_rust:
        exes = exes_of(args)
        rs = rust_summary(coeffs, args.chord, exes[0])
        result["rust"] = {k: rs[k] for k in
                          ("lift_to_weight", "power_loading_s_per_m", "stroke_amplitude_deg")}
        result["rust"]["chord_beta_p"] = rs["model"]["chord_beta_p"]
        result["rust"]["chord_beta_q"] = rs["model"]["chord_beta_q"]
        result["rel_diff"] = {k: result[k] / rs[k] - 1.0 for k in
                              ("lift_to_weight", "power_loading_s_per_m", "stroke_amplitude_deg")}
        timed = time_rust(coeffs, args.chord, args.rust_runs, exes)
        result["rust"]["wall_process_s"], result["rust"]["cpu_process_s"] = timed[0]
        result["speed_ratio"] = result["wall_total_s"] / result["rust"]["wall_process_s"]
        result["speed_ratio_cpu"] = result["cpu_total_s"] / result["rust"]["cpu_process_s"]
        result["processes"] = [{"exe": e, "wall_s": w, "cpu_s": c} for e, (w, c) in
                               zip(exes, timed)]
        result["ratio_line"] = ratio_line(result, timed, exes)

    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
        return 0
    m = result["model"]
    print(f"case {args.case}  k_phi={coeffs[0]} k_theta={coeffs[1]} k_psi={coeffs[2]} "
          f"m_max={coeffs[3]}  chord={args.chord}")
    print(f"chord Beta p = {m['chord_beta_p']:.12g}, q = {m['chord_beta_q']:.12g} "
          f"(r1_hat = {m['chord_r1_hat']:.6f})")
    print(f"solve_ivp RK45: status {result['status']} ({result['message']})")
    print(f"wall time: integration {result['wall_integrate_s']:.3f} s, "
          f"total {result['wall_total_s']:.3f} s (CPU {result['cpu_total_s']:.3f} s; "
          f"median of {result['scipy_runs']})")
    print(f"nfev {result['nfev']}, njev {result['njev']} (explicit method), "
          f"steps {result['steps']}")
    print(f"time per rhs evaluation: {result['us_per_rhs_in_solver']:.2f} us in the solver "
          f"(integration time / nfev), {result['us_per_rhs_microbench']:.2f} us alone "
          f"(20000 calls)")
    print(f"lift-to-weight L = {result['lift_to_weight']:.10g}")
    print(f"power loading PL = {result['power_loading_s_per_m']:.10g} s/m")
    print(f"stroke amplitude = {result['stroke_amplitude_deg']:.10g} deg")
    if args.compare_rust:
        rs, rd = result["rust"], result["rel_diff"]
        print(f"rust: L = {rs['lift_to_weight']:.10g}, PL = {rs['power_loading_s_per_m']:.10g}, "
              f"amplitude = {rs['stroke_amplitude_deg']:.10g} deg, "
              f"p = {rs['chord_beta_p']:.12g}, q = {rs['chord_beta_q']:.12g}")
        print(f"relative differences: L {rd['lift_to_weight']:+.2e}, "
              f"PL {rd['power_loading_s_per_m']:+.2e}, "
              f"amplitude {rd['stroke_amplitude_deg']:+.2e}")
        print(f"flapwing simulate --json, whole process: {1e3 * rs['wall_process_s']:.1f} ms "
              f"(median of {args.rust_runs}); SciPy's run / that = {result['speed_ratio']:.0f}")
        print(f"whole processes (median of {args.rust_runs} each, in turn): "
              f"{result['ratio_line']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
