//! The Parameters panel: the SDK's parameter requests answered from the [`ParameterListener`].
//! A set goes through the listener's validation one parameter at a time, in a task that awaits
//! each answer (the program's loop applies it at its next step); the answer lists the
//! value in force for every parameter asked about (the new one, or the old one if refused, so
//! the panel shows what the program holds), a refusal goes back to that client as an error
//! status with its reason, and accepted changes are broadcast to every subscribed client.

use super::control::{ParamValue, ParameterListener};
use foxglove::WebSocketServerHandle;
use foxglove::websocket::{
    AnyClient, GetParametersResponder, Parameter, ParameterHandler, ParameterType, ParameterValue,
    SetParametersResponder,
};
use std::sync::{Arc, Mutex};

/// A protocol parameter from a name and value (floats typed as float64, so 10.0 stays a float).
pub fn to_parameter(name: &str, v: &ParamValue) -> Parameter {
    let (r#type, value) = match v {
        ParamValue::Float(x) => (
            Some(ParameterType::Float64),
            Some(ParameterValue::Float64(*x)),
        ),
        ParamValue::Integer(i) => (None, Some(ParameterValue::Integer(*i))),
        ParamValue::Bool(b) => (None, Some(ParameterValue::Bool(*b))),
        ParamValue::Text(s) => (None, Some(ParameterValue::String(s.clone()))),
        ParamValue::Unset => (None, None),
    };
    Parameter {
        name: name.to_owned(),
        r#type,
        value,
    }
}

/// The value a client sent (arrays and dictionaries, which no flapwing parameter takes, arrive
/// as Text of their JSON so that the listener refuses them by name).
pub fn from_parameter(p: &Parameter) -> ParamValue {
    match &p.value {
        None => ParamValue::Unset,
        Some(ParameterValue::Float64(x)) => ParamValue::Float(*x),
        Some(ParameterValue::Integer(i)) => match p.r#type {
            Some(ParameterType::Float64) => ParamValue::Float(*i as f64),
            _ => ParamValue::Integer(*i),
        },
        Some(ParameterValue::Bool(b)) => ParamValue::Bool(*b),
        Some(ParameterValue::String(s)) => ParamValue::Text(s.clone()),
        Some(other) => ParamValue::Text(serde_json::to_string(other).unwrap_or_default()),
    }
}

pub(super) struct Parameters {
    pub(super) listener: Arc<dyn ParameterListener>,
    /// For broadcasting accepted changes (set once the server runs).
    pub(super) server: Arc<Mutex<Option<WebSocketServerHandle>>>,
    /// The server's runtime, where each set request awaits its answers.
    pub(super) runtime: tokio::runtime::Handle,
}

impl ParameterHandler for Parameters {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let all = self.listener.parameters();
        let out = all
            .iter()
            .filter(|(n, _)| names.is_empty() || names.contains(n))
            .map(|(n, v)| to_parameter(n, v))
            .collect();
        responder.respond(out);
    }

    fn set(
        &self,
        client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let (listener, server) = (self.listener.clone(), self.server.clone());
        // One at a time, in the order given, each awaiting the program's answer.
        let asks: Vec<_> = parameters
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    listener.set_parameter(&p.name, &from_parameter(p)),
                )
            })
            .collect();
        self.runtime.spawn(async move {
            let mut answer = Vec::with_capacity(asks.len());
            let mut changed = Vec::new();
            for (name, ask) in asks {
                match ask.await {
                    Ok(now) => {
                        let q = to_parameter(&name, &now);
                        changed.push(q.clone());
                        answer.push(q);
                    }
                    Err(refusal) => {
                        client.send_error(format!("parameter {name}: {}", refusal.reason));
                        if let Some((_, v)) =
                            listener.parameters().into_iter().find(|(n, _)| *n == name)
                        {
                            answer.push(to_parameter(&name, &v));
                        }
                    }
                }
            }
            responder.respond(answer);
            if !changed.is_empty()
                && let Ok(guard) = server.lock()
                && let Some(h) = guard.as_ref()
            {
                h.publish_parameter_values(changed);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_survive_the_protocol_form() {
        for v in [
            ParamValue::Float(10.0),
            ParamValue::Float(-1.5e-7),
            ParamValue::Integer(120),
            ParamValue::Bool(true),
            ParamValue::Text("inertia-implied".into()),
            ParamValue::Unset,
        ] {
            assert_eq!(from_parameter(&to_parameter("x", &v)), v, "{v:?}");
        }
        // A whole float sent as JSON 10 with the float64 hint stays a float.
        let p = Parameter {
            name: "k_psi".into(),
            r#type: Some(ParameterType::Float64),
            value: Some(ParameterValue::Integer(10)),
        };
        assert_eq!(from_parameter(&p), ParamValue::Float(10.0));
    }
}
