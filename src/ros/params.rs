//! ros2-client's parameter values to the project's own ([`crate::config::parameters::Value`])
//! and back, at the edge of the node.

use crate::config::parameters::Value;
use ros2_client::ParameterValue as P;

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

#[cfg(test)]
mod tests {
    use super::*;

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
