//! The integrators on problems with closed-form solutions, and their convergence orders.

use flapwing::solver::{
    Branch, Dopri5, Dopri5Options, OdeSystem, Rk4, SolverError, SwitchedSystem,
};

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

/// Coulomb friction on a unit oscillator, x'' = −x − c sign(x'): each half-period π is a
/// harmonic swing about ∓c, so from (x, v) = (10, 0) the swing k ends at t = kπ at rest at
/// x = (−1)^k (10 − 2k c). The switch is v = 0.
struct Coulomb {
    c: f64,
    /// The blended switch's regularisation width (0: exact sign).
    delta: f64,
}

impl SwitchedSystem<2> for Coulomb {
    const SWITCH: usize = 1;
    type Anchor = ();
    fn anchor(&self, _: f64, _: &[f64; 2]) {}
    fn rhs_on(&self, branch: Branch, _: &(), _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        let s = match branch {
            Branch::Above => 1.0,
            Branch::Below => -1.0,
            Branch::Blended if self.delta > 0.0 => (y[1] / self.delta).tanh(),
            Branch::Blended => y[1].signum(),
        };
        dy[0] = y[1];
        dy[1] = -y[0] - self.c * s;
    }
    fn band(&self, _: &[f64; 2]) -> f64 {
        20.0 * self.delta
    }
}

fn coulomb_exact(c: f64, t: f64) -> [f64; 2] {
    let k = (t / std::f64::consts::PI).floor();
    let tau = t - k * std::f64::consts::PI;
    let sign = if k as i64 % 2 == 0 { 1.0 } else { -1.0 };
    // Swing k starts at rest at x0 = sign (10 − 2kc) and oscillates about the centre −sign·(−c).
    let x0 = sign * (10.0 - 2.0 * k * c);
    let centre = sign * c;
    [
        centre + (x0 - centre) * tau.cos(),
        -(x0 - centre) * tau.sin(),
    ]
}

#[test]
fn a_located_switch_is_exact_and_cheaper_than_stepping_blind_over_it() {
    let c = 1.0;
    let t_end = 3.5 * std::f64::consts::PI;
    let exact = coulomb_exact(c, t_end);
    let opts = Dopri5Options {
        rtol: 1e-9,
        atol: 1e-12,
        ..Default::default()
    };
    let sys = Coulomb { c, delta: 0.0 };
    let mut s = Dopri5::new_switched(&sys, 0.0, [10.0, 0.0], opts);
    while s.t() < t_end {
        s.step_switched(&sys, t_end).unwrap();
    }
    let located = (s.y()[0] - exact[0]).hypot(s.y()[1] - exact[1]);
    // Three switches, at π, 2π and 3π; none slides.
    assert_eq!(s.stats().switches, 3, "{:?}", s.stats());
    assert_eq!(s.stats().slides, 0);
    assert!(located < 1e-7, "located: {located:e}");
    // The same system stepped blind over its jumps.
    let blind = |t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
        sys.rhs_on(Branch::Blended, &(), t, y, dy);
    };
    let (b, r) = integrate(&blind, [10.0, 0.0], t_end, opts);
    r.unwrap();
    let blind_err = (b.y()[0] - exact[0]).hypot(b.y()[1] - exact[1]);
    assert!(
        b.stats().evaluations > s.stats().evaluations,
        "blind {:?} located {:?}",
        b.stats(),
        s.stats()
    );
    eprintln!(
        "located: error {located:.1e}, {:?}; blind: error {blind_err:.1e}, {:?}",
        s.stats(),
        b.stats()
    );
}

#[test]
fn a_switch_that_both_sides_push_onto_slides_on_the_blended_switch() {
    // y' = −sign(y): both sides point at y = 0, where the motion stops (slides).
    struct Sliding;
    impl SwitchedSystem<1> for Sliding {
        const SWITCH: usize = 0;
        type Anchor = ();
        fn anchor(&self, _: f64, _: &[f64; 1]) {}
        fn rhs_on(&self, branch: Branch, _: &(), _: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
            dy[0] = match branch {
                Branch::Above => -1.0,
                Branch::Below => 1.0,
                Branch::Blended => -(y[0] / 1e-3).tanh(),
            };
        }
        fn band(&self, _: &[f64; 1]) -> f64 {
            20e-3
        }
    }
    let mut s = Dopri5::new_switched(&Sliding, 0.0, [0.5], Dopri5Options::default());
    assert_eq!(s.branch(), Branch::Above);
    while s.t() < 2.0 {
        s.step_switched(&Sliding, 2.0).unwrap();
    }
    assert_eq!(s.stats().switches, 1);
    assert_eq!(s.stats().slides, 1);
    assert_eq!(s.branch(), Branch::Blended);
    assert!(s.y()[0].abs() < 1e-6, "{}", s.y()[0]);
    assert!(
        s.stats().accepted + s.stats().rejected < 2000,
        "{:?}",
        s.stats()
    );
}

fn run_switched<const N: usize, S: SwitchedSystem<N>>(
    sys: &S,
    y0: [f64; N],
    t_end: f64,
    opts: Dopri5Options,
) -> Dopri5<N> {
    let mut s = Dopri5::new_switched(sys, 0.0, y0, opts);
    while s.t() < t_end {
        s.step_switched(sys, t_end).unwrap();
    }
    s
}

/// g' = −1, y' = J tanh(g / δ): one turn of a steep switch, at t = g(0).
struct Ramp {
    jump: f64,
    delta: f64,
    resolve: bool,
}

impl SwitchedSystem<2> for Ramp {
    const SWITCH: usize = 1;
    type Anchor = ();
    fn anchor(&self, _: f64, _: &[f64; 2]) {}
    fn rhs_on(&self, _: Branch, _: &(), _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = self.jump * (y[1] / self.delta).tanh();
        dy[1] = -1.0;
    }
    fn band(&self, _: &[f64; 2]) -> f64 {
        f64::INFINITY
    }
    fn transition_width(&self, _: &[f64; 2]) -> f64 {
        if self.resolve { self.delta } else { 0.0 }
    }
}

#[test]
fn steps_resolve_a_steep_switch_instead_of_striding_over_it() {
    // One turn of a narrow switch (δ = 1e-6), met at 400 phases of the step sequence. Stepping
    // blind, the rejections shrink a step that straddles the turn until its error estimate
    // passes, and where the turn falls between the stages at 3/10 and 4/5 of the step the
    // estimate (from the same stages) is about a hundredth of the error: the accepted step is
    // off by hundreds of tolerances. Told the width, the integrator stops short of the turn
    // and crosses it in strides of a few widths: the error stays at the tolerance's order, for
    // half the evaluations.
    let ln_cosh = |x: f64| x.abs() + (-2.0 * x.abs()).exp().ln_1p() - std::f64::consts::LN_2;
    let (jump, delta) = (1.0, 1e-6);
    for rtol in [1e-5, 1e-6, 1e-7] {
        let scan = |resolve: bool| {
            let (mut worst, mut evals) = (0.0f64, 0);
            for i in 0..400 {
                let g0 = 1.0 + f64::from(i) / 400.0;
                let t_end = g0 + 1.0;
                let exact = jump * delta * (ln_cosh(g0 / delta) - ln_cosh((g0 - t_end) / delta));
                let opts = Dopri5Options {
                    rtol,
                    atol: rtol * 1e-3,
                    ..Default::default()
                };
                let s = run_switched(
                    &Ramp {
                        jump,
                        delta,
                        resolve,
                    },
                    [0.0, g0],
                    t_end,
                    opts,
                );
                worst = worst.max((s.y()[0] - exact).abs() / rtol);
                evals += s.stats().evaluations;
            }
            (worst, evals)
        };
        let (resolved, blind) = (scan(true), scan(false));
        eprintln!("rtol {rtol:e}: worst error / rtol resolved {resolved:?}, blind {blind:?}");
        assert!(resolved.0 < 50.0, "{resolved:?}");
        assert!(blind.0 > 10.0 * resolved.0, "{blind:?}");
        assert!(resolved.1 < blind.1, "{resolved:?} {blind:?}");
    }
}
