//! What the server asks of the program behind it: listener traits for parameters, client
//! publish and services. The server decodes and routes; the program validates and applies
//! through its own control path (the node: the same path as its ROS parameters, `~/command` and
//! services, answering on `~/command_status` too) and says yes, or no with a reason that the
//! server passes back to the client that asked.

use crate::msgs::WingCommand;
use futures::future::BoxFuture;
use std::sync::Arc;

/// A change refused, and why (shown to the Foxglove user as is).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    /// The parameter or command field at fault ("" if none in particular).
    pub field: String,
    pub reason: String,
}

impl Refusal {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "{}: {}", self.field, self.reason)
        }
    }
}

/// A parameter value as the WebSocket protocol carries it.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Float(f64),
    Integer(i64),
    Bool(bool),
    Text(String),
    /// No value: what a JSON client sends for a number JSON cannot hold (NaN, ±inf), or to unset.
    Unset,
}

impl ParamValue {
    /// The value as a number, if it is one (an integer counts).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Float(x) => Some(*x),
            ParamValue::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }
}

/// The program's parameters: listed for the Parameters panel, set through its validation.
pub trait ParameterListener: Send + Sync {
    /// Every parameter with the value in force.
    fn parameters(&self) -> Vec<(String, ParamValue)>;
    /// Validates `value` for `name` and applies it; resolves to the value in force afterwards,
    /// or why not (the value in force is then unchanged). Awaited on the server's runtime, so
    /// that waiting for the program's answer holds up no other request.
    fn set_parameter(
        &self,
        name: &str,
        value: &ParamValue,
    ) -> BoxFuture<'static, Result<ParamValue, Refusal>>;
}

/// Commands a client publishes on the command topic, decoded from their JSON or CDR form.
pub trait CommandListener: Send + Sync {
    /// Takes the command into the program's control path (its outcome is the program's own
    /// status); Err if it could not even be queued.
    fn command(&self, command: &WingCommand) -> Result<(), Refusal>;
}

/// The node's services (std_srvs/Trigger each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ServiceCall {
    Reset,
    Pause,
    Resume,
}

impl ServiceCall {
    pub const ALL: [ServiceCall; 3] = [ServiceCall::Reset, ServiceCall::Pause, ServiceCall::Resume];

    pub fn name(self) -> &'static str {
        match self {
            ServiceCall::Reset => "reset",
            ServiceCall::Pause => "pause",
            ServiceCall::Resume => "resume",
        }
    }
}

/// Service calls: Ok(message) is Trigger's success with its message, Err its failure.
/// Awaited on the server's runtime, each call in a task of its own.
pub trait ServiceListener: Send + Sync {
    fn call(&self, service: ServiceCall) -> BoxFuture<'static, Result<String, Refusal>>;
}

/// The listeners a server is started with; each part is offered to clients only when present.
#[derive(Clone, Default)]
pub struct Control {
    pub parameters: Option<Arc<dyn ParameterListener>>,
    pub commands: Option<Arc<dyn CommandListener>>,
    pub services: Option<Arc<dyn ServiceListener>>,
    /// The topic client commands are accepted on (`/flapwing/command`).
    pub command_topic: String,
    /// Services are advertised as `{service_prefix}/reset` ... (`/flapwing`).
    pub service_prefix: String,
}

impl std::fmt::Debug for Control {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Control")
            .field("parameters", &self.parameters.is_some())
            .field("commands", &self.commands.is_some())
            .field("services", &self.services.is_some())
            .field("command_topic", &self.command_topic)
            .field("service_prefix", &self.service_prefix)
            .finish()
    }
}

/// The severity of a server status message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusLevel {
    Info,
    Warning,
    Error,
}
