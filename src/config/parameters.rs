//! The node's parameters: the keys of the parameter file (params/defaults.yaml) that describe
//! the live wing, read from and written into [`WingParameters`], their [`Descriptor`]s (a
//! description and the range of each, from [`limits`]), and the validation a change must pass
//! before it reaches the engine (the same as the command topic's for the four coefficients:
//! finite, non-negative, inside the bounds of Table 4.1; then the model's own,
//! [`WingParameters::validate`]). An integer for a double is taken as that double.
//!
//! Values are the project's own [`Value`] (the kinds of `rcl_interfaces/ParameterValue`): the
//! ROS node converts at its edge, a recording's `/parameter_events` convert in
//! [`crate::msgs::convert`]. A change is parsed once into a [`Setting`], a small `Copy` value
//! that the real-time loop applies to the parameters in force at its step.

use crate::model::actuator::{ACTUATOR_KIND_PARAMETER, ACTUATOR_PARAMETERS, ActuatorParameter};
use crate::model::{
    ActuatorParams, ChordReading, CoefficientBounds, InertiaReading, LiftDirection, WingModel,
    WingParameters, limits,
};
use crate::readable::Readable;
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

impl ParameterError {
    /// The refusal as a parameter service answers it: the reason itself when it names the
    /// parameter first (the model's do: "flap_frequency = 1e9 Hz is outside ..."), else
    /// prefixed with the name.
    pub fn refusal(&self) -> String {
        if self.reason.starts_with(&format!("{} ", self.name)) {
            self.reason.clone()
        } else {
            format!("{}: {}", self.name, self.reason)
        }
    }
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

/// The actuator's parameters (name, value) for `a`: its kind (`actuator`, a string, fixed at
/// start) and every constant of [`ACTUATOR_PARAMETERS`]. The node declares them with a board
/// in the loop.
pub fn actuator_values(a: &ActuatorParams) -> Vec<(&'static str, Value)> {
    let mut out = vec![(
        ACTUATOR_KIND_PARAMETER,
        Value::String(a.kind.name().to_string()),
    )];
    out.extend(
        ACTUATOR_PARAMETERS
            .iter()
            .map(|p| (p.name, Value::Double((p.get)(a)))),
    );
    out
}

/// The actuator's parameters as [`actuator_values`] gives them, each with its descriptor (the
/// range and unit of [`ACTUATOR_PARAMETERS`]), for `ros2 param describe`.
pub fn actuator_declarations(a: &ActuatorParams) -> Vec<(&'static str, Value, Descriptor)> {
    actuator_values(a)
        .into_iter()
        .map(|(name, v)| {
            let d = match ACTUATOR_PARAMETERS.iter().find(|p| p.name == name) {
                Some(p) => Descriptor {
                    name,
                    description: format!("{}, {}", p.description, p.unit),
                    constraints: format!(
                        "valid [{}, {}] {}: checked on every set, as the params file's key",
                        Readable(p.range[0]),
                        Readable(p.range[1]),
                        p.unit
                    ),
                    range: Some((p.range[0], p.range[1])),
                },
                None => Descriptor {
                    name,
                    description: "what drives the stroke: internal, torque, dc_motor or piezo"
                        .to_owned(),
                    constraints: "chosen at start (params file or --actuator); read only"
                        .to_owned(),
                    range: None,
                },
            };
            (name, v, d)
        })
        .collect()
}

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

/// What the parameters without a range of their own are (the coefficients, the switches, the
/// readings).
const WHAT: &[(&str, &str)] = &[
    (
        "k_phi",
        "k̂φ = k_φ / (I_xx f²), the stroke spring's stiffness, non-dimensional (eq. 2.81)",
    ),
    (
        "k_theta",
        "k̂θ = k_θ / (I_xx f²), the deviation spring's stiffness, non-dimensional (eq. 2.82)",
    ),
    (
        "k_psi",
        "k̂ψ = k_ψ / (I_xx f²), the rotation spring's stiffness, non-dimensional (eq. 2.83)",
    ),
    (
        "m_max",
        "M̂max = M_max / (2π I_xx f²), the drive torque's amplitude, non-dimensional (eq. 2.84)",
    ),
    (
        "include_gravity",
        "include gravity (eqs. 2.67-2.69); false: a physics check",
    ),
    (
        "include_aerodynamics",
        "include the aerodynamic loads; false: the undamped spring-mass system",
    ),
    (
        "chord_model",
        "the aerodynamic chord: fitted to the inertia tensor, or from the printed r̂₁ (docs/model.md §1a)",
    ),
    (
        "inertia_model",
        "the inertia tensor: the inertia_* parameters, or a uniform plate of the chord (eqs. 2.25-2.30)",
    ),
    (
        "lift_direction",
        "the lift direction convention of eq. 2.40 (docs/model.md §2)",
    ),
];

/// The choices of the string-valued parameters (their serde names).
const CHOICES: &[(&str, &str)] = &[
    (
        "chord_model",
        "one of: inertia-implied (default), printed-r1",
    ),
    ("inertia_model", "one of: table (default), plate"),
    ("lift_direction", "one of: physical (default), as-printed"),
];

/// What must also hold between parameters, by the parameters it concerns
/// ([`WingParameters::validate`] checks it).
fn together(name: &str) -> &'static str {
    match name {
        "wing_length" | "mean_chord" => {
            "; and together: aspect ratio 2R/c̄ in [2, 20], wing_thickness <= mean_chord / 10, \
             com_span <= wing_length, com_chord <= mean_chord"
        }
        "wing_thickness" => "; and at most mean_chord / 10 (a thin plate)",
        "com_span" => "; and at most wing_length",
        "com_chord" => "; and at most mean_chord",
        n if n.starts_with("inertia_") => {
            "; and together a thin wing's tensor: I_xx = I_yy + I_zz within 5 %, \
             I_yy I_zz > I_yz²"
        }
        _ => "",
    }
}

fn text(table: &[(&str, &'static str)], name: &str) -> &'static str {
    table
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, t)| t)
}

/// What a parameter is and where it is valid: what a ROS parameter descriptor carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptor {
    pub name: &'static str,
    /// One line: what it is, with its unit.
    pub description: String,
    /// Its valid range and the cases the range comes from, or its choices, and what must also
    /// hold with other parameters.
    pub constraints: String,
    /// The valid range of a double, both ends included (None: not a number).
    pub range: Option<(f64, f64)>,
}

/// The descriptor of parameter `name` (the coefficients' range: `bounds`, the others' from
/// [`limits`]); None if it is not one of ours.
pub fn descriptor(name: &str, bounds: &CoefficientBounds) -> Option<Descriptor> {
    let name = static_name(name)?;
    let (description, constraints, range) = if let Some(l) = limits::of(name) {
        let unit = if l.unit.is_empty() {
            String::new()
        } else {
            format!(", {}", l.unit)
        };
        (
            format!("{}{unit}", l.what),
            format!("valid {}: {}{}", l.range_text(), l.why, together(name)),
            Some((l.min, l.max)),
        )
    } else if let Some(i) = COEFFICIENTS.iter().position(|c| *c == name) {
        let [min, max] = [bounds.k_phi, bounds.k_theta, bounds.k_psi, bounds.m_max][i];
        (
            text(WHAT, name).to_owned(),
            format!(
                "valid [{}, {}]: the box of Table 4.1, what ~/command may set too",
                Readable(min),
                Readable(max)
            ),
            Some((min, max)),
        )
    } else {
        (
            text(WHAT, name).to_owned(),
            text(CHOICES, name).to_owned(),
            None,
        )
    };
    Some(Descriptor {
        name,
        description,
        constraints,
        range,
    })
}

/// Every parameter describing `p`, with its descriptor, in declaration order.
pub fn declarations(
    p: &WingParameters,
    bounds: &CoefficientBounds,
) -> Vec<(&'static str, Value, Descriptor)> {
    values(p)
        .into_iter()
        .filter_map(|(n, v)| descriptor(n, bounds).map(|d| (n, v, d)))
        .collect()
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
    /// An actuator constant: index into [`ACTUATOR_PARAMETERS`], value (inside its range). It
    /// changes the actuator in force, not the wing's parameters.
    Actuator(usize, f64),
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
            Setting::Actuator(i, _) => ACTUATOR_PARAMETERS[*i].name,
        }
    }

    /// Sets it in `p` (an actuator constant leaves `p` as it is: see [`Self::apply_actuator`]).
    pub fn apply(&self, p: &mut WingParameters) {
        match *self {
            Setting::Double(i, v) => (DOUBLES[i].2)(p, v),
            Setting::Bool(i, v) => (BOOLS[i].2)(p, v),
            Setting::Chord(c) => p.options.chord = c,
            Setting::Inertia(m) => p.options.inertia = m,
            Setting::LiftDirection(d) => p.options.lift_direction = d,
            Setting::Actuator(..) => {}
        }
    }

    /// Sets it in the actuator's parameters `a`; false if it is not an actuator constant.
    pub fn apply_actuator(&self, a: &mut ActuatorParams) -> bool {
        match *self {
            Setting::Actuator(i, v) => {
                (ACTUATOR_PARAMETERS[i].set)(a, v);
                true
            }
            _ => false,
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
    if let Some(i) = ACTUATOR_PARAMETERS.iter().position(|p| p.name == name) {
        let v = match value {
            Value::Double(v) => *v,
            Value::Integer(i) => *i as f64,
            other => return Err(bad(format!("must be a double, got {other:?}"))),
        };
        let p: &ActuatorParameter = &ACTUATOR_PARAMETERS[i];
        p.check(v).map_err(|e| bad(e.to_string()))?;
        return Ok(Setting::Actuator(i, v));
    }
    if name == ACTUATOR_KIND_PARAMETER {
        return Err(bad(
            "the drive source is chosen at start (params-file key `actuator`, --actuator): \
             restart the node to change it"
                .into(),
        ));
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

    fn change(name: &str, v: &Value) -> Result<(WingParameters, WingModel), ParameterError> {
        validate_change(
            &WingParameters::default(),
            name,
            v,
            &CoefficientBounds::default(),
        )
    }

    /// The reason a change is refused for, checking that the error names the parameter.
    fn refused(name: &str, v: Value) -> String {
        match change(name, &v) {
            Err(e) => {
                assert_eq!(e.name, name, "{e}");
                e.reason
            }
            Ok(_) => panic!("{name} = {v:?} taken"),
        }
    }

    #[test]
    fn changes_are_validated() {
        assert!(change("wing_length", &Value::Double(3.2e-3)).is_ok());
        for (name, v) in [
            ("k_theta", Value::Double(-1.0)),
            ("k_phi", Value::Double(f64::NAN)),
            ("k_psi", Value::Double(1000.0)),
            ("wing_length", Value::Double(0.0)),
            ("flap_frequency", Value::String("x".into())),
            ("chord_model", Value::String("nonsense".into())),
        ] {
            refused(name, v);
        }
        let p = WingParameters::default();
        let q =
            with_value(&p, "chord_model", &Value::String("printed-r1".into())).expect("reading");
        assert_ne!(q.options.chord, p.options.chord);
    }

    #[test]
    fn actuator_constants_are_settings_checked_against_their_ranges() {
        let a = ActuatorParams::for_kind(crate::model::ActuatorKind::DcMotor);
        let values = actuator_values(&a);
        assert_eq!(values[0], ("actuator", Value::String("dc_motor".into())));
        assert_eq!(values.len(), 1 + ACTUATOR_PARAMETERS.len());
        for (name, v) in &values[1..] {
            let s = setting(name, v).expect(name);
            let mut b = a;
            assert!(s.apply_actuator(&mut b));
            assert_eq!(b, a, "{name} round trips");
            let mut p = WingParameters::default();
            s.apply(&mut p);
            assert_eq!(
                p,
                WingParameters::default(),
                "{name} is not a wing parameter"
            );
        }
        let mut b = a;
        setting("motor_resistance", &Value::Integer(8))
            .unwrap()
            .apply_actuator(&mut b);
        assert_eq!(b.dc.resistance, 8.0);
        for (name, v, needle) in [
            ("motor_resistance", Value::Double(-1.0), "motor_resistance"),
            ("max_drive", Value::Double(f64::INFINITY), "max_drive"),
            ("gear_efficiency", Value::Double(1.5), "gear_efficiency"),
            ("max_current", Value::String("2".into()), "must be a double"),
            ("actuator", Value::String("piezo".into()), "chosen at start"),
        ] {
            let e = setting(name, &v).unwrap_err();
            assert_eq!(e.name, name);
            assert!(e.reason.contains(needle), "{name}: {e}");
        }
    }

    /// Every double parameter: at both ends of its range (the coefficients': Table 4.1's) it is
    /// taken unless it breaks a pair; just past them, NaN, ±inf, a string and a boolean are
    /// refused naming it; an integer is taken as that double.
    #[test]
    fn every_double_parameter_at_and_past_its_bounds() {
        let b = CoefficientBounds::default();
        for (name, _, _) in DOUBLES {
            let (from, to) = descriptor(name, &b)
                .and_then(|d| d.range)
                .unwrap_or_else(|| panic!("{name}: no range"));
            for (bound, past) in [
                (from, from - from.abs().max(1e-12) * 1e-6),
                (to, to + to.abs() * 1e-6),
            ] {
                let reason = refused(name, Value::Double(past));
                assert!(reason.contains(&format!("{name} = ")), "{reason}");
                // At the bound itself it is refused only for a pair it breaks, never the range.
                if let Err(e) = change(name, &Value::Double(bound)) {
                    assert!(
                        !e.reason.contains("is outside its valid range [")
                            || e.reason.starts_with("aspect ratio"),
                        "{name} at {bound}: {}",
                        e.reason
                    );
                }
            }
            for v in [
                Value::Double(f64::NAN),
                Value::Double(f64::INFINITY),
                Value::Double(f64::NEG_INFINITY),
                Value::String("1.0".into()),
                Value::Bool(true),
            ] {
                refused(name, v);
            }
        }
        // Integers for doubles: the same as the double.
        for (name, i) in [
            ("k_psi", 9),
            ("k_theta", 1410),
            ("flap_frequency", 200),
            ("gravity", 0),
        ] {
            let (q, _) = change(name, &Value::Integer(i)).expect(name);
            let (r, _) = change(name, &Value::Double(i as f64)).expect(name);
            assert_eq!(q, r, "{name}");
        }
        assert!(refused("k_psi", Value::Integer(9_000_000_000)).contains("k_psi = 9e9"));
    }

    /// Issue #17's cases: a gigahertz refused by its range, 1e308 printed readably.
    #[test]
    fn a_gigahertz_and_1e308_are_refused_readably() {
        let e = change("flap_frequency", &Value::Double(1e9)).expect_err("1 GHz");
        assert!(
            e.reason
                .starts_with("flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz"),
            "{e}"
        );
        // The model's reason names the parameter: the refusal does not repeat it.
        assert_eq!(e.refusal(), e.reason);
        let e = change("k_theta", &Value::Double(1e308)).expect_err("1e308");
        assert!(e.reason.contains("1e308"), "{e}");
        assert!(e.reason.len() < 200, "{e}");
        assert!(e.refusal().starts_with("k_theta"), "{}", e.refusal());
    }

    #[test]
    fn every_actuator_parameter_is_declared_with_its_range() {
        let a = ActuatorParams::default();
        let d = actuator_declarations(&a);
        assert_eq!(d.len(), ACTUATOR_PARAMETERS.len() + 1);
        assert_eq!(d[0].0, ACTUATOR_KIND_PARAMETER);
        assert_eq!(d[0].2.range, None);
        for ((name, v, desc), p) in d[1..].iter().zip(ACTUATOR_PARAMETERS) {
            assert_eq!(*name, p.name);
            assert_eq!(desc.range, Some((p.range[0], p.range[1])), "{name}");
            assert!(
                desc.description.contains(p.unit),
                "{name}: {}",
                desc.description
            );
            assert!(matches!(v, Value::Double(x) if *x == (p.get)(&a)), "{name}");
        }
    }

    #[test]
    fn every_parameter_has_a_descriptor() {
        let b = CoefficientBounds::default();
        let p = WingParameters::default();
        let d = declarations(&p, &b);
        assert_eq!(d.len(), names().len());
        for (name, value, desc) in &d {
            assert_eq!(desc.name, *name);
            assert!(
                !desc.description.is_empty() && !desc.description.contains('\n'),
                "{name}"
            );
            if !matches!(value, Value::Bool(_)) {
                assert!(!desc.constraints.is_empty(), "{name}");
            }
            match (value, desc.range) {
                (Value::Double(v), Some((from, to))) => {
                    assert!(from <= *v && *v <= to, "{name}: {v}")
                }
                (Value::Double(_), None) => panic!("{name}: no range"),
                (_, None) => {}
                _ => panic!("{name}: a range on a non-double"),
            }
        }
        let f = descriptor("flap_frequency", &b).expect("declared");
        assert_eq!(f.description, "drive (flapping) frequency f, Hz");
        assert!(f.constraints.starts_with("valid [10, 1000] Hz: "));
        assert_eq!(f.range, Some((10.0, 1000.0)));
        let k = descriptor("k_theta", &b).expect("declared");
        assert_eq!(k.range, Some((30.0, 50000.0)));
        let c = descriptor("chord_model", &b).expect("declared");
        assert_eq!(
            c.constraints,
            "one of: inertia-implied (default), printed-r1"
        );
        assert_eq!(descriptor("nonsense", &b), None);
    }
}
