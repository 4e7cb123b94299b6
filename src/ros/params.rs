//! ros2-client's parameter values to the project's own ([`crate::config::parameters::Value`])
//! and back, and the project's [`Descriptor`]s as ros2-client's, at the edge of the node.

use crate::config::parameters::{Descriptor, Value};
use ros2_client::ParameterValue as P;
use ros2_client::parameters::{NumericRange, ParameterDescriptor};

pub fn from_ros(v: &P) -> Value {
    match v {
        P::NotSet => Value::NotSet,
        P::Boolean(b) => Value::Bool(*b),
        P::Integer(i) => Value::Integer(*i),
        P::Double(d) => Value::Double(*d),
        P::String(s) => Value::String(s.clone()),
        P::ByteArray(a) => Value::ByteArray(a.clone()),
        P::BooleanArray(a) => Value::BoolArray(a.clone()),
        P::IntegerArray(a) => Value::IntegerArray(a.clone()),
        P::DoubleArray(a) => Value::DoubleArray(a.clone()),
        P::StringArray(a) => Value::StringArray(a.clone()),
    }
}

pub fn to_ros(v: &Value) -> P {
    match v {
        Value::NotSet => P::NotSet,
        Value::Bool(b) => P::Boolean(*b),
        Value::Integer(i) => P::Integer(*i),
        Value::Double(d) => P::Double(*d),
        Value::String(s) => P::String(s.clone()),
        Value::ByteArray(a) => P::ByteArray(a.clone()),
        Value::BoolArray(a) => P::BooleanArray(a.clone()),
        Value::IntegerArray(a) => P::IntegerArray(a.clone()),
        Value::DoubleArray(a) => P::DoubleArray(a.clone()),
        Value::StringArray(a) => P::StringArray(a.clone()),
    }
}

/// The descriptor of a parameter holding `value`: its type is the value's (a double stays a
/// double, whatever a client sends), its range a `floating_point_range` (step 0: any value).
pub fn descriptor_to_ros(d: &Descriptor, value: &P) -> ParameterDescriptor {
    ParameterDescriptor {
        name: d.name.to_owned(),
        param_type: value.to_parameter_type(),
        description: d.description.clone(),
        additional_constraints: d.constraints.clone(),
        read_only: false,
        dynamic_typing: false,
        range: match d.range {
            Some((from_value, to_value)) => NumericRange::FloatingPointRange {
                from_value,
                to_value,
                step: 0.0,
            },
            None => NumericRange::NotSpecified,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::parameters::declarations;
    use crate::model::{CoefficientBounds, WingParameters};

    #[test]
    fn descriptors_carry_the_range_and_the_type() {
        let decl = declarations(&WingParameters::default(), &CoefficientBounds::default());
        for (name, v, d) in &decl {
            let value = to_ros(v);
            let r = descriptor_to_ros(d, &value);
            assert_eq!(r.name, *name);
            assert_eq!(r.param_type, value.to_parameter_type());
            assert_eq!(r.description, d.description);
            assert_eq!(r.additional_constraints, d.constraints);
            match (d.range, &r.range) {
                (
                    Some((from, to)),
                    NumericRange::FloatingPointRange {
                        from_value,
                        to_value,
                        step,
                    },
                ) => assert_eq!((from, to, 0.0), (*from_value, *to_value, *step), "{name}"),
                (None, NumericRange::NotSpecified) => {}
                other => panic!("{name}: {other:?}"),
            }
        }
        let (_, v, d) = &decl
            .iter()
            .find(|(n, ..)| *n == "flap_frequency")
            .expect("declared");
        let r = descriptor_to_ros(d, &to_ros(v));
        assert!(matches!(
            r.range,
            NumericRange::FloatingPointRange { from_value, to_value, .. }
                if from_value == 10.0 && to_value == 1000.0
        ));
    }

    #[test]
    fn every_kind_round_trips() {
        for v in [
            P::NotSet,
            P::Boolean(true),
            P::Integer(-3),
            P::Double(1.5),
            P::String("s".into()),
            P::ByteArray(vec![1, 2]),
            P::BooleanArray(vec![false]),
            P::IntegerArray(vec![7]),
            P::DoubleArray(vec![0.25]),
            P::StringArray(vec!["a".into()]),
        ] {
            assert_eq!(format!("{:?}", to_ros(&from_ros(&v))), format!("{v:?}"));
        }
    }
}
