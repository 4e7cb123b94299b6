//! Parameter files and flags as a user writes them (issue #17): integers for doubles, every
//! value against its range with a reason that names it, numbers printed readably.

mod common;

use common::scratch::Scratch;
use common::{assert_rejected, flapwing};

fn file(scratch: &Scratch, name: &str, body: &str) -> String {
    let path = scratch.join(name);
    std::fs::write(&path, format!("flapwing:\n  ros__parameters:\n{body}")).expect("write");
    path.to_string_lossy().into_owned()
}

#[test]
fn integers_in_a_parameter_file_are_doubles() {
    let scratch = Scratch::new("params-cli");
    let f = file(
        &scratch,
        "integers.yaml",
        "    k_psi: 9\n    flap_frequency: 240\n",
    );
    let out = flapwing(&[
        "simulate",
        "--params",
        &f,
        "--json",
        "--beats",
        "2",
        "--eval-beats",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["coefficients"]["k_psi"], 9.0);
}

#[test]
fn out_of_range_values_name_their_range_readably() {
    let scratch = Scratch::new("params-cli");
    let giga = file(&scratch, "giga.yaml", "    flap_frequency: 1.0e9\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &giga]),
        &["flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz ("],
    );
    let dense = file(&scratch, "dense.yaml", "    air_density: 1000\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &dense]),
        &["air_density = 1000 kg/m³ is outside its valid range [0.3, 1.6] kg/m³"],
    );
    let nan = file(&scratch, "nan.yaml", "    inertia_zz: .nan\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &nan]),
        &["inertia_zz = NaN is not a number in its valid range"],
    );
    let huge = file(&scratch, "huge.yaml", "    k_theta: -1.0e308\n");
    let out = flapwing(&["simulate", "--params", &huge]);
    assert_rejected(&out, &["k_theta = -1e308 is negative"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("0000000"), "{err}");
    let slender = file(&scratch, "slender.yaml", "    mean_chord: 1.0e-4\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &slender]),
        &["aspect ratio 2R/c̄ = 2 × 0.003 m / 0.0001 m = 60 is outside its valid range [2, 20]"],
    );
    let tensor = file(&scratch, "tensor.yaml", "    inertia_xx: 1.0e-14\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &tensor]),
        &["I_xx = 1e-14 kg m² is not I_yy + I_zz = 6.473e-15 kg m² within 5 %"],
    );
    let samples = file(&scratch, "samples.yaml", "    samples_per_beat: 8\n");
    assert_rejected(
        &flapwing(&["simulate", "--params", &samples]),
        &["samples_per_beat = 8 is outside its valid range [16, 65536]"],
    );
}
