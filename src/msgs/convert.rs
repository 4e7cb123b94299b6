//! From the engine's values to messages (pure): samples to WingState / WingAero / WingPower and
//! the body→wing transform, wingbeat summaries, command statuses, the planform marker, and
//! parameter values both ways.

use crate::config::parameters::Value;
use crate::model::WingParameters;
use crate::model::kinematics::EulerAngles;
use crate::msgs as m;
use crate::realtime::control::{Rejection, Source, StatusEvent};
use crate::realtime::{Sample, WingbeatSummary};
use nalgebra::{UnitQuaternion, Vector3};

/// Frame names of one node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frames {
    /// Body frame OXYZ (`<name>/body`).
    pub body: String,
    /// Wing frame oxyz (`<name>/wing`).
    pub wing: String,
}

impl Frames {
    pub fn new(node_name: &str) -> Self {
        Self {
            body: format!("{node_name}/body"),
            wing: format!("{node_name}/wing"),
        }
    }
}

pub fn header(stamp_ns: i64, frame_id: &str) -> m::Header {
    m::Header {
        stamp: m::Time::from_nanos(stamp_ns),
        frame_id: frame_id.to_owned(),
    }
}

pub fn wing_state(s: &Sample, stamp_ns: i64, f: &Frames) -> m::WingState {
    let o = &s.outputs;
    m::WingState {
        header: header(stamp_ns, &f.wing),
        stroke: o.angles.phi,
        deviation: o.angles.theta,
        rotation: o.angles.psi,
        stroke_rate: o.rates.phi,
        deviation_rate: o.rates.theta,
        rotation_rate: o.rates.psi,
        angular_velocity: o.omega.into(),
        stroke_cycle: s.stroke_cycle,
        wingbeat: s.wingbeat,
        step: s.step,
    }
}

pub fn wing_aero(s: &Sample, stamp_ns: i64, f: &Frames) -> m::WingAero {
    let o = &s.outputs;
    m::WingAero {
        header: header(stamp_ns, &f.body),
        force: o.force_body.into(),
        force_translational: o.force_tran_body.into(),
        force_rotational: o.force_rot_body.into(),
        moment: o.aero.moment().into(),
        angle_of_attack: o.aero.alpha,
        force_coefficient: o.force_coefficient,
    }
}

pub fn wing_power(s: &Sample, stamp_ns: i64, f: &Frames) -> m::WingPower {
    let o = &s.outputs;
    m::WingPower {
        header: header(stamp_ns, &f.wing),
        input_torque: o.input_torque,
        input_power: o.input_power,
        aerodynamic_power: o.aero_power,
        spring_power: o.spring_power,
        gravity_power: o.gravity_power,
        power_loading: o.lift / o.input_power,
    }
}

/// The rotation R_bw = R_Z(φ) R_X(θ) R_Y(ψ) (eq. 2.1) as a quaternion.
pub fn body_from_wing(a: &EulerAngles) -> m::Quaternion {
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a.phi)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a.theta)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a.psi);
    let c = q.quaternion().coords; // (i, j, k, w)
    m::Quaternion {
        x: c[0],
        y: c[1],
        z: c[2],
        w: c[3],
    }
}

pub fn transform(s: &Sample, stamp_ns: i64, f: &Frames) -> m::TFMessage {
    m::TFMessage {
        transforms: vec![m::TransformStamped {
            header: header(stamp_ns, &f.body),
            child_frame_id: f.wing.clone(),
            transform: m::Transform {
                translation: m::Vector3::default(),
                rotation: body_from_wing(&s.outputs.angles),
            },
        }],
    }
}

pub fn wingbeat(w: &WingbeatSummary, stamp_ns: i64, f: &Frames) -> m::WingbeatSummary {
    m::WingbeatSummary {
        header: header(stamp_ns, &f.wing),
        wingbeat: w.wingbeat,
        lift_to_weight: w.lift_to_weight,
        power_loading: w.power_loading,
        stroke_max: w.stroke_max,
        stroke_min: w.stroke_min,
        deviation_max: w.deviation_max,
        deviation_min: w.deviation_min,
        rotation_max: w.rotation_max,
        rotation_min: w.rotation_min,
        stroke: w.stroke.into(),
        deviation: w.deviation.into(),
        rotation: w.rotation.into(),
        pattern: w.pattern.name().to_owned(),
        coefficients: w.coefficients.into(),
    }
}

pub fn command_status(e: &StatusEvent) -> m::CommandStatus {
    let (accepted, field, reason) = match (&e.error, e.source) {
        (_, Source::Divergence(angle)) => (
            false,
            angle.to_owned(),
            format!(
                "state diverged ({angle} non-finite or beyond its limit) at step {}: the wing was reset to rest",
                e.step
            ),
        ),
        (_, Source::Hil { event, note }) => (e.error.is_none(), event.to_owned(), note.to_owned()),
        (None, Source::Service(s)) => (true, String::new(), format!("~/{s} at step {}", e.step)),
        (None, Source::Command) => (true, String::new(), String::new()),
        (None, Source::Parameter(p)) => (true, p.to_owned(), format!("parameter {p} applied")),
        (Some(Rejection::Coefficient(err)), Source::Parameter(p)) => {
            (false, p.to_owned(), format!("parameter {p}: {err}"))
        }
        (Some(Rejection::Coefficient(err)), _) => (false, err.field().to_owned(), err.to_string()),
        (Some(Rejection::Parameter(err)), _) => (false, err.name.clone(), err.reason.clone()),
        (Some(Rejection::Budget(err)), Source::Parameter(p)) => {
            (false, p.to_owned(), err.to_string())
        }
        // A whole command over the budget: no one field is to blame.
        (Some(Rejection::Budget(err)), _) => (false, String::new(), err.to_string()),
        (Some(err @ Rejection::QueueFull(_)), Source::Parameter(p)) => {
            (false, p.to_owned(), err.to_string())
        }
        (Some(err @ (Rejection::QueueFull(_) | Rejection::Hil(_))), _) => {
            (false, String::new(), err.to_string())
        }
    };
    m::CommandStatus {
        header: header(e.stamp_ns, ""),
        accepted,
        source: e.source.name().to_owned(),
        field,
        reason,
        applied_at_step: e.step,
        coefficients: e.coefficients().into(),
    }
}

/// A parameter value as the `rcl_interfaces/ParameterValue` message.
pub fn parameter_value(v: &Value) -> m::ParameterValue {
    let mut out = m::ParameterValue::default();
    match v {
        Value::NotSet => {}
        Value::Bool(b) => (out.value_type, out.bool_value) = (1, *b),
        Value::Integer(i) => (out.value_type, out.integer_value) = (2, *i),
        Value::Double(d) => (out.value_type, out.double_value) = (3, *d),
        Value::String(s) => (out.value_type, out.string_value) = (4, s.clone()),
        Value::ByteArray(a) => (out.value_type, out.byte_array_value) = (5, a.clone()),
        Value::BoolArray(a) => (out.value_type, out.bool_array_value) = (6, a.clone()),
        Value::IntegerArray(a) => (out.value_type, out.integer_array_value) = (7, a.clone()),
        Value::DoubleArray(a) => (out.value_type, out.double_array_value) = (8, a.clone()),
        Value::StringArray(a) => (out.value_type, out.string_array_value) = (9, a.clone()),
    }
    out
}

/// The inverse of [`parameter_value`] (None for an unknown type code).
pub fn from_parameter_value(v: &m::ParameterValue) -> Option<Value> {
    Some(match v.value_type {
        0 => Value::NotSet,
        1 => Value::Bool(v.bool_value),
        2 => Value::Integer(v.integer_value),
        3 => Value::Double(v.double_value),
        4 => Value::String(v.string_value.clone()),
        5 => Value::ByteArray(v.byte_array_value.clone()),
        6 => Value::BoolArray(v.bool_array_value.clone()),
        7 => Value::IntegerArray(v.integer_array_value.clone()),
        8 => Value::DoubleArray(v.double_array_value.clone()),
        9 => Value::StringArray(v.string_array_value.clone()),
        _ => return None,
    })
}

/// One changed parameter of node `node` as a ParameterEvent (what `/parameter_events` carries).
pub fn parameter_event(stamp_ns: i64, node: &str, name: &str, value: &Value) -> m::ParameterEvent {
    m::ParameterEvent {
        stamp: m::Time::from_nanos(stamp_ns),
        node: node.to_owned(),
        new_parameters: Vec::new(),
        changed_parameters: vec![m::Parameter {
            name: name.to_owned(),
            value: parameter_value(value),
        }],
        deleted_parameters: Vec::new(),
    }
}

/// The wing planform in the wing frame as a LINE_STRIP: root → tip along the leading edge,
/// back along the trailing edge of the Beta chord c(r) = c̄ ĉ(r/R) (eq. 2.20), closed at the root.
/// y runs along the span, z along the chord (leading edge at z = ẑ₀ c, trailing at (ẑ₀ − 1) c).
pub fn planform(p: &WingParameters, stamp_ns: i64, f: &Frames) -> m::Marker {
    const N: usize = 48;
    let chord = p.chord();
    let r_len = p.morphology.wing_length;
    let c_mean = p.morphology.mean_chord;
    let z0 = p.aero.rotation_axis_position;
    let c_at = |r_hat: f64| {
        let c = c_mean * chord.c_hat(r_hat);
        if c.is_finite() { c } else { 0.0 }
    };
    let r_at = |i: usize| i as f64 / N as f64;
    let mut points = Vec::with_capacity(2 * N + 3);
    for i in 0..=N {
        let r = r_at(i);
        points.push(m::Point {
            x: 0.0,
            y: r * r_len,
            z: z0 * c_at(r),
        });
    }
    for i in (0..=N).rev() {
        let r = r_at(i);
        points.push(m::Point {
            x: 0.0,
            y: r * r_len,
            z: (z0 - 1.0) * c_at(r),
        });
    }
    points.push(points[0]);
    m::Marker {
        header: header(stamp_ns, &f.wing),
        ns: "flapwing/planform".into(),
        id: 0,
        marker_type: m::Marker::LINE_STRIP,
        action: m::Marker::ADD,
        pose: m::Pose::default(),
        scale: m::Vector3 {
            x: r_len / 100.0,
            y: 0.0,
            z: 0.0,
        },
        color: m::ColorRGBA {
            r: 0.2,
            g: 0.5,
            b: 0.9,
            a: 1.0,
        },
        frame_locked: true,
        points,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;

    #[test]
    fn divergence_is_reported_as_a_status() {
        let ev = StatusEvent {
            ticket: 0,
            stamp_ns: 0,
            source: Source::Divergence("rotation"),
            error: None,
            step: 42,
            params: WingParameters::default(),
        };
        let st = command_status(&ev);
        assert!(!st.accepted);
        assert_eq!(st.source, "divergence");
        assert_eq!(st.field, "rotation");
        assert!(st.reason.contains("reset to rest") && st.reason.contains("42"));
        assert_eq!(st.applied_at_step, 42);
    }

    #[test]
    fn quaternion_matches_rotation_matrix() {
        let a = EulerAngles {
            phi: 0.7,
            theta: -0.2,
            psi: 1.1,
        };
        let q = body_from_wing(&a);
        let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        let r = uq.to_rotation_matrix().into_inner();
        let expect = kinematics::body_from_wing(&a);
        assert!((r - expect).abs().max() < 1e-12);
    }

    #[test]
    fn planform_is_closed_and_finite() {
        let p = WingParameters::default();
        let mk = planform(&p, 0, &Frames::new("flapwing"));
        assert_eq!(mk.points.first(), mk.points.last());
        assert!(mk.points.iter().all(|q| q.y.is_finite() && q.z.is_finite()));
        assert_eq!(mk.header.frame_id, "flapwing/wing");
    }
}
