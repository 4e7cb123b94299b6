//! The thesis's published cases (Table 3.1: R1-R4; Tables 4.2-4.5: A3, B3) and its qualitative
//! claims. The published numbers are in tests/data/thesis-tables.toml; flapwing's own numbers,
//! pinned tightly so that a regression fails, in tests/data/regression.toml. Exact agreement with
//! the thesis is impossible with the damaged text; docs/model.md sets both side by side and
//! explains each gap. Run with `--nocapture` to see the comparison.

use flapwing::analysis::{self, Pattern, RunOptions, RunSummary};
use flapwing::model::{ChordReading, Coefficients, WingModel, WingParameters};
use toml::Value;

fn data(name: &str) -> Value {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.parse::<toml::Table>().map(Value::Table).unwrap()
}

fn num(v: &Value, key: &str) -> f64 {
    match &v[key] {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        other => panic!("{key}: {other:?}"),
    }
}

/// Coefficients of a published case.
fn coefficients(case: &str) -> Coefficients {
    let t = data("thesis-tables.toml");
    let (table, entry) = match case {
        "A3" | "B3" => (&t["optimum"], &t["optimum"][case]),
        _ => (&t["table_3_1"], &t["table_3_1"][case]),
    };
    let get = |k: &str| {
        if entry.get(k).is_some() {
            num(entry, k)
        } else {
            num(table, k)
        }
    };
    Coefficients {
        k_phi: get("k_phi"),
        k_theta: get("k_theta"),
        k_psi: get("k_psi"),
        m_max: get("m_max"),
    }
}

fn simulate(case: &str, chord: ChordReading) -> RunSummary {
    let mut p = WingParameters {
        coefficients: coefficients(case),
        ..Default::default()
    };
    p.options.chord = chord;
    analysis::simulate(&WingModel::new(p).unwrap(), &RunOptions::default()).0
}

fn report(case: &str, what: &str, thesis: f64, ours: f64) {
    eprintln!(
        "{case:>3} {what:<24} thesis {thesis:>9.4}  flapwing {ours:>9.4}  deviation {:+6.1}%",
        100.0 * (ours - thesis) / thesis
    );
}

/// Our numbers stay where they were (tight), and the deviation from the thesis is reported.
#[test]
fn published_cases_regression() {
    let thesis = data("thesis-tables.toml");
    let reg = data("regression.toml");
    for chord in [ChordReading::InertiaImplied, ChordReading::PrintedR1] {
        eprintln!("-- chord reading: {}", chord.name());
        for case in ["R3", "R4", "A3", "B3"] {
            let s = simulate(case, chord);
            let r = &reg[chord.name()][case.to_lowercase().as_str()];
            let t = match case {
                "A3" | "B3" => &thesis["optimum"][case],
                _ => &thesis["table_3_1"][case],
            };
            let check = |what: &str, ours: f64, key: &str, tol: f64| {
                let pinned = num(r, key);
                assert!(
                    (ours - pinned).abs() <= tol,
                    "{case} ({}) {what}: {ours} drifted from the pinned {pinned}",
                    chord.name()
                );
            };
            check("L", s.lift_to_weight, "lift_to_weight", 1e-4);
            check("PL", s.power_loading_s_per_m, "power_loading", 1e-4);
            check(
                "stroke amplitude",
                s.stroke_amplitude_deg,
                "stroke_amplitude_deg",
                2e-3,
            );
            check(
                "rotation amplitude",
                s.rotation_amplitude_deg,
                "rotation_amplitude_deg",
                2e-3,
            );
            check("theta max", s.theta_max_deg, "theta_max_deg", 2e-3);
            check("theta min", s.theta_min_deg, "theta_min_deg", 2e-3);
            check("phi1", s.fourier.phi.amplitude_deg[0], "phi1_deg", 2e-3);
            check("psi1", s.fourier.psi.amplitude_deg[0], "psi1_deg", 2e-3);
            check("theta0", s.fourier.theta.a0_deg, "theta0_deg", 2e-3);
            check("beta_psi", s.beta_psi_deg, "beta_psi_deg", 2e-2);
            report(case, "L", num(t, "L"), s.lift_to_weight);
            report(case, "PL (s/m)", num(t, "PL"), s.power_loading_s_per_m);
            if case == "R3" {
                report(
                    case,
                    "stroke amplitude (deg)",
                    num(t, "stroke_amplitude_deg"),
                    s.stroke_amplitude_deg,
                );
                report(
                    case,
                    "rotation amplitude (deg)",
                    num(t, "rotation_amplitude_deg"),
                    s.rotation_amplitude_deg,
                );
                report(
                    case,
                    "max deviation (deg)",
                    num(t, "max_deviation_deg"),
                    s.theta_max_deg,
                );
            }
            if case == "A3" || case == "B3" {
                report(
                    case,
                    "phi1 (deg)",
                    num(t, "phi1_deg"),
                    s.fourier.phi.amplitude_deg[0],
                );
                report(
                    case,
                    "psi1 (deg)",
                    num(t, "psi1_deg"),
                    s.fourier.psi.amplitude_deg[0],
                );
            }
            if case == "B3" {
                report(
                    case,
                    "theta max (deg)",
                    num(t, "theta_max_deg"),
                    s.theta_max_deg,
                );
                report(
                    case,
                    "theta min (deg)",
                    num(t, "theta_min_deg"),
                    s.theta_min_deg,
                );
            }
        }
    }
}

/// Section 3.2: "only the wing in case R3 track an acceptable flapping trajectory" and it lifts
/// the insect; R2 "almost no lift"; R1 "erratic".
#[test]
fn table_3_1_qualitative_claims() {
    let r: Vec<RunSummary> = ["R1", "R2", "R3"]
        .iter()
        .map(|c| simulate(c, ChordReading::InertiaImplied))
        .collect();
    let (r1, r2, r3) = (&r[0], &r[1], &r[2]);
    assert_ne!(r3.pattern, Pattern::Erratic, "R3 is regular");
    assert!(r3.lift_to_weight > 1.0, "R3 lifts the insect");
    assert!(r3.within_physical_range);
    assert_eq!(r1.pattern, Pattern::Erratic, "R1 is erratic");
    assert!(
        r1.rotation_amplitude_deg > 90.0,
        "R1's rotation overshoots (thesis: > 120°)"
    );
    assert_eq!(r2.pattern, Pattern::Erratic, "R2 shows no stable property");
    assert!(r2.lift_to_weight < 1.0, "R2 lifts little");
    assert!(r2.lift_to_weight < r3.lift_to_weight && r1.lift_to_weight < r3.lift_to_weight);
    assert!(r3.power_loading_s_per_m > r2.power_loading_s_per_m);
    assert!(r3.power_loading_s_per_m > r1.power_loading_s_per_m);
}

/// Section 4.4: the optimal kinematics are figures-of-eight (deviation at twice the stroke
/// frequency, ω_θ = 4π) with delayed rotation (ψ lags the symmetric −90° phase, β_ψ < −90°),
/// stroke and rotation at the drive frequency; category B has a clear positive mean deviation.
#[test]
fn optima_are_figures_of_eight_with_delayed_rotation() {
    for case in ["A3", "B3"] {
        let s = simulate(case, ChordReading::InertiaImplied);
        assert_eq!(s.pattern, Pattern::FigureOfEight, "{case}");
        let tau = std::f64::consts::TAU;
        assert!((s.fourier.phi.frequency - tau).abs() < 1e-12);
        assert!((s.fourier.psi.frequency - tau).abs() < 1e-12);
        assert!((s.fourier.theta.frequency - 2.0 * tau).abs() < 1e-12);
        assert!(
            s.beta_psi_deg < -90.0 && s.beta_psi_deg > -180.0,
            "{case}: β_ψ {}",
            s.beta_psi_deg
        );
    }
    let a3 = simulate("A3", ChordReading::InertiaImplied);
    let b3 = simulate("B3", ChordReading::InertiaImplied);
    assert!(a3.theta_max_deg < 0.5, "k̂θ = 50000 locks the deviation");
    assert!(b3.fourier.theta.a0_deg > 1.0 && b3.theta_max_deg > 3.0);
}
