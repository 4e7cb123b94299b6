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

/// The comparison of docs/model.md ("Comparison with the thesis", inertia-implied chord) pinned:
/// each row's deviation from the thesis stays what the table says, to its printed digits, so a
/// change that moves the model towards or away from the thesis fails here and the table is
/// written again. Rows without a percentage (angles near a sign change) pin flapwing's value.
#[test]
fn deviations_from_the_thesis_are_as_documented() {
    /// (case, quantity, thesis, flapwing as printed, deviation % as printed and half its last
    /// digit).
    type Row = (&'static str, &'static str, f64, f64, Option<(f64, f64)>);
    const ROWS: &[Row] = &[
        ("R3", "L", 1.56, 1.567, Some((0.5, 0.05))),
        ("R3", "PL", 0.3141, 0.2883, Some((-8.2, 0.05))),
        ("R3", "stroke amplitude", 72.2, 85.4, Some((18.0, 0.5))),
        ("R3", "rotation amplitude", 64.0, 71.4, Some((12.0, 0.5))),
        ("R3", "max deviation", 7.9, 9.32, Some((18.0, 0.5))),
        ("R4", "L", 0.59, 1.243, Some((111.0, 0.5))),
        ("R4", "PL", 0.1350, 0.2092, Some((55.0, 0.5))),
        ("A3", "L", 1.00, 0.902, Some((-9.8, 0.05))),
        ("A3", "PL", 0.3308, 0.3496, Some((5.7, 0.05))),
        ("A3", "phi1", 55.76, 52.13, Some((-6.5, 0.05))),
        ("A3", "psi1", 53.68, 56.98, Some((6.2, 0.05))),
        ("A3", "beta_psi", -103.29, -108.2, None),
        ("B3", "L", 1.00, 0.932, Some((-6.8, 0.05))),
        ("B3", "PL", 0.3546, 0.3465, Some((-2.3, 0.05))),
        ("B3", "phi1", 55.65, 56.00, Some((0.6, 0.05))),
        ("B3", "psi1", 55.23, 63.60, Some((15.0, 0.5))),
        ("B3", "theta0", 2.4, 2.59, Some((8.0, 0.5))),
        ("B3", "theta max", 5.87, 5.82, Some((-0.9, 0.05))),
        ("B3", "theta min", -1.31, -2.62, None),
        ("B3", "beta_psi", -107.06, -123.0, None),
    ];
    let mut runs = std::collections::HashMap::new();
    let mut wrong = Vec::new();
    for &(case, what, thesis, printed, deviation) in ROWS {
        let s = runs
            .entry(case)
            .or_insert_with(|| simulate(case, ChordReading::InertiaImplied));
        let ours = match what {
            "L" => s.lift_to_weight,
            "PL" => s.power_loading_s_per_m,
            "stroke amplitude" => s.stroke_amplitude_deg,
            "rotation amplitude" => s.rotation_amplitude_deg,
            "max deviation" | "theta max" => s.theta_max_deg,
            "theta min" => s.theta_min_deg,
            "phi1" => s.fourier.phi.amplitude_deg[0],
            "psi1" => s.fourier.psi.amplitude_deg[0],
            "theta0" => s.fourier.theta.a0_deg,
            "beta_psi" => s.beta_psi_deg,
            other => panic!("no quantity {other}"),
        };
        let ok = match deviation {
            Some((pct, half)) => (100.0 * (ours - thesis) / thesis - pct).abs() <= half + 1e-9,
            // The printed value's last digit: 0.1 degree.
            None => (ours - printed).abs() <= 0.05 + 1e-9,
        };
        if !ok {
            wrong.push(format!(
                "{case} {what}: flapwing {ours:.4} against the thesis's {thesis} ({:+.2} %); docs/model.md says {printed} ({deviation:?})",
                100.0 * (ours - thesis) / thesis
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "the comparison with the thesis moved:\n{}",
        wrong.join("\n")
    );
}
