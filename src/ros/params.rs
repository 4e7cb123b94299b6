//! The node's ROS 2 parameters: the keys of the parameter file (params/defaults.yaml) that
//! describe the live wing, read from and written into [`WingParameters`], with the validation a
//! change must pass before it reaches the engine (the same as the command topic's for the four
//! coefficients: finite, non-negative, inside the bounds of Table 4.1; then the model's own).

use super::RosError;
use crate::model::{CoefficientBounds, WingModel, WingParameters};
use ros2_client::ParameterValue;

/// Double-valued parameters: name, getter, setter.
type Get = fn(&WingParameters) -> f64;
type Set = fn(&mut WingParameters, f64);
type GetBool = fn(&WingParameters) -> bool;
type SetBool = fn(&mut WingParameters, bool);

const DOUBLES: &[(&str, Get, Set)] = &[
    (
        "k_phi",
        |p| p.coefficients.k_phi,
        |p, v| p.coefficients.k_phi = v,
    ),
    (
        "k_theta",
        |p| p.coefficients.k_theta,
        |p, v| p.coefficients.k_theta = v,
    ),
    (
        "k_psi",
        |p| p.coefficients.k_psi,
        |p, v| p.coefficients.k_psi = v,
    ),
    (
        "m_max",
        |p| p.coefficients.m_max,
        |p, v| p.coefficients.m_max = v,
    ),
    (
        "flap_frequency",
        |p| p.insect.flap_frequency,
        |p, v| p.insect.flap_frequency = v,
    ),
    (
        "insect_mass",
        |p| p.insect.insect_mass,
        |p, v| p.insect.insect_mass = v,
    ),
    ("gravity", |p| p.insect.gravity, |p, v| p.insect.gravity = v),
    (
        "wing_length",
        |p| p.morphology.wing_length,
        |p, v| p.morphology.wing_length = v,
    ),
    (
        "mean_chord",
        |p| p.morphology.mean_chord,
        |p, v| p.morphology.mean_chord = v,
    ),
    (
        "wing_thickness",
        |p| p.morphology.wing_thickness,
        |p, v| p.morphology.wing_thickness = v,
    ),
    (
        "wing_density",
        |p| p.morphology.wing_density,
        |p, v| p.morphology.wing_density = v,
    ),
    (
        "r1_hat",
        |p| p.morphology.r1_hat,
        |p, v| p.morphology.r1_hat = v,
    ),
    (
        "com_span",
        |p| p.morphology.com_span,
        |p, v| p.morphology.com_span = v,
    ),
    (
        "com_chord",
        |p| p.morphology.com_chord,
        |p, v| p.morphology.com_chord = v,
    ),
    (
        "inertia_xx",
        |p| p.table_inertia.ixx,
        |p, v| p.table_inertia.ixx = v,
    ),
    (
        "inertia_yy",
        |p| p.table_inertia.iyy,
        |p, v| p.table_inertia.iyy = v,
    ),
    (
        "inertia_zz",
        |p| p.table_inertia.izz,
        |p, v| p.table_inertia.izz = v,
    ),
    (
        "inertia_yz",
        |p| p.table_inertia.iyz,
        |p, v| p.table_inertia.iyz = v,
    ),
    (
        "air_density",
        |p| p.aero.air_density,
        |p, v| p.aero.air_density = v,
    ),
    (
        "rotational_damping_coefficient",
        |p| p.aero.rotational_damping_coefficient,
        |p, v| p.aero.rotational_damping_coefficient = v,
    ),
    (
        "rotation_axis_position",
        |p| p.aero.rotation_axis_position,
        |p, v| p.aero.rotation_axis_position = v,
    ),
    (
        "switch_width",
        |p| p.options.switch_width,
        |p, v| p.options.switch_width = v,
    ),
];

const BOOLS: &[(&str, GetBool, SetBool)] = &[
    (
        "include_gravity",
        |p| p.options.gravity,
        |p, v| p.options.gravity = v,
    ),
    (
        "include_aerodynamics",
        |p| p.options.aerodynamics,
        |p, v| p.options.aerodynamics = v,
    ),
];

/// String-valued readings (serde names of the enums, as in the parameter file).
const STRINGS: &[&str] = &["chord_model", "inertia_model", "lift_direction"];

/// The four coefficient parameters (what the command topic sets too).
pub const COEFFICIENTS: [&str; 4] = ["k_phi", "k_theta", "k_psi", "m_max"];

/// Every parameter name the node declares, in declaration order.
pub fn names() -> Vec<&'static str> {
    DOUBLES
        .iter()
        .map(|d| d.0)
        .chain(BOOLS.iter().map(|b| b.0))
        .chain(STRINGS.iter().copied())
        .collect()
}

/// The static name matching `name`, if it is one of ours.
pub fn static_name(name: &str) -> Option<&'static str> {
    names().into_iter().find(|n| *n == name)
}

fn enum_name<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

fn parse_enum<T: serde::de::DeserializeOwned>(name: &str, s: &str) -> Result<T, RosError> {
    serde_json::from_value(serde_json::Value::String(s.to_owned())).map_err(|_| {
        RosError::Parameter {
            name: name.to_owned(),
            reason: format!("`{s}` is not a valid {name}"),
        }
    })
}

/// The parameters (name, value) describing `p`.
pub fn values(p: &WingParameters) -> Vec<(&'static str, ParameterValue)> {
    let mut out: Vec<(&'static str, ParameterValue)> = DOUBLES
        .iter()
        .map(|(n, get, _)| (*n, ParameterValue::Double(get(p))))
        .collect();
    out.extend(
        BOOLS
            .iter()
            .map(|(n, get, _)| (*n, ParameterValue::Boolean(get(p)))),
    );
    out.push((
        "chord_model",
        ParameterValue::String(enum_name(&p.options.chord)),
    ));
    out.push((
        "inertia_model",
        ParameterValue::String(enum_name(&p.options.inertia)),
    ));
    out.push((
        "lift_direction",
        ParameterValue::String(enum_name(&p.options.lift_direction)),
    ));
    out
}

/// `p` with parameter `name` set to `value` (type checked; not yet validated).
pub fn with_value(
    p: &WingParameters,
    name: &str,
    value: &ParameterValue,
) -> Result<WingParameters, RosError> {
    let bad = |reason: String| RosError::Parameter {
        name: name.to_owned(),
        reason,
    };
    let mut out = *p;
    if let Some((_, _, set)) = DOUBLES.iter().find(|d| d.0 == name) {
        let v = match value {
            ParameterValue::Double(v) => *v,
            ParameterValue::Integer(i) => *i as f64,
            other => return Err(bad(format!("must be a double, got {other:?}"))),
        };
        set(&mut out, v);
        return Ok(out);
    }
    if let Some((_, _, set)) = BOOLS.iter().find(|b| b.0 == name) {
        match value {
            ParameterValue::Boolean(b) => set(&mut out, *b),
            other => return Err(bad(format!("must be a bool, got {other:?}"))),
        }
        return Ok(out);
    }
    let s = match value {
        ParameterValue::String(s) => s.as_str(),
        other => return Err(bad(format!("must be a string, got {other:?}"))),
    };
    match name {
        "chord_model" => out.options.chord = parse_enum(name, s)?,
        "inertia_model" => out.options.inertia = parse_enum(name, s)?,
        "lift_direction" => out.options.lift_direction = parse_enum(name, s)?,
        _ => return Err(bad("is not a parameter of this node".into())),
    }
    Ok(out)
}

/// Validates `p` for the live engine (coefficient bounds, then the model) and builds the model.
/// The error names the offending parameter (`fallback` when the model names none).
pub fn build_model(
    p: &WingParameters,
    bounds: &CoefficientBounds,
    fallback: &str,
) -> Result<WingModel, RosError> {
    p.coefficients
        .validate_within(bounds)
        .map_err(|e| RosError::Parameter {
            name: e.field().to_owned(),
            reason: e.to_string(),
        })?;
    WingModel::new(*p).map_err(|e| RosError::Parameter {
        name: fallback.to_owned(),
        reason: e.to_string(),
    })
}

/// Checks a change of one parameter: the new parameters and their model, or why not.
pub fn validate_change(
    current: &WingParameters,
    name: &str,
    value: &ParameterValue,
    bounds: &CoefficientBounds,
) -> Result<(WingParameters, WingModel), RosError> {
    let next = with_value(current, name, value)?;
    let model = build_model(&next, bounds, name)?;
    Ok((next, model))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_round_trips() {
        let p = WingParameters::default();
        for (name, value) in values(&p) {
            let q = with_value(&p, name, &value).expect(name);
            assert_eq!(q, p, "{name}");
        }
        assert_eq!(names().len(), values(&p).len());
    }

    #[test]
    fn changes_are_validated() {
        let p = WingParameters::default();
        let b = CoefficientBounds::default();
        let ok = validate_change(&p, "wing_length", &ParameterValue::Double(3.2e-3), &b);
        assert!(ok.is_ok());
        for (name, v) in [
            ("k_theta", ParameterValue::Double(-1.0)),
            ("k_phi", ParameterValue::Double(f64::NAN)),
            ("k_psi", ParameterValue::Double(1000.0)),
            ("wing_length", ParameterValue::Double(0.0)),
            ("flap_frequency", ParameterValue::String("x".into())),
            ("chord_model", ParameterValue::String("nonsense".into())),
        ] {
            match validate_change(&p, name, &v, &b) {
                Err(RosError::Parameter { name: field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let q = with_value(
            &p,
            "chord_model",
            &ParameterValue::String("printed-r1".into()),
        )
        .expect("reading");
        assert_ne!(q.options.chord, p.options.chord);
    }
}
