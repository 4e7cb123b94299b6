//! The node's parameters: the keys of the parameter file (params/defaults.yaml) that describe
//! the live wing, read from and written into [`WingParameters`], with the validation a change
//! must pass before it reaches the engine (the same as the command topic's for the four
//! coefficients: finite, non-negative, inside the bounds of Table 4.1; then the model's own).
//!
//! Values are the project's own [`Value`] (the kinds of `rcl_interfaces/ParameterValue`): the
//! ROS node converts at its edge, a recording's `/parameter_events` convert in
//! [`crate::msgs::convert`]. A change is parsed once into a [`Setting`], a small `Copy` value
//! that the real-time loop applies to the parameters in force at its step.

use crate::model::{
    ChordReading, CoefficientBounds, InertiaReading, LiftDirection, WingModel, WingParameters,
};
use thiserror::Error;

/// A parameter value, with the kinds ROS 2 gives parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    NotSet,
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
    ByteArray(Vec<u8>),
    BoolArray(Vec<bool>),
    IntegerArray(Vec<i64>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
}

/// A parameter change that cannot be made, naming the parameter.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter {name}: {reason}")]
pub struct ParameterError {
    pub name: String,
    pub reason: String,
}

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

fn parse_enum<T: serde::de::DeserializeOwned>(name: &str, s: &str) -> Result<T, ParameterError> {
    serde_json::from_value(serde_json::Value::String(s.to_owned())).map_err(|_| ParameterError {
        name: name.to_owned(),
        reason: format!("`{s}` is not a valid {name}"),
    })
}

/// The parameters (name, value) describing `p`.
pub fn values(p: &WingParameters) -> Vec<(&'static str, Value)> {
    let mut out: Vec<(&'static str, Value)> = DOUBLES
        .iter()
        .map(|(n, get, _)| (*n, Value::Double(get(p))))
        .collect();
    out.extend(BOOLS.iter().map(|(n, get, _)| (*n, Value::Bool(get(p)))));
    out.push(("chord_model", Value::String(enum_name(&p.options.chord))));
    out.push((
        "inertia_model",
        Value::String(enum_name(&p.options.inertia)),
    ));
    out.push((
        "lift_direction",
        Value::String(enum_name(&p.options.lift_direction)),
    ));
    out
}

/// One parameter set to one value, type checked: what the loop applies to the parameters in
/// force (`Copy`, so that it travels through the loop's preallocated ring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setting {
    /// Index into the double-valued parameters, value.
    Double(usize, f64),
    /// Index into the boolean parameters, value.
    Bool(usize, bool),
    Chord(ChordReading),
    Inertia(InertiaReading),
    LiftDirection(LiftDirection),
}

impl Setting {
    /// The parameter's name.
    pub fn name(&self) -> &'static str {
        match self {
            Setting::Double(i, _) => DOUBLES[*i].0,
            Setting::Bool(i, _) => BOOLS[*i].0,
            Setting::Chord(_) => "chord_model",
            Setting::Inertia(_) => "inertia_model",
            Setting::LiftDirection(_) => "lift_direction",
        }
    }

    /// Sets it in `p`.
    pub fn apply(&self, p: &mut WingParameters) {
        match *self {
            Setting::Double(i, v) => (DOUBLES[i].2)(p, v),
            Setting::Bool(i, v) => (BOOLS[i].2)(p, v),
            Setting::Chord(c) => p.options.chord = c,
            Setting::Inertia(m) => p.options.inertia = m,
            Setting::LiftDirection(d) => p.options.lift_direction = d,
        }
    }
}

/// Parameter `name` set to `value`, type checked (not yet validated against the model).
pub fn setting(name: &str, value: &Value) -> Result<Setting, ParameterError> {
    let bad = |reason: String| ParameterError {
        name: name.to_owned(),
        reason,
    };
    if let Some(i) = DOUBLES.iter().position(|d| d.0 == name) {
        let v = match value {
            Value::Double(v) => *v,
            Value::Integer(i) => *i as f64,
            other => return Err(bad(format!("must be a double, got {other:?}"))),
        };
        return Ok(Setting::Double(i, v));
    }
    if let Some(i) = BOOLS.iter().position(|b| b.0 == name) {
        return match value {
            Value::Bool(b) => Ok(Setting::Bool(i, *b)),
            other => Err(bad(format!("must be a bool, got {other:?}"))),
        };
    }
    let s = match value {
        Value::String(s) => s.as_str(),
        other => return Err(bad(format!("must be a string, got {other:?}"))),
    };
    match name {
        "chord_model" => Ok(Setting::Chord(parse_enum(name, s)?)),
        "inertia_model" => Ok(Setting::Inertia(parse_enum(name, s)?)),
        "lift_direction" => Ok(Setting::LiftDirection(parse_enum(name, s)?)),
        _ => Err(bad("is not a parameter of this node".into())),
    }
}

/// `p` with parameter `name` set to `value` (type checked; not yet validated).
pub fn with_value(
    p: &WingParameters,
    name: &str,
    value: &Value,
) -> Result<WingParameters, ParameterError> {
    let mut out = *p;
    setting(name, value)?.apply(&mut out);
    Ok(out)
}

/// Validates `p` for the live engine (coefficient bounds, then the model) and builds the model.
/// The error names the offending parameter (`fallback` when the model names none).
pub fn build_model(
    p: &WingParameters,
    bounds: &CoefficientBounds,
    fallback: &str,
) -> Result<WingModel, ParameterError> {
    p.coefficients
        .validate_within(bounds)
        .map_err(|e| ParameterError {
            name: e.field().to_owned(),
            reason: e.to_string(),
        })?;
    WingModel::new(*p).map_err(|e| ParameterError {
        name: fallback.to_owned(),
        reason: e.to_string(),
    })
}

/// Checks a change of one parameter: the new parameters and their model, or why not.
pub fn validate_change(
    current: &WingParameters,
    name: &str,
    value: &Value,
    bounds: &CoefficientBounds,
) -> Result<(WingParameters, WingModel), ParameterError> {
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
        let ok = validate_change(&p, "wing_length", &Value::Double(3.2e-3), &b);
        assert!(ok.is_ok());
        for (name, v) in [
            ("k_theta", Value::Double(-1.0)),
            ("k_phi", Value::Double(f64::NAN)),
            ("k_psi", Value::Double(1000.0)),
            ("wing_length", Value::Double(0.0)),
            ("flap_frequency", Value::String("x".into())),
            ("chord_model", Value::String("nonsense".into())),
        ] {
            match validate_change(&p, name, &v, &b) {
                Err(ParameterError { name: field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let q =
            with_value(&p, "chord_model", &Value::String("printed-r1".into())).expect("reading");
        assert_ne!(q.options.chord, p.options.chord);
    }
}
