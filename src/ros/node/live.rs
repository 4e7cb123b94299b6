//! `node --foxglove`: the node served to Foxglove over its WebSocket protocol, beside DDS.
//! The server ([`crate::foxglove`]) offers every stream the node publishes, and the commands it
//! receives, under its ROS name with the recordings' schema texts and CDR bytes; the Parameters
//! panel, client publish and the services reach the loop through the same [`ParamCallbacks`],
//! [`Controller`] and [`Services`] as the ROS side, so every answer also goes to
//! `~/command_status`; /diagnostics' WARN and ERROR lines become server status messages.

use super::parameters::ParamCallbacks;
use super::publishing::deliver;
use super::services::{ANSWER_TIMEOUT, Services, Trigger};
use super::wall_ns;
use crate::bag::writer::cdr_bytes;
use crate::config::parameters::{self, Value};
use crate::foxglove::cpu::cpu_seconds;
use crate::foxglove::{
    Channel, ChannelSpec, CommandListener, Control, FoxgloveServer, ParamValue, ParameterListener,
    Refusal, SERVER_THREAD, ServerConfig, ServerStats, ServiceCall, ServiceListener, StatusLevel,
};
use crate::model::WingParameters;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::control::{Change, Controller, Submitted};
use crate::ros::RosError;
use crate::ros::tap::Tap;
use futures::future::BoxFuture;
use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::Instant;

/// The streams served: all but the parameter events (the Parameters panel shows those).
fn served(s: Stream) -> bool {
    s != Stream::ParameterEvents
}

/// Kept for late subscribers, as a transient-local ROS topic keeps them: the rare ones (the
/// planform marker, the last command status). The wingbeats come again within a wingbeat.
fn latched(s: Stream) -> bool {
    matches!(s, Stream::Marker | Stream::CommandStatus)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// What the node's front ends share with the Foxglove server's listeners.
pub(super) struct Front {
    pub callbacks: Arc<ParamCallbacks>,
    pub controller: Arc<Controller>,
    pub services: Arc<Services>,
    pub tap: Option<Tap>,
    pub commands_dropped: Arc<AtomicU64>,
}

/// The running server and its channel per stream.
pub(super) struct Live {
    server: FoxgloveServer,
    channels: [Option<Arc<Channel>>; Stream::ALL.len()],
    /// Ids of the status messages raised from /diagnostics and not yet withdrawn.
    raised: Mutex<BTreeSet<String>>,
    /// The parameters as clients were last told them.
    announced: Mutex<Vec<(&'static str, Value)>>,
    /// When it started, and the CPU seconds of the process and of the server's thread then.
    started: (Instant, (Option<f64>, Option<f64>)),
}

/// What the server did, for the node's exit summary.
#[derive(Debug, Clone)]
pub struct LiveReport {
    pub addr: SocketAddr,
    pub stats: ServerStats,
    /// Messages handed to at least one client, all channels.
    pub sent: u64,
    pub seconds: f64,
    /// CPU seconds since the start: the whole process, and the server's thread (Linux).
    pub cpu_process_s: Option<f64>,
    pub cpu_server_thread_s: Option<f64>,
}

impl Live {
    /// Binds the server and opens one channel per served stream of the node at `private`.
    pub fn start(
        config: &ServerConfig,
        private: &str,
        front: Front,
        initial: &WingParameters,
    ) -> Result<Self, RosError> {
        let mut specs = Vec::new();
        for s in Stream::ALL.into_iter().filter(|s| served(*s)) {
            specs.push(ChannelSpec::of_type(&s.topic(private), s.type_name())?.latched(latched(s)));
        }
        let echo = Arc::new(OnceLock::new());
        let control = Control {
            parameters: Some(Arc::new(Panel {
                callbacks: front.callbacks,
                controller: front.controller.clone(),
            })),
            commands: Some(Arc::new(Commands {
                controller: front.controller,
                tap: front.tap,
                echo: echo.clone(),
                dropped: front.commands_dropped,
            })),
            services: Some(Arc::new(Calls(front.services))),
            command_topic: Stream::Command.topic(private),
            service_prefix: private.to_owned(),
        };
        let mut config = config.clone();
        config.name = format!("flapwing node {private}");
        let server = FoxgloveServer::start(&config, &specs, control, None)?;
        let channels = std::array::from_fn(|i| {
            let s = Stream::ALL[i];
            served(s)
                .then(|| server.channel(&s.topic(private)).cloned())
                .flatten()
        });
        let live = Self {
            server,
            channels,
            raised: Mutex::new(BTreeSet::new()),
            announced: Mutex::new(parameters::values(initial)),
            started: (Instant::now(), cpu_seconds(SERVER_THREAD)),
        };
        if let Some(ch) = live.channels[Stream::Command.index()].clone() {
            let _ = echo.set(ch);
        }
        Ok(live)
    }

    pub fn addr(&self) -> SocketAddr {
        self.server.addr()
    }

    /// The channel of `s` if a message on it would be used now (someone subscribes, or it is
    /// latched): otherwise nothing need be encoded for Foxglove.
    pub fn wanted(&self, s: Stream) -> Option<&Channel> {
        self.channels[s.index()].as_deref().filter(|c| c.wanted())
    }

    /// Raises a server status for every /diagnostics line at WARN or above (replacing the
    /// previous one of that line) and withdraws it once the line is OK again.
    pub fn diagnostics(&self, statuses: &[m::DiagnosticStatus]) {
        let mut raised = lock(&self.raised);
        for st in statuses {
            if st.level >= m::DiagnosticStatus::WARN {
                let level = if st.level == m::DiagnosticStatus::WARN {
                    StatusLevel::Warning
                } else {
                    StatusLevel::Error
                };
                let text = format!("{}: {}", st.name, st.message);
                self.server.publish_status(level, &text, &st.name);
                raised.insert(st.name.clone());
            } else if raised.remove(&st.name) {
                self.server.remove_status(&st.name);
            }
        }
    }

    /// Tells subscribed clients the parameters that changed since they were last told (a
    /// change from ROS, a WingCommand, or another client).
    pub fn parameters_in_force(&self, p: &WingParameters) {
        let now = parameters::values(p);
        let mut announced = lock(&self.announced);
        let changed: Vec<(String, ParamValue)> = now
            .iter()
            .filter(|(n, v)| !announced.iter().any(|(a, w)| a == n && w == v))
            .map(|(n, v)| ((*n).to_owned(), to_param(v)))
            .collect();
        if !changed.is_empty() {
            self.server.publish_parameters(&changed);
            *announced = now;
        }
    }

    pub fn report(&self) -> LiveReport {
        let (t0, (p0, s0)) = self.started;
        let (p1, s1) = cpu_seconds(SERVER_THREAD);
        let since = |a: Option<f64>, b: Option<f64>| Some(b? - a?);
        LiveReport {
            addr: self.addr(),
            stats: self.server.stats(),
            sent: self.server.channels().map(|c| c.counts().0).sum(),
            seconds: t0.elapsed().as_secs_f64(),
            cpu_process_s: since(p0, p1),
            // A worker that had not named itself yet at the start had used next to nothing.
            cpu_server_thread_s: since(s0.or(Some(0.0)), s1),
        }
    }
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
    callbacks: Arc<ParamCallbacks>,
    controller: Arc<Controller>,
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
        let submitted = self.callbacks.set(&name, &from_param(value));
        Box::pin(async move {
            let Submitted { answer, .. } = submitted.map_err(|why| Refusal::new(&name, why))?;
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

/// Client publish on `~/command`: as a WingCommand over DDS (recorded, then to the loop; its
/// answer on `~/command_status`), and echoed on the command channel.
struct Commands {
    controller: Arc<Controller>,
    tap: Option<Tap>,
    echo: Arc<OnceLock<Arc<Channel>>>,
    dropped: Arc<AtomicU64>,
}

impl CommandListener for Commands {
    fn command(&self, command: &m::WingCommand) -> Result<(), Refusal> {
        let now = wall_ns();
        let live = self.echo.get().map(|c| &**c).filter(|c| c.wanted());
        if self.tap.is_some() || live.is_some() {
            deliver(
                Stream::Command,
                cdr_bytes(command),
                now,
                now,
                self.tap.as_ref(),
                live,
            );
        }
        if !self
            .controller
            .submit(Change::Command(command.coefficients()))
            .queued
        {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return Err(Refusal::new("", "control queue full: command not applied"));
        }
        Ok(())
    }
}

/// `~/reset`, `~/pause`, `~/resume` as WebSocket services: the ROS services' own handler.
struct Calls(Arc<Services>);

impl ServiceListener for Calls {
    fn call(&self, service: ServiceCall) -> BoxFuture<'static, Result<String, Refusal>> {
        let services = self.0.clone();
        let kind = match service {
            ServiceCall::Reset => Trigger::Reset,
            ServiceCall::Pause => Trigger::Pause,
            ServiceCall::Resume => Trigger::Resume,
        };
        Box::pin(async move {
            let r = services.handle(kind).await;
            services.served.fetch_add(1, Ordering::Relaxed);
            if r.success {
                Ok(r.message)
            } else {
                Err(Refusal::new("", r.message))
            }
        })
    }
}
