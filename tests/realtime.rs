//! The fixed-step engine of the real-time node against the adaptive `simulate`: one engine,
//! two shells. Also commands at step boundaries, validation, divergence and reset.

use flapwing::analysis::{self, Pattern, RunOptions};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent, WingbeatSummary};

fn model(c: Coefficients) -> WingModel {
    WingModel::new(WingParameters {
        coefficients: c,
        ..Default::default()
    })
    .unwrap()
}

fn r3() -> Coefficients {
    Coefficients {
        k_phi: 33.92,
        k_theta: 1410.0,
        k_psi: 8.0,
        m_max: 21.0,
    }
}

fn b3() -> Coefficients {
    Coefficients {
        k_phi: 120.24,
        k_theta: 1388.6,
        k_psi: 11.31,
        m_max: 21.0,
    }
}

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
