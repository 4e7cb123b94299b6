//! The fixed-step engine of the real-time node against the adaptive `simulate`: one engine,
//! two shells. Also commands at step boundaries, validation, divergence and reset.

use flapwing::analysis::{self, Pattern, RunOptions};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent, WingbeatSummary};

mod common;
use common::{b3, model, r3};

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
        for (steps, tol) in [(100, 1e-3), (200, 1e-4), (400, 1e-4)] {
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
    let mut p = WingParameters::default();
    p.coefficients = Coefficients {
        k_phi: 0.0,
        k_theta: 0.0,
        k_psi: 0.0,
        m_max: 40.0,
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
    assert!((e.step_seconds() - 1.0 / 240.0 / 200.0).abs() < 1e-15);
}

/// The engine's specialised RK4 (first stage carried over, shared drive cosines) is the generic
/// RK4 bit for bit, through a coefficient change and a reset; and its observations are
/// `lift_and_input_power` and the stroke rate at each step boundary, bit for bit.
#[test]
fn the_engine_stepper_is_the_generic_rk4_bit_for_bit() {
    use flapwing::model::dynamics::drive_phase;
    use flapwing::realtime::stepper::WingRk4;
    use flapwing::solver::Rk4;

    let n = 200;
    let h = 1.0 / f64::from(n);
    let mut m = model(r3());
    let mut generic = Rk4::<6>::new(h);
    let mut special = WingRk4::new(h);
    let (mut ya, mut yb) = (m.rest_state(), m.rest_state());
    let mut t = 0.0;
    for step in 0..3000u32 {
        if step == 1000 {
            m.set_coefficients(b3()).unwrap();
            special.invalidate();
        }
        if step == 2000 {
            ya = m.rest_state();
            yb = m.rest_state();
            special.invalidate();
        }
        generic.step(&m, t, &mut ya);
        let o = special.step(&m, t, &mut yb);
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
