//! The integrators on problems with closed-form solutions, and their convergence orders.

use flapwing::solver::{Dopri5, Dopri5Options, OdeSystem, Rk4, SolverError};

/// y' = −y, y(0) = 1: y = e^−t.
fn decay(_t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
    dy[0] = -y[0];
}

/// Harmonic oscillator x'' = −ω² x with ω = 2π: x = cos 2πt, v = −2π sin 2πt.
fn oscillator(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
    let w2 = (2.0 * std::f64::consts::PI).powi(2);
    dy[0] = y[1];
    dy[1] = -w2 * y[0];
}

/// Forced, non-autonomous: y' = cos t, y(0) = 0: y = sin t.
fn forced(t: f64, _y: &[f64; 1], dy: &mut [f64; 1]) {
    dy[0] = t.cos();
}

/// Distance from the exact oscillator state after one period, (1, 0), with v scaled by 1/ω:
/// both the amplitude and the phase error count.
fn osc_error(y: &[f64; 2]) -> f64 {
    (y[0] - 1.0).hypot(y[1] / (2.0 * std::f64::consts::PI))
}

fn integrate<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y0: [f64; N],
    t_end: f64,
    opts: Dopri5Options,
) -> (Dopri5<N>, Result<(), SolverError>) {
    let mut s = Dopri5::new(sys, 0.0, y0, opts);
    while s.t() < t_end {
        if let Err(e) = s.step(sys, t_end) {
            return (s, Err(e));
        }
    }
    (s, Ok(()))
}

/// DP5 driven at a fixed step: accept every step (huge tolerance), h_init = h_max = h.
fn fixed(h: f64) -> Dopri5Options {
    Dopri5Options {
        rtol: 1e12,
        atol: 1e12,
        h_max: h,
        h_init: h,
        ..Default::default()
    }
}

#[test]
fn adaptive_meets_tolerance_on_exponential_decay() {
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let opts = Dopri5Options {
            rtol,
            atol: rtol * 1e-3,
            ..Default::default()
        };
        let (s, r) = integrate(&decay, [1.0], 5.0, opts);
        r.unwrap();
        assert_eq!(s.t(), 5.0);
        let err = (s.y()[0] - (-5.0f64).exp()).abs() / (-5.0f64).exp();
        // Global error stays within a small multiple of the local tolerance.
        assert!(err < 50.0 * rtol, "rtol {rtol}: relative error {err:e}");
    }
}

#[test]
fn tighter_tolerance_takes_more_steps_and_is_more_accurate() {
    let mut last = (0u64, f64::INFINITY);
    for rtol in [1e-4, 1e-6, 1e-8] {
        let opts = Dopri5Options {
            rtol,
            atol: 1e-12,
            ..Default::default()
        };
        let (s, r) = integrate(&oscillator, [1.0, 0.0], 10.0, opts);
        r.unwrap();
        let err = (s.y()[0] - 1.0)
            .abs()
            .max((s.y()[1] / (2.0 * std::f64::consts::PI)).abs());
        let steps = s.stats().accepted;
        assert!(steps > last.0, "steps must grow as rtol shrinks");
        assert!(err < last.1, "error must shrink as rtol shrinks");
        last = (steps, err);
    }
    assert!(last.1 < 1e-6, "oscillator error at rtol 1e-8: {:e}", last.1);
}

#[test]
fn evaluation_count_is_six_per_step_plus_start() {
    let opts = Dopri5Options {
        h_init: 0.01,
        ..Default::default()
    };
    let (s, r) = integrate(&decay, [1.0], 1.0, opts);
    r.unwrap();
    let st = s.stats();
    // FSAL: 1 evaluation at the start, then 6 per attempted step.
    assert_eq!(st.evaluations, 1 + 6 * (st.accepted + st.rejected));
}

#[test]
fn dopri5_is_fifth_order() {
    let err = |h: f64| {
        let (s, r) = integrate(&oscillator, [1.0, 0.0], 1.0, fixed(h));
        r.unwrap();
        osc_error(s.y())
    };
    let (e1, e2) = (err(1.0 / 40.0), err(1.0 / 80.0));
    let order = (e1 / e2).log2();
    assert!((order - 5.0).abs() < 0.3, "observed order {order}");
}

#[test]
fn rk4_is_fourth_order() {
    let err = |n: usize| {
        let h = 1.0 / n as f64;
        let mut rk = Rk4::new(h);
        let mut y = [1.0, 0.0];
        for i in 0..n {
            rk.step(&oscillator, i as f64 * h, &mut y);
        }
        assert_eq!(rk.evaluations(), 4 * n as u64);
        osc_error(&y)
    };
    let (e1, e2) = (err(100), err(200));
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.2, "observed order {order}");
}

#[test]
fn rk4_handles_time_dependent_right_hand_sides() {
    let n = 1000;
    let h = 10.0 / n as f64;
    let mut rk = Rk4::new(h);
    let mut y = [0.0];
    for i in 0..n {
        rk.step(&forced, i as f64 * h, &mut y);
    }
    assert!((y[0] - 10f64.sin()).abs() < 1e-9);
}

#[test]
fn dense_output_is_accurate_inside_steps() {
    let opts = Dopri5Options {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let mut s = Dopri5::new(&oscillator, 0.0, [1.0, 0.0], opts);
    let mut worst: f64 = 0.0;
    let mut buf = [0.0; 2];
    while s.t() < 3.0 {
        s.step(&oscillator, 3.0).unwrap();
        let (a, b) = (s.t_prev(), s.t());
        for k in 1..8 {
            let t = a + (b - a) * k as f64 / 8.0;
            s.interpolate(t, &mut buf);
            worst = worst.max((buf[0] - (2.0 * std::f64::consts::PI * t).cos()).abs());
        }
        // Continuous at the step ends.
        s.interpolate(b, &mut buf);
        assert!((buf[0] - s.y()[0]).abs() < 1e-14);
    }
    assert!(worst < 1e-8, "dense output error {worst:e}");
}

#[test]
fn dense_output_is_fourth_order() {
    // Interpolation error at the step midpoint over one fixed step scales as h^5 (local).
    let err = |h: f64| {
        let mut s = Dopri5::new(&oscillator, 0.0, [1.0, 0.0], fixed(h));
        s.step(&oscillator, 1.0).unwrap();
        let mut buf = [0.0; 2];
        s.interpolate(h / 2.0, &mut buf);
        (buf[0] - (std::f64::consts::PI * h).cos()).abs()
    };
    let order = (err(0.02) / err(0.01)).log2();
    assert!(order > 4.5, "local interpolation order {order}");
}

#[test]
fn step_budget_is_enforced() {
    let opts = Dopri5Options {
        max_steps: 5,
        h_max: 0.01,
        ..Default::default()
    };
    let (_, r) = integrate(&decay, [1.0], 10.0, opts);
    assert!(matches!(
        r,
        Err(SolverError::TooManySteps { max_steps: 5, .. })
    ));
}

#[test]
fn chattering_on_a_discontinuity_ends_within_the_budget() {
    // y' = −sign(y): a sliding surface at y = 0, the trap the wing's erratic cases fall into.
    let sys = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0].signum();
    let opts = Dopri5Options {
        max_steps: 20_000,
        ..Default::default()
    };
    let (s, r) = integrate(&sys, [0.5], 2.0, opts);
    match r {
        // Either it gives up cleanly...
        Err(SolverError::TooManySteps { .. } | SolverError::StepSizeTooSmall { .. }) => {}
        // ...or it slides along y = 0 after t = 0.5.
        Ok(()) => assert!(s.y()[0].abs() < 1e-3),
        Err(e) => panic!("unexpected {e}"),
    }
    assert!(s.stats().accepted + s.stats().rejected <= 20_000);
}
