//! `flapwing simulate` as a user runs it: outputs, parameter files, and bad input (one-line
//! error naming the problem, exit code 2).

mod common;

use common::scratch::Scratch;
use common::{assert_rejected, flapwing};
use std::path::PathBuf;
use std::process::Output;

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

#[test]
fn json_has_the_documented_keys() {
    let v = json(&flapwing(&["simulate", "--json"]));
    for key in [
        "lift_to_weight",
        "power_loading_s_per_m",
        "phi_max_deg",
        "phi_min_deg",
        "psi_max_deg",
        "psi_min_deg",
        "theta_max_deg",
        "theta_min_deg",
        "pattern",
        "fourier",
        "coefficients",
        "beta_psi_deg",
        "beta_theta_deg",
        "model",
        "run",
        "solver",
        "power",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for angle in ["phi", "theta", "psi"] {
        let f = &v["fourier"][angle];
        assert!(f["a0_deg"].is_f64() && f["frequency"].is_f64());
        assert_eq!(f["amplitude_deg"].as_array().unwrap().len(), 3);
        assert_eq!(f["phase_deg"].as_array().unwrap().len(), 3);
    }
    assert_eq!(
        v["coefficients"]["k_theta"], 1410.0,
        "built-in default is R3"
    );
    assert_eq!(v["pattern"], "figure-of-eight");
    assert_eq!(v["model"]["chord_model"], "inertia-implied");
}

#[test]
fn flags_override_the_parameter_file() {
    let v = json(&flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--k-psi",
        "12",
        "--beats",
        "20",
        "--json",
    ]));
    assert_eq!(v["coefficients"]["k_phi"], 120.24);
    assert_eq!(v["coefficients"]["k_psi"], 12.0);
    assert_eq!(v["run"]["beats"], 20);
    assert_eq!(v["run"]["eval_beats"], 10);
}

#[test]
fn every_shipped_parameter_file_loads() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("params");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("yaml") {
            continue;
        }
        let p = path.to_str().unwrap();
        let v = json(&flapwing(&[
            "simulate",
            "--params",
            p,
            "--beats",
            "2",
            "--eval-beats",
            "1",
            "--json",
        ]));
        assert!(v["lift_to_weight"].is_f64(), "{p}");
        n += 1;
    }
    assert!(n >= 7, "defaults + R1-R4 + A3 + B3");
}

#[test]
fn defaults_file_equals_the_built_in_defaults() {
    let a = json(&flapwing(&["simulate", "--json"]));
    let b = json(&flapwing(&[
        "simulate",
        "--params",
        "params/defaults.yaml",
        "--json",
    ]));
    assert_eq!(a["lift_to_weight"], b["lift_to_weight"]);
    assert_eq!(a["model"], b["model"]);
    assert_eq!(a["run"], b["run"]);
}

#[test]
fn table_output_is_readable() {
    let out = flapwing(&["simulate", "--params", "params/r3.yaml"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "lift-to-weight L",
        "power loading",
        "s/m",
        "pattern",
        "figure-of-eight",
    ] {
        assert!(text.contains(needle), "{needle} missing:\n{text}");
    }
}

#[test]
fn csv_time_series_is_written_in_si_units() {
    let scratch = Scratch::new("cli");
    let path = scratch.join("r3.csv");
    let p = path.to_str().unwrap();
    let out = flapwing(&["simulate", "--beats", "4", "--eval-beats", "2", "--csv", p]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    assert!(header.contains(&"phi_rad") && header.contains(&"input_power_w"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        4 * 512 + 1,
        "whole run at 512 samples per beat, from t = 0"
    );
    let last = rows.last().unwrap();
    assert!((last[0] - 4.0 / 240.0).abs() < 1e-12, "time in seconds");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let tau = header.iter().position(|h| *h == "stroke_cycle").unwrap();
    assert!(rows.iter().all(|r| (0.0..1.0).contains(&r[tau])));
}

#[test]
fn bad_input_is_rejected_with_one_line() {
    let scratch = Scratch::new("cli");
    assert_rejected(
        &flapwing(&["simulate", "--k-psi", "-1"]),
        &["k_psi", "negative"],
    );
    assert_rejected(
        &flapwing(&["simulate", "--k-phi", "NaN"]),
        &["k_phi", "finite"],
    );
    assert_rejected(&flapwing(&["simulate", "--m-max", "inf"]), &["m_max"]);
    assert_rejected(
        &flapwing(&["simulate", "--params", "no/such/file.yaml"]),
        &["no/such/file.yaml"],
    );
    assert_rejected(&flapwing(&["simulate", "--k-theta", "abc"]), &["k-theta"]);
    assert_rejected(&flapwing(&["simulate", "--beats", "0"]), &["beats"]);
    assert_rejected(
        &flapwing(&["simulate", "--eval-beats", "50"]),
        &["eval_beats"],
    );

    let unknown = scratch.join("unknown.yaml");
    std::fs::write(&unknown, "flapwing:\n  ros__parameters:\n    k_phy: 30.0\n").unwrap();
    assert_rejected(
        &flapwing(&["simulate", "--params", unknown.to_str().unwrap()]),
        &["k_phy"],
    );

    let negative = scratch.join("negative.yaml");
    std::fs::write(
        &negative,
        "flapwing:\n  ros__parameters:\n    wing_length: -3.0e-3\n",
    )
    .unwrap();
    assert_rejected(
        &flapwing(&["simulate", "--params", negative.to_str().unwrap()]),
        &["wing_length"],
    );

    let layout = scratch.join("layout.yaml");
    std::fs::write(&layout, "k_phi: 30.0\n").unwrap();
    assert_rejected(
        &flapwing(&["simulate", "--params", layout.to_str().unwrap()]),
        &["ros__parameters"],
    );

    let broken = scratch.join("broken.yaml");
    std::fs::write(&broken, "flapwing: [unclosed\n").unwrap();
    assert_rejected(
        &flapwing(&["simulate", "--params", broken.to_str().unwrap()]),
        &["YAML"],
    );

    let wrong_type = scratch.join("wrong-type.yaml");
    std::fs::write(
        &wrong_type,
        "flapwing:\n  ros__parameters:\n    k_phi: \"stiff\"\n",
    )
    .unwrap();
    assert_rejected(
        &flapwing(&["simulate", "--params", wrong_type.to_str().unwrap()]),
        &["k_phi"],
    );
}

#[test]
fn erratic_cases_report_and_never_hang() {
    let v = json(&flapwing(&[
        "simulate",
        "--params",
        "params/r1.yaml",
        "--json",
    ]));
    assert_eq!(v["pattern"], "erratic");
    assert!(v["solver"]["steps"].as_u64().unwrap() <= 400_000);
    assert_eq!(
        v["within_physical_range"], false,
        "R1's rotation passes 90°"
    );
}
