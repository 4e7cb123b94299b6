//! Physics checks that would catch a wrong sign anywhere: the power balance over a steady
//! wingbeat, convergence under tighter tolerances, closed-form limits without air (eq. 3.3),
//! restoring springs, the direction of lift, stroke symmetry, and SI at the boundary.

use flapwing::analysis::{self, Averaging, Pattern, RunOptions};
use flapwing::model::{
    Coefficients, LiftDirection, STATE_LEN, State, TABLE_2_1_INERTIA, WingModel, WingParameters,
};
use flapwing::solver::{Dopri5, Dopri5Options, OdeSystem};
use std::f64::consts::{PI, TAU};

fn case(k_phi: f64, k_theta: f64, k_psi: f64, m_max: f64) -> WingParameters {
    WingParameters {
        coefficients: Coefficients {
            k_phi,
            k_theta,
            k_psi,
            m_max,
        },
        ..Default::default()
    }
}

fn r3() -> WingParameters {
    case(33.92, 1410.0, 8.0, 21.0)
}

fn b3() -> WingParameters {
    case(120.24, 1388.6, 11.31, 21.0)
}

fn run(p: WingParameters, opts: RunOptions) -> analysis::RunSummary {
    analysis::simulate(&WingModel::new(p).unwrap(), &opts).0
}

/// Integrates the model from `y0` and returns the states at `times`.
fn trajectory(model: &WingModel, y0: State, times: &[f64], rtol: f64) -> Vec<State> {
    let opts = Dopri5Options {
        rtol,
        atol: rtol * 1e-3,
        h_max: 0.01,
        ..Default::default()
    };
    let mut s = Dopri5::new(model, 0.0, y0, opts);
    let mut out = Vec::new();
    for &t in times {
        while s.t() < t {
            s.step(model, t).unwrap();
        }
        out.push(*s.y());
    }
    out
}

/// Mean input + aerodynamic + spring + gravity power over the last 10 beats of a steady run sums
/// to zero (to the kinetic-energy change over the window, itself ~0), to integration accuracy.
#[test]
fn power_balance_over_steady_wingbeats() {
    for p in [r3(), b3()] {
        let s = run(p, RunOptions::default());
        let pb = s.power;
        let sum = pb.input_w + pb.aero_w + pb.spring_w + pb.gravity_w;
        assert!(
            pb.input_w > 0.0 && pb.aero_w < 0.0,
            "the actuator feeds, the air takes"
        );
        assert!(
            sum.abs() < 1e-5 * pb.input_w,
            "Σ = {sum:e} W against input {:e} W",
            pb.input_w
        );
        assert!(pb.relative_residual < 1e-5, "{}", pb.relative_residual);
        // Gravity's cycle-averaged power is negligible and the springs' nearly so.
        assert!(pb.gravity_w.abs() < 1e-6 * pb.input_w);
    }
}

#[test]
fn results_stop_changing_when_rtol_goes_from_1e6_to_1e9() {
    for p in [r3(), b3()] {
        let coarse = run(p, RunOptions::default());
        let fine = run(
            p,
            RunOptions {
                rtol: 1e-9,
                atol: 1e-12,
                ..Default::default()
            },
        );
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(coarse.lift_to_weight, fine.lift_to_weight) < 1e-5);
        assert!(rel(coarse.power_loading_s_per_m, fine.power_loading_s_per_m) < 1e-5);
        assert!((coarse.stroke_amplitude_deg - fine.stroke_amplitude_deg).abs() < 1e-4);
        assert!((coarse.theta_max_deg - fine.theta_max_deg).abs() < 1e-4);
        assert!(fine.solver.steps > coarse.solver.steps);
    }
}

/// The default protocol takes the transient at ten times the tolerance and the ten wingbeats
/// before the window at the tolerance itself: a regular case has forgotten the looser steps by
/// the window, so its answers are those of one tolerance throughout, for less work.
#[test]
fn a_looser_transient_is_forgotten_before_the_window() {
    // Every wingbeat integrated: the schedule's own saving, without the settled repeats'.
    let every = RunOptions {
        all_beats: true,
        ..Default::default()
    };
    for p in [r3(), b3()] {
        let scheduled = run(p, every);
        let uniform = run(
            p,
            RunOptions {
                transient_factor: 1.0,
                ..every
            },
        );
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let (l, pl) = (
            rel(scheduled.lift_to_weight, uniform.lift_to_weight),
            rel(
                scheduled.power_loading_s_per_m,
                uniform.power_loading_s_per_m,
            ),
        );
        assert!(l < 1e-9 && pl < 1e-9, "L {l:e}, PL {pl:e}");
        assert_eq!(scheduled.pattern, uniform.pattern);
        assert!(
            (scheduled.solver.evaluations as f64) < 0.95 * uniform.solver.evaluations as f64,
            "{} evaluations against {}",
            scheduled.solver.evaluations,
            uniform.solver.evaluations
        );
    }
}

/// The drive has period 1 in t̂, so once the state at a period boundary of the window repeats
/// the one before, the wingbeats after it repeat too: taken as copies (the default) they give
/// the answers and the window's samples of integrating them all, for less work. A motion that
/// never settles (R1, erratic) is integrated throughout, to the same bits.
#[test]
fn wingbeats_that_only_repeat_are_the_full_runs() {
    let all = RunOptions {
        all_beats: true,
        ..Default::default()
    };
    // Settled before the window (the default schedule), and inside it (the tight tolerance
    // only from the window on).
    let inside = RunOptions {
        settle_beats: 0,
        ..Default::default()
    };
    for (p, opts) in [
        (r3(), RunOptions::default()),
        (b3(), RunOptions::default()),
        (r3(), inside),
    ] {
        let model = WingModel::new(p).unwrap();
        let (short, short_traj) = analysis::simulate(&model, &opts);
        let (full, full_traj) = analysis::simulate(
            &model,
            &RunOptions {
                all_beats: true,
                ..opts
            },
        );
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let (l, pl) = (
            rel(short.lift_to_weight, full.lift_to_weight),
            rel(short.power_loading_s_per_m, full.power_loading_s_per_m),
        );
        assert!(l < 1e-10 && pl < 1e-10, "L {l:e}, PL {pl:e}");
        assert!((short.stroke_amplitude_deg - full.stroke_amplitude_deg).abs() < 1e-8);
        assert!((short.beta_psi_deg - full.beta_psi_deg).abs() < 1e-8);
        assert_eq!(
            (short.pattern, short.period_beats),
            (full.pattern, full.period_beats)
        );
        // The window's samples, sample by sample, and the stroke minima. The full run's last
        // sample ends a step shortened to meet t̂ = 40, off the steps' periodic pattern: its
        // error is the tolerance's, not the beat-to-beat noise's.
        assert_eq!(short_traj.samples.len(), full_traj.samples.len());
        for ((ts, ys), (tf, yf)) in short_traj.samples.iter().zip(&full_traj.samples) {
            assert_eq!(ts, tf);
            let bound = if *ts < 40.0 { 1e-8 } else { 1e-5 };
            for (a, b) in ys.iter().zip(yf) {
                assert!(
                    (a - b).abs() < bound * (1.0 + b.abs()),
                    "t̂ {ts}: {a} vs {b}"
                );
            }
        }
        assert_eq!(
            short_traj.stroke_minima.len(),
            full_traj.stroke_minima.len()
        );
        for (a, b) in short_traj
            .stroke_minima
            .iter()
            .zip(&full_traj.stroke_minima)
        {
            assert!((a - b).abs() < 1e-7, "minimum at {a} vs {b}");
        }
        assert_eq!(
            short_traj.period_states.len(),
            full_traj.period_states.len()
        );
        // Before the window more than its ten wingbeats repeat; inside it, fewer.
        let repeated = short.solver.repeated_beats;
        if opts.settle_beats == 0 {
            assert!((3..10).contains(&repeated), "{:?}", short.solver);
        } else {
            assert!(repeated > 10, "{:?}", short.solver);
        }
        assert_eq!(full.solver.repeated_beats, 0);
        assert!(
            (short.solver.evaluations as f64) < 0.9 * full.solver.evaluations as f64,
            "{} evaluations against {}",
            short.solver.evaluations,
            full.solver.evaluations
        );
    }
    let r1 = case(33.92, 70.0, 2.0, 21.0);
    let short = run(r1, RunOptions::default());
    let full = run(r1, all);
    assert_eq!(short.pattern, Pattern::Erratic);
    assert_eq!(short.solver.repeated_beats, 0);
    assert_eq!(short.solver, full.solver);
    assert_eq!(
        short.lift_to_weight.to_bits(),
        full.lift_to_weight.to_bits()
    );
}

/// No air, no gravity, I_yz = 0: the deviation and rotation stay at rest and the stroke obeys
/// I_zz φ̈ + k_φ φ = M_max cos 2πft, whose solution from rest is closed-form.
fn linear_stroke_model(k_phi: f64) -> WingModel {
    let mut p = case(k_phi, 500.0, 10.0, 21.0);
    p.options.aerodynamics = false;
    p.options.gravity = false;
    p.table_inertia.iyz = 0.0;
    WingModel::new(p).unwrap()
}

#[test]
fn stroke_only_linear_limit_matches_closed_form() {
    let k_phi = 50.0;
    let model = linear_stroke_model(k_phi);
    let j = TABLE_2_1_INERTIA.izz / TABLE_2_1_INERTIA.ixx;
    let wn = (k_phi / j).sqrt();
    let force = TAU * 21.0; // 2π M̂, internal units
    let amp = force / (k_phi - j * TAU * TAU);
    let times: Vec<f64> = (1..=200).map(|k| k as f64 * 0.05).collect();
    let ys = trajectory(&model, [0.0; STATE_LEN], &times, 1e-10);
    for (t, y) in times.iter().zip(&ys) {
        let exact = amp * ((TAU * t).cos() - (wn * t).cos());
        assert!((y[0] - exact).abs() < 1e-7 * amp.abs(), "t̂ = {t}");
        assert!(
            y[1].abs() < 1e-12 && y[2].abs() < 1e-12,
            "θ, ψ stay at rest"
        );
    }
}

/// At k̂φ = 4π² I_zz / I_xx (eq. 3.4) the drive is resonant: φ = (F / 2jω) t̂ sin ωt̂, growing
/// without bound since nothing damps it.
#[test]
fn resonance_without_air_grows_linearly() {
    let j = TABLE_2_1_INERTIA.izz / TABLE_2_1_INERTIA.ixx;
    let model = linear_stroke_model(TAU * TAU * j);
    let force = TAU * 21.0;
    let times: Vec<f64> = (1..=40).map(|k| k as f64 * 0.25 + 0.125).collect();
    let ys = trajectory(&model, [0.0; STATE_LEN], &times, 1e-10);
    for (t, y) in times.iter().zip(&ys) {
        let exact = force / (2.0 * j * TAU) * t * (TAU * t).sin();
        assert!(
            (y[0] - exact).abs() < 1e-6 * exact.abs().max(1.0),
            "t̂ = {t}"
        );
    }
}

/// With the springs only (no drive, no air), a displaced wing oscillates about rest with its
/// angles bounded: the springs restore (the printed +kq would push it away).
#[test]
fn springs_restore_without_air() {
    let mut p = case(33.92, 300.0, 8.0, 0.0);
    p.options.aerodynamics = false;
    p.options.gravity = false;
    let model = WingModel::new(p).unwrap();
    let y0 = [0.2, 0.0, 0.3, 0.0, 0.0, 0.0];
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * 0.1).collect();
    let ys = trajectory(&model, y0, &times, 1e-10);
    for y in &ys {
        assert!(y[0].abs() < 0.25 && y[2].abs() < 0.5, "bounded: {y:?}");
    }
    // Both angles change sign: they oscillate about zero.
    assert!(ys.iter().any(|y| y[0] < -0.1) && ys.iter().any(|y| y[2] < -0.1));
    // With the printed anti-springs (k < 0 in effect) the same start runs away.
    let mut anti = case(0.0, 0.0, 0.0, 0.0);
    anti.options.aerodynamics = false;
    anti.options.gravity = false;
    let free = WingModel::new(anti).unwrap();
    let drift = trajectory(&free, [0.2, 0.0, 0.3, 0.0, 0.0, 0.0], &[10.0], 1e-10);
    assert!(
        (drift[0][2] - 0.3).abs() < 1e-9,
        "no spring: ψ stays where it was put"
    );
}

#[test]
fn lift_is_upward_and_the_wing_rides_above_the_stroke_plane() {
    let s = run(r3(), RunOptions::default());
    assert!(s.lift_to_weight > 1.0);
    assert!(
        s.fourier.theta.a0_deg > 0.0,
        "mean deviation θ0 > 0, as the thesis's 2.4°"
    );
    let mut printed = r3();
    printed.options.lift_direction = LiftDirection::AsPrinted;
    let p = run(printed, RunOptions::default());
    assert!(
        p.lift_to_weight < 0.0,
        "eq. 2.40 as printed gives negative lift"
    );
}

/// The downstroke and upstroke mirror each other: φ and ψ are odd-symmetric over half a period.
#[test]
fn strokes_are_symmetric() {
    for p in [r3(), b3()] {
        let s = run(p, RunOptions::default());
        assert!((s.phi_max_deg + s.phi_min_deg).abs() < 1e-3);
        assert!((s.psi_max_deg + s.psi_min_deg).abs() < 1e-3);
        assert!(s.fourier.phi.a0_deg.abs() < 1e-3 && s.fourier.psi.a0_deg.abs() < 1e-3);
        assert!(
            s.fourier.phi.amplitude_deg[1] < 1e-3,
            "no even harmonic in φ"
        );
        assert_eq!(s.pattern, Pattern::FigureOfEight);
        let cycle = s.stroke_cycle_length.unwrap();
        assert!(
            (cycle - 1.0).abs() < 1e-6,
            "stroke cycle = drive period: {cycle}"
        );
    }
}

#[test]
fn averaging_option_changes_only_the_means() {
    // Means over the solver's points integrate every wingbeat (they depend on the steps).
    let t = run(
        r3(),
        RunOptions {
            all_beats: true,
            ..Default::default()
        },
    );
    let m = run(
        r3(),
        RunOptions {
            averaging: Averaging::SolverPoints,
            ..Default::default()
        },
    );
    assert_eq!(t.stroke_amplitude_deg, m.stroke_amplitude_deg);
    assert!((t.lift_to_weight - m.lift_to_weight).abs() > 1e-3);
}

/// SI on the interface: rates in rad/s are f times the internal ones; torque and stiffness
/// follow eqs. 2.81-2.84.
#[test]
fn outputs_are_si() {
    let p = r3();
    let model = WingModel::new(p).unwrap();
    let f = 240.0;
    let y: State = [0.1, 0.05, -0.3, 2.0, -1.0, 5.0];
    let o = model.outputs(0.0, &y);
    assert!((o.omega.z - 5.0 * f).abs() < 1e-9);
    let mut dy = [0.0; STATE_LEN];
    model.rhs(0.0, &y, &mut dy);
    assert!((o.rates.phi - dy[0] * f).abs() < 1e-9);
    assert!((o.rates.psi - dy[2] * f).abs() < 1e-9);
    let m_max = TAU * 21.0 * 6.77e-15 * f * f;
    assert!((o.input_torque - m_max).abs() < 1e-12 * m_max, "cos(0) = 1");
    assert!((p.torque_amplitude_si() - m_max).abs() < 1e-20);
    let k = p.stiffness_si();
    assert!((k[0] - 33.92 * 6.77e-15 * f * f).abs() < 1e-20);
    assert!((o.time - 0.0).abs() < 1e-15);
    let o2 = model.outputs(12.0, &y);
    assert!((o2.time - 12.0 / f).abs() < 1e-15);
    // Thesis power (2.92) and mechanical power of M e_z'' agree when θ = 0.
    let y0: State = [0.1, 0.0, -0.3, 2.0, -1.0, 5.0];
    let o0 = model.outputs(0.3, &y0);
    assert!((o0.input_power - o0.input_power_mech).abs() < 1e-9 * o0.input_power.abs());
    let _ = PI;
}

/// The real-time tracker's lean evaluation gives exactly the numbers of the full one.
#[test]
fn lean_lift_and_power_equal_the_full_outputs() {
    let model = WingModel::new(b3()).unwrap();
    for (t, y) in [
        (0.3, [0.1, 0.05, -0.3, 2.0, -1.0, 5.0]),
        (12.7, [-0.9, 0.02, 1.1, -4.0, 3.0, -0.5]),
    ] {
        let o = model.outputs(t, &y);
        let (lift, power) = model.lift_and_input_power(t, &y);
        assert_eq!(lift.to_bits(), o.lift.to_bits());
        assert_eq!(power.to_bits(), o.input_power.to_bits());
        // The analysis's figures too.
        let p = model.power_figures(t, &y);
        for (a, b) in [
            (p.lift, o.lift),
            (p.input_power, o.input_power),
            (p.input_power_mech, o.input_power_mech),
            (p.aero_power, o.aero_power),
            (p.spring_power, o.spring_power),
            (p.gravity_power, o.gravity_power),
            (p.kinetic_energy, o.kinetic_energy),
        ] {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}
