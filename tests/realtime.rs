//! The fixed-step engine of the real-time node against the adaptive `simulate`: one engine,
//! two shells. Also commands at step boundaries, validation, divergence and reset.

use flapwing::analysis::{self, Pattern, RunOptions};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent, WingbeatSummary};

mod common;
use common::{a3, b3, box_corner, model, r3, r4};

/// Runs until `beats` wingbeats have completed; returns the summaries.
fn run(engine: &mut Engine, beats: usize) -> Vec<WingbeatSummary> {
    let mut out = Vec::new();
    let limit = engine.config().steps_per_beat as usize * (beats + 5) * 2;
    for _ in 0..limit {
        if let StepEvent::Wingbeat(s) = engine.step() {
            out.push(s);
            if out.len() == beats {
                break;
            }
        }
    }
    out
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn wingbeat_summaries_converge_to_simulate() {
    for c in [r3(), b3()] {
        let reference = analysis::simulate(&model(c), &RunOptions::default()).0;
        for (steps, tol) in [(100, 1e-3), (120, 1e-4), (400, 1e-4)] {
            let mut e = Engine::new(
                model(c),
                EngineConfig {
                    steps_per_beat: steps,
                    ..Default::default()
                },
            );
            let s = run(&mut e, 60);
            let last = s.last().unwrap();
            eprintln!(
                "{steps} steps/beat: L {:.6} vs {:.6} ({:.1e}), PL {:.6} vs {:.6} ({:.1e})",
                last.lift_to_weight,
                reference.lift_to_weight,
                rel(last.lift_to_weight, reference.lift_to_weight),
                last.power_loading,
                reference.power_loading_s_per_m,
                rel(last.power_loading, reference.power_loading_s_per_m)
            );
            assert!(rel(last.lift_to_weight, reference.lift_to_weight) < tol);
            assert!(rel(last.power_loading, reference.power_loading_s_per_m) < tol);
            assert!((last.stroke_max.to_degrees() - reference.phi_max_deg).abs() < 0.05);
            assert_eq!(last.pattern, Pattern::FigureOfEight);
            assert!(
                (last.t_end - last.t_start - 1.0).abs() < 1e-6,
                "wingbeat = drive period"
            );
            assert!((last.deviation.frequency - 2.0 * std::f64::consts::TAU).abs() < 1e-3);
        }
    }
}

#[test]
fn commands_apply_at_a_step_boundary_and_bad_ones_change_nothing() {
    let mut e = Engine::new(model(r3()), EngineConfig::default());
    for _ in 0..1000 {
        e.step();
    }
    let before = e.coefficients();
    let at = e.apply(b3()).unwrap();
    assert_eq!(at, 1000, "effective from the next step");
    assert_eq!(e.coefficients(), b3());
    for bad in [
        Coefficients {
            k_psi: f64::NAN,
            ..b3()
        },
        Coefficients {
            k_theta: -1.0,
            ..b3()
        },
        Coefficients {
            k_phi: 500.0,
            ..b3()
        },
        Coefficients {
            m_max: f64::INFINITY,
            ..b3()
        },
    ] {
        let state = *e.state();
        let err = e.apply(bad).unwrap_err();
        assert!(["k_phi", "k_theta", "k_psi", "m_max"].contains(&err.field()));
        assert_eq!(e.coefficients(), b3(), "nothing changed");
        assert_eq!(*e.state(), state);
    }
    let _ = before;
    // The motion follows the new coefficients: B3's summaries after the transient.
    let reference = analysis::simulate(&model(b3()), &RunOptions::default()).0;
    let s = run(&mut e, 30);
    assert!(rel(s.last().unwrap().lift_to_weight, reference.lift_to_weight) < 1e-3);
}

#[test]
fn divergence_resets_to_rest_and_the_engine_goes_on() {
    // No springs, a strong drive: the stroke runs past the limit quickly.
    let mut p = WingParameters {
        coefficients: Coefficients {
            k_phi: 0.0,
            k_theta: 0.0,
            k_psi: 0.0,
            m_max: 40.0,
        },
        ..WingParameters::default()
    };
    p.options.aerodynamics = false;
    let cfg = EngineConfig {
        bounds: flapwing::model::CoefficientBounds {
            k_phi: [0.0, 200.0],
            k_theta: [0.0, 5e4],
            k_psi: [0.0, 50.0],
            m_max: [0.0, 40.0],
        },
        ..Default::default()
    };
    let mut e = Engine::new(WingModel::new(p).unwrap(), cfg);
    let mut diverged = None;
    for _ in 0..20_000 {
        if let StepEvent::Diverged { step, angle, .. } = e.step() {
            diverged = Some((step, angle));
            break;
        }
    }
    let (step, _) = diverged.expect("diverges");
    assert_eq!(*e.state(), [0.0; 6], "back at rest");
    assert_eq!(e.divergences(), 1);
    e.step();
    assert_eq!(e.step_index(), step + 1, "and keeps stepping");
}

#[test]
fn samples_are_si_and_the_stroke_cycle_runs_from_zero_to_one() {
    let mut e = Engine::new(model(r3()), EngineConfig::default());
    let mut taus = Vec::new();
    for _ in 0..(200 * 12) {
        e.step();
        taus.push(e.sample().stroke_cycle);
    }
    let s = e.sample();
    assert!((s.outputs.time - s.t_hat / 240.0).abs() < 1e-15);
    assert!(taus.iter().all(|t| (0.0..1.0).contains(t)));
    assert!(s.wingbeat >= 10);
    assert!((e.step_seconds() - 1.0 / 240.0 / 120.0).abs() < 1e-15);
}

/// The stepper in its plain mode (first stage carried over, shared drive cosines, nothing else)
/// is the generic RK4 bit for bit, through a coefficient change and a reset; and its observations
/// are `lift_and_input_power` and the stroke rate at each step boundary, bit for bit. This pins
/// the carried-over stage and its invalidation; the additions of the engine's mode are checked
/// against a converged solution below.
#[test]
fn the_plain_stepper_is_the_generic_rk4_bit_for_bit() {
    use flapwing::model::dynamics::drive_phase;
    use flapwing::realtime::stepper::WingRk4;
    use flapwing::solver::Rk4;

    let n = 200;
    let h = 1.0 / f64::from(n);
    let mut m = model(r3());
    let mut generic = Rk4::<6>::new(h);
    let mut special = WingRk4::plain(h);
    let (mut ya, mut yb) = (m.rest_state(), m.rest_state());
    let mut t = 0.0;
    for step in 0..3000u32 {
        if step == 1000 {
            m.set_coefficients(b3()).unwrap();
            special.retune(&m);
        }
        if step == 2000 {
            ya = m.rest_state();
            yb = m.rest_state();
            special.invalidate();
        }
        generic.step(&m, t, &mut ya);
        let o = special.step(&m, t, &mut yb).end;
        t += h;
        assert_eq!(
            ya.map(f64::to_bits),
            yb.map(f64::to_bits),
            "state at step {step}"
        );
        let (lift, power) = m.lift_and_input_power(t, &ya);
        assert_eq!(o.lift.to_bits(), lift.to_bits(), "lift at step {step}");
        assert_eq!(
            o.input_power.to_bits(),
            power.to_bits(),
            "power at step {step}"
        );
        // The same figures from the independent path of the published outputs.
        let out = m.outputs(t, &ya);
        assert_eq!(
            o.lift.to_bits(),
            out.lift.to_bits(),
            "outputs lift at {step}"
        );
        assert_eq!(
            o.input_power.to_bits(),
            out.input_power.to_bits(),
            "outputs power at {step}"
        );
        let rate = WingModel::stroke_rate(&ya);
        assert_eq!(
            o.stroke_rate.to_bits(),
            rate.to_bits(),
            "stroke rate at {step}"
        );
        assert_eq!(drive_phase(t), (std::f64::consts::TAU * t).cos());
    }
    // Three evaluations per step plus one per step boundary (the carried-over first stage), and
    // one more after each invalidation.
    assert_eq!(special.evaluations(), 4 * 3000 + 1 + 2);
    assert_eq!(generic.evaluations(), 4 * 3000);
}

/// `simulate` converged: rtol 1e-10, 60 wingbeats from rest, the last one's means over 16384
/// samples (at the default 512 its trapezoid over the lift switch is itself off by up to 4e-5).
fn converged_options() -> RunOptions {
    RunOptions {
        beats: 60,
        eval_beats: 1,
        rtol: 1e-10,
        atol: 1e-13,
        samples_per_beat: 16384,
        max_steps: 4_000_000,
        ..RunOptions::default()
    }
}

/// L and PL of the last of 60 wingbeats from rest: the engine at `steps` per wingbeat.
fn engine_last(c: Coefficients, steps: u32) -> WingbeatSummary {
    let mut e = Engine::new(
        model(c),
        EngineConfig {
            steps_per_beat: steps,
            ..Default::default()
        },
    );
    *run(&mut e, 59).last().expect("59 wingbeats")
}

/// The default step (120 per wingbeat) against a converged solution, for the thesis's cases R3,
/// R4, A3, B3, the corner of Table 4.1 that needs the substeps most, and two random points of its
/// box: L and PL within 1e-4 (measured at most 6e-5; docs/model.md §15). The reference is `simulate` at rtol 1e-10 with its means
/// over 16384 samples per wingbeat: at the default 512 its trapezoid over the lift switch is
/// itself off by up to 4e-5.
#[test]
fn the_default_step_is_within_1e4_of_a_converged_solution() {
    let opts = converged_options();
    assert_eq!(EngineConfig::default().steps_per_beat, 120);
    let point = |k_phi, k_theta, k_psi| Coefficients {
        k_phi,
        k_theta,
        k_psi,
        m_max: 21.0,
    };
    for (name, c) in [
        ("R3", r3()),
        ("R4", r4()),
        ("A3", a3()),
        ("B3", b3()),
        ("corner", box_corner()),
        ("random 7", point(145.5, 2925.0, 12.55)),
        ("random 13", point(116.0, 5467.0, 10.1)),
    ] {
        let reference = analysis::simulate(&model(c), &opts).0;
        let s = engine_last(c, EngineConfig::default().steps_per_beat);
        let dl = rel(s.lift_to_weight, reference.lift_to_weight);
        let dpl = rel(s.power_loading, reference.power_loading_s_per_m);
        eprintln!(
            "{name}: L {:.6} ({dl:.1e}), PL {:.6} ({dpl:.1e})",
            s.lift_to_weight, s.power_loading
        );
        assert!(dl < 1e-4 && dpl < 1e-4, "{name}: dL {dl:e}, dPL {dpl:e}");
    }
}

/// The error falls at least fourfold from 100 to 200 steps per wingbeat, against the engine at
/// 1600, for cases whose springs need no substeps at 100 (which would hide the step's own
/// order; fourth order would be sixteenfold, the split switch and the fluctuation of the error
/// with the grid's phase keep it lower).
#[test]
fn the_fixed_step_converges() {
    let soft = |k_phi, k_theta, k_psi| Coefficients {
        k_phi,
        k_theta,
        k_psi,
        m_max: 21.0,
    };
    for c in [soft(60.0, 500.0, 20.0), soft(120.24, 1000.0, 11.31)] {
        assert_eq!(
            flapwing::realtime::stepper::substeps_for(0.01, model(c).stiffest_mode()),
            1
        );
        let fine = engine_last(c, 1600);
        let err = |n| {
            let s = engine_last(c, n);
            rel(s.lift_to_weight, fine.lift_to_weight).max(rel(s.power_loading, fine.power_loading))
        };
        let (e100, e200) = (err(100), err(200));
        eprintln!("error at 100 steps {e100:.2e}, at 200 {e200:.2e}");
        assert!(e200 * 4.0 < e100, "{e100:e} -> {e200:e}");
    }
}

/// On the steady wingbeat of B3, ω_z changes sign twice per wingbeat and the stepper splits
/// exactly those two steps; the plain mode never splits.
#[test]
fn steps_across_the_lift_switch_are_split_there() {
    use flapwing::realtime::stepper::WingRk4;
    let m = model(b3());
    let h = 1.0 / 120.0;
    let (mut rk, mut plain) = (WingRk4::new(h, &m), WingRk4::plain(h));
    assert_eq!(rk.substeps(), 1);
    let (mut y, mut yp) = (m.rest_state(), m.rest_state());
    let mut t = 0.0;
    for _ in 0..40 * 120 {
        rk.step(&m, t, &mut y);
        plain.step(&m, t, &mut yp);
        t += h;
    }
    let before = rk.splits();
    let mut sign_changes = 0;
    for _ in 0..10 * 120 {
        let wz = y[5];
        rk.step(&m, t, &mut y);
        t += h;
        if wz * y[5] < 0.0 {
            sign_changes += 1;
        }
    }
    assert_eq!(sign_changes, 20);
    assert_eq!(rk.splits() - before, 20);
    assert_eq!(plain.splits(), 0);
}

/// A step boundary that falls next to the lift switch changes nothing. At 1600 steps per
/// wingbeat this case has a boundary where ω_z = 0.002 (W = 2.7), inside the model's
/// regularised switch (|ω_z| < 20·δ·W, docs/model.md §7); evaluated there with the blended
/// lift, the stepper's first stage was wrong by an O(1) fraction of the jump, and L moved by
/// 5.7e-5 against 1560 and 1640 steps (and the switch's place, from the slope on the far side,
/// was off by O(h)). With the lift on the exact side at every stage and the switch placed on the
/// near side's continuation, the three agree to 2e-7.
#[test]
fn a_step_boundary_next_to_the_lift_switch_changes_nothing() {
    let c = Coefficients {
        k_phi: 54.1,
        k_theta: 53.0,
        k_psi: 44.55,
        m_max: 21.0,
    };
    let l: Vec<f64> = [1560, 1600, 1640]
        .iter()
        .map(|&n| engine_last(c, n).lift_to_weight)
        .collect();
    eprintln!("L at 1560, 1600, 1640 steps: {l:?}");
    for v in &l[1..] {
        assert!(rel(*v, l[0]) < 2e-6, "{l:?}");
    }
}

/// Two periodic motions of Table 4.1's low-k̂θ corner whose stroke reverses more than once per
/// drive period: k̂ = 60, 50, 35 briefly in mid-stroke (φ ≈ ±0.1 of ±0.83), k̂ = 60, 120, 20
/// at a second bottom (−1.086 against −1.090). Each reversal used to end a wingbeat: two or
/// three "wingbeats" per period, pattern erratic, L and PL off by up to 3.4 against `simulate`.
/// Now a wingbeat ends at the stroke minimum only (the lowest quarter of its range, at least
/// half a period on): one per period, figure-of-eight, L and PL within 1e-3 of `simulate`.
#[test]
fn strokes_that_reverse_twice_make_one_wingbeat_per_period() {
    let opts = converged_options();
    for (k_theta, k_psi) in [(50.0, 35.0), (120.0, 20.0)] {
        let c = Coefficients {
            k_phi: 60.0,
            k_theta,
            k_psi,
            m_max: 21.0,
        };
        let mut e = Engine::new(model(c), EngineConfig::default());
        let beats = run(&mut e, 59);
        assert!(
            e.t_hat() < 61.0,
            "{} drive periods for 59 wingbeats",
            e.t_hat()
        );
        for w in &beats[49..] {
            assert!((w.t_end - w.t_start - 1.0).abs() < 1e-6, "{w:?}");
            assert_eq!(w.pattern, Pattern::FigureOfEight);
        }
        let reference = analysis::simulate(&model(c), &opts).0;
        let last = beats.last().expect("wingbeats");
        let dl = rel(last.lift_to_weight, reference.lift_to_weight);
        let dpl = rel(last.power_loading, reference.power_loading_s_per_m);
        eprintln!("k_theta {k_theta}: dL {dl:.1e}, dPL {dpl:.1e}");
        assert!(dl < 1e-3 && dpl < 1e-3, "dL {dl:e}, dPL {dpl:e}");
    }
}

/// Table 4.1's stiffest deviation spring (A3, k̂θ = 5·10⁴) at 100 steps per wingbeat: plain RK4
/// blows up, the engine's stepper takes substeps (h·ω_n ≤ 0.35: seven) and agrees with the
/// default step; and a stiff but excited deviation spring (R4 at 100 steps) is within 1e-5 with
/// its substeps (without them the split stepper was 3.8e-4 off: docs/model.md §15).
#[test]
fn stiff_springs_get_substeps_instead_of_blowing_up() {
    use flapwing::realtime::stepper::WingRk4;
    let m = model(a3());
    let h = 1.0 / 100.0;
    let (mut rk, mut plain) = (WingRk4::new(h, &m), WingRk4::plain(h));
    assert_eq!(rk.substeps(), 7);
    assert_eq!(plain.substeps(), 1);
    let (mut y, mut yp) = (m.rest_state(), m.rest_state());
    let mut t = 0.0;
    let mut plain_failed = false;
    for _ in 0..20 * 100 {
        rk.step(&m, t, &mut y);
        if !plain_failed {
            plain.step(&m, t, &mut yp);
            plain_failed = !yp.iter().all(|v| v.is_finite() && v.abs() < 1e3);
        }
        t += h;
    }
    assert!(
        plain_failed,
        "plain RK4 at 100 steps stayed bounded: {yp:?}"
    );
    assert!(y.iter().all(|v| v.is_finite()));
    let coarse = engine_last(a3(), 100);
    let default = engine_last(a3(), EngineConfig::default().steps_per_beat);
    assert!(rel(coarse.lift_to_weight, default.lift_to_weight) < 1e-4);
    // A softer command takes the substeps away again.
    let soft = Coefficients {
        k_theta: 500.0,
        ..b3()
    };
    rk.retune(&model(soft));
    assert_eq!(rk.substeps(), 1);
    // R4 (k̂θ = 1800) at 100 steps: h·ω_n = 0.42, two substeps.
    let fine = engine_last(r4(), 1600);
    let coarse = engine_last(r4(), 100);
    assert!(rel(coarse.lift_to_weight, fine.lift_to_weight) < 1e-5);
    assert!(rel(coarse.power_loading, fine.power_loading) < 2e-5);
}
