//! `node --foxglove`: the Foxglove server ([`crate::foxglove::NodeSink`]) subscribed to the node's
//! streams, and its listeners on the node's one control path: the Parameters panel as a ROS
//! parameter set ([`requests::set_parameter`], the refusal also on `~/command_status`, the
//! accepted change to the sinks as a parameter event), client publish as a `~/command` (to the
//! sinks, then to the [`Controller`]), and the services as the ROS services
//! ([`requests::trigger`]).

use crate::config::parameters::{self, Value};
use crate::foxglove::{
    CommandListener, Control, FoxgloveError, NodeSink, ParamValue, ParameterListener, Refusal,
    ServerConfig, ServiceCall, ServiceListener, SimClock,
};
use crate::msgs::convert;
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::control::{Change, Controller, Submitted};
use crate::realtime::requests::{self, ANSWER_TIMEOUT, Trigger};
use crate::realtime::runtime::Telemetry;
use crate::ros::node::{Endpoints, Handles, Stamper};
use futures::future::BoxFuture;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// Starts the server for the node of `e` (its streams, and in lockstep its simulated time, as
/// DDS stamps them) and subscribes it to `sinks`.
pub fn start(
    config: &ServerConfig,
    e: &Endpoints,
    h: &Handles,
    sinks: &Arc<Fanout>,
) -> Result<Arc<NodeSink>, FoxgloveError> {
    let control = Control {
        parameters: Some(Arc::new(Panel {
            controller: h.controller.clone(),
            sinks: sinks.clone(),
            node_fqn: e.node.clone(),
        })),
        commands: Some(Arc::new(Commands {
            controller: h.controller.clone(),
            sinks: sinks.clone(),
        })),
        services: Some(Arc::new(Calls {
            controller: h.controller.clone(),
            telemetry: h.telemetry.clone(),
        })),
        ..Control::default()
    };
    let clock = match &h.stamper {
        Stamper::Wall => None,
        sim @ Stamper::Sim(_) => {
            let sim = sim.clone();
            Some(Arc::new(move || sim.now_ns()) as SimClock)
        }
    };
    let sink = Arc::new(NodeSink::start(
        config, &e.node, &h.streams, clock, control,
    )?);
    sinks.subscribe(sink.clone());
    Ok(sink)
}

/// A parameter value as the WebSocket protocol carries it.
fn to_param(v: &Value) -> ParamValue {
    match v {
        Value::Double(x) => ParamValue::Float(*x),
        Value::Integer(i) => ParamValue::Integer(*i),
        Value::Bool(b) => ParamValue::Bool(*b),
        Value::String(s) => ParamValue::Text(s.clone()),
        // No parameter of the node has another kind.
        _ => ParamValue::Unset,
    }
}

fn from_param(v: &ParamValue) -> Value {
    match v {
        ParamValue::Float(x) => Value::Double(*x),
        ParamValue::Integer(i) => Value::Integer(*i),
        ParamValue::Bool(b) => Value::Bool(*b),
        ParamValue::Text(s) => Value::String(s.clone()),
        ParamValue::Unset => Value::NotSet,
    }
}

/// The Parameters panel: the node's parameters, set as a ROS parameter is.
struct Panel {
    controller: Arc<Controller>,
    sinks: Arc<Fanout>,
    node_fqn: String,
}

impl ParameterListener for Panel {
    fn parameters(&self) -> Vec<(String, ParamValue)> {
        parameters::values(&self.controller.in_force())
            .iter()
            .map(|(n, v)| ((*n).to_owned(), to_param(v)))
            .collect()
    }

    fn set_parameter(
        &self,
        name: &str,
        value: &ParamValue,
    ) -> BoxFuture<'static, Result<ParamValue, Refusal>> {
        let name = name.to_owned();
        let v = from_param(value);
        let submitted = requests::set_parameter(&self.controller, &name, &v);
        if submitted.is_ok() && self.sinks.wants(Stream::ParameterEvents) {
            let now = wall_ns();
            let ev = convert::parameter_event(now, &self.node_fqn, &name, &v);
            self.sinks.record(Stream::ParameterEvents, &ev, now, now);
        }
        Box::pin(async move {
            let Submitted { answer, .. } = submitted.map_err(|why| match why {
                requests::SetRefused::Invalid(e) => Refusal::new(&name, e.reason),
                q => Refusal::new(&name, q.to_string()),
            })?;
            let st = match tokio::time::timeout(ANSWER_TIMEOUT, answer).await {
                Ok(Ok(st)) => st,
                _ => {
                    let why = "the real-time loop did not answer within 500 ms";
                    return Err(Refusal::new(&name, why));
                }
            };
            if let Some(e) = &st.error {
                return Err(Refusal::new(&name, e.to_string()));
            }
            parameters::values(&st.params)
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| to_param(v))
                .ok_or_else(|| Refusal::new(&name, "not a parameter of this node"))
        })
    }
}

/// Client publish on `~/command`: as a WingCommand over DDS (to the sinks, so recorded and
/// echoed on the command channel, then to the loop; its answer on `~/command_status`).
struct Commands {
    controller: Arc<Controller>,
    sinks: Arc<Fanout>,
}

impl CommandListener for Commands {
    fn command(&self, command: &m::WingCommand) -> Result<(), Refusal> {
        let now = wall_ns();
        self.sinks.record(Stream::Command, command, now, now);
        if !self
            .controller
            .submit(Change::Command(command.coefficients()))
            .queued
        {
            return Err(Refusal::new("", "control queue full: command not applied"));
        }
        Ok(())
    }
}

/// `~/reset`, `~/pause`, `~/resume` as WebSocket services: the ROS services' own path.
struct Calls {
    controller: Arc<Controller>,
    telemetry: Arc<Telemetry>,
}

impl ServiceListener for Calls {
    fn call(&self, service: ServiceCall) -> BoxFuture<'static, Result<String, Refusal>> {
        let (controller, telemetry) = (self.controller.clone(), self.telemetry.clone());
        let kind = match service {
            ServiceCall::Reset => Trigger::Reset,
            ServiceCall::Pause => Trigger::Pause,
            ServiceCall::Resume => Trigger::Resume,
        };
        Box::pin(async move {
            requests::trigger(&controller, &telemetry, kind)
                .await
                .map_err(|why| Refusal::new("", why))
        })
    }
}
