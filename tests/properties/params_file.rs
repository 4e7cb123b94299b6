//! The params-file reader ([`ParamsFile::parse`], then `apply` and `actuator`): any text, and
//! any YAML of the ROS 2 layout with keys and values of every kind, gives an error or a value,
//! never a panic, and what it accepts is valid; and the file the project writes for the
//! parameters in force (`params_yaml`, the recordings' metadata) reads back to the same
//! parameters, bit for bit.

use flapwing::analysis::RunOptions;
use flapwing::config::ParamsFile;
use flapwing::config::parameters::{self, Value};
use flapwing::model::WingParameters;
use flapwing::msgs::run_info::params_yaml;
use proptest::collection::vec;
use proptest::prelude::*;

/// Every key a params file may hold, some near-misses, and the actuator's.
const KEYS: &[&str] = &[
    "description",
    "k_phi",
    "k_theta",
    "k_psi",
    "m_max",
    "flap_frequency",
    "insect_mass",
    "gravity",
    "wing_length",
    "mean_chord",
    "com_span",
    "inertia_xx",
    "inertia_yz",
    "air_density",
    "rotation_axis_position",
    "chord_model",
    "inertia_model",
    "lift_direction",
    "switch_width",
    "include_gravity",
    "beats",
    "eval_beats",
    "rtol",
    "atol",
    "transient_rtol",
    "max_steps",
    "samples_per_beat",
    "averaging",
    "actuator",
    "motor_resistance",
    "drive_waveform",
    "drive_amplitude",
    "split_cycle",
    "k_Phi",
    "unknown_key",
    "",
];

/// A YAML scalar or collection of the kinds a hand-written file may hold by mistake.
fn yaml_value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        prop::sample::select(vec![
            ".nan",
            ".inf",
            "-.inf",
            "NaN",
            "true",
            "false",
            "null",
            "~",
            "\"\"",
            "yes",
            "0x1F",
            "1e400",
            "-0.0",
            "\"inertia-implied\"",
            "printed-r1",
            "plate",
            "as-printed",
            "solver-points",
            "time",
            "torque",
            "dc_motor",
            "piezo",
            "split_cycle",
            "sine",
            "18446744073709551616",
            "4294967296",
            "&a 1",
            "*a",
            "!!binary aGk=",
            "'quoted'",
            "\"\\u0000\"",
            "|\n      block",
        ])
        .prop_map(str::to_string),
        "[a-z0-9 .:_-]{0,12}".prop_map(|s| s.to_string()),
    ];
    scalar.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            vec(inner.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
            vec(("[a-z]{1,6}", inner), 0..3).prop_map(|kv| {
                let body: Vec<String> = kv.into_iter().map(|(k, v)| format!("{k}: {v}")).collect();
                format!("{{{}}}", body.join(", "))
            }),
        ]
    })
}

/// A file of the ROS 2 layout: some node sections (ours among them, or not), keys, values.
fn yaml_file() -> impl Strategy<Value = String> {
    let node = prop::sample::select(vec!["flapwing", "/flapwing", "/**", "other", "flapwing2"]);
    let entries = vec((prop::sample::select(KEYS.to_vec()), yaml_value()), 0..12);
    vec((node, any::<bool>(), entries), 0..3).prop_map(|sections| {
        let mut out = String::new();
        for (node, with_params, entries) in sections {
            out.push_str(&format!("{node}:\n"));
            if with_params {
                out.push_str("  ros__parameters:\n");
            }
            for (k, v) in entries {
                out.push_str(&format!("    {k}: {v}\n"));
            }
        }
        out
    })
}

/// A file mutated: bytes replaced, removed or inserted at random places (indentation broken,
/// a colon lost, a quote opened).
fn mutated(text: String, edits: Vec<(usize, u8, u8)>) -> String {
    let mut b = text.into_bytes();
    for (at, what, byte) in edits {
        let at = if b.is_empty() { 0 } else { at % (b.len() + 1) };
        match what % 3 {
            0 if at < b.len() => b[at] = byte,
            1 if at < b.len() => {
                b.remove(at);
            }
            _ => b.insert(at, byte),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Everything the reader does with a text: parse, apply onto the defaults, the actuator. What
/// it accepts must be valid parameters.
fn read_all(text: &str) -> Result<(), TestCaseError> {
    let Ok(file) = ParamsFile::parse(text, "generated") else {
        return Ok(());
    };
    let _ = file.actuator("generated");
    let mut p = WingParameters::default();
    let mut run = RunOptions::default();
    if file.apply(&mut p, &mut run, "generated").is_ok() {
        prop_assert!(
            p.validate().is_ok(),
            "accepted invalid parameters from:\n{text}"
        );
    }
    Ok(())
}

/// Valid parameters: each double of the defaults scaled by a factor in [0.5, 2] or kept (those
/// the model refuses are skipped), the switches and readings of any value.
fn parameters() -> impl Strategy<Value = WingParameters> {
    let doubles: Vec<&'static str> = parameters::values(&WingParameters::default())
        .into_iter()
        .filter(|(_, v)| matches!(v, Value::Double(_)))
        .map(|(n, _)| n)
        .collect();
    let n = doubles.len();
    (
        vec(prop_oneof![Just(1.0), 0.5f64..2.0], n),
        any::<[bool; 2]>(),
        prop::sample::select(vec!["inertia-implied", "printed-r1"]),
        prop::sample::select(vec!["table", "plate"]),
        prop::sample::select(vec!["physical", "as-printed"]),
    )
        .prop_filter_map(
            "the model refuses",
            move |(factors, bools, chord, inertia, lift)| {
                let mut p = WingParameters::default();
                let d = WingParameters::default();
                let defaults = parameters::values(&d);
                for (name, f) in doubles.iter().zip(factors) {
                    let Some(Value::Double(v)) = defaults
                        .iter()
                        .find(|(k, _)| k == name)
                        .map(|(_, v)| v.clone())
                    else {
                        continue;
                    };
                    parameters::setting(name, &Value::Double(v * f))
                        .ok()?
                        .apply(&mut p);
                }
                for (name, b) in [
                    ("include_gravity", bools[0]),
                    ("include_aerodynamics", bools[1]),
                ] {
                    parameters::setting(name, &Value::Bool(b))
                        .ok()?
                        .apply(&mut p);
                }
                for (name, s) in [
                    ("chord_model", chord),
                    ("inertia_model", inertia),
                    ("lift_direction", lift),
                ] {
                    parameters::setting(name, &Value::String(s.into()))
                        .ok()?
                        .apply(&mut p);
                }
                p.validate().ok().map(|_| p)
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn any_text_gives_an_error_or_valid_parameters(text in ".{0,300}") {
        read_all(&text)?;
    }

    #[test]
    fn any_yaml_of_the_layout_gives_an_error_or_valid_parameters(text in yaml_file()) {
        read_all(&text)?;
    }

    #[test]
    fn mutated_files_give_an_error_or_valid_parameters(
        text in yaml_file(),
        edits in vec((any::<usize>(), any::<u8>(), prop::sample::select(b"\n :-\"'#[]{}&*!|>\t0a".to_vec())), 1..6),
    ) {
        read_all(&mutated(text, edits))?;
    }

    #[test]
    fn the_shipped_files_mutated_give_an_error_or_valid_parameters(
        which in 0usize..4,
        edits in vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8),
    ) {
        let path = ["params/defaults.yaml", "params/b3.yaml", "params/hummingbird-dc.yaml", "params/robobee-piezo.yaml"][which];
        let text = std::fs::read_to_string(path).expect("a shipped params file");
        read_all(&mutated(text, edits))?;
    }

    #[test]
    fn the_parameters_in_force_read_back_from_their_file(p in parameters()) {
        let text = params_yaml(&p);
        let file = ParamsFile::parse(&text, "written").map_err(|e| TestCaseError::fail(format!("{e:#}\n{text}")))?;
        let mut back = WingParameters::default();
        let mut run = RunOptions::default();
        file.apply(&mut back, &mut run, "written").map_err(|e| TestCaseError::fail(format!("{e:#}\n{text}")))?;
        prop_assert_eq!(back, p, "{}", text);
    }
}
