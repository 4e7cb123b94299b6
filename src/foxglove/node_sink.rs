//! The live node served: a [`Sink`] of the node's fan-out ([`crate::msgs::sink`]) whose every
//! stream is a server channel under its ROS name, with the recordings' schema texts and the
//! same CDR bytes (encoded once, for every sink). A channel nobody subscribes to is not wanted,
//! so nothing is encoded for it (latched ones excepted: a late subscriber gets their last
//! message). Two streams are read as they pass: `/diagnostics`, whose WARN and ERROR lines
//! become server status messages (withdrawn once OK again), and `~/command_status`, after which
//! the parameters that changed are sent to the clients (a change from ROS, a WingCommand, or
//! another client all answer there). The hardware-in-the-loop streams are served when the node
//! has them; in lockstep every message is logged at the simulated time, like its stamps.

use super::control::{Control, ParamValue, ParameterListener, StatusLevel};
use super::cpu::cpu_seconds;
use super::server::{FoxgloveServer, SERVER_THREAD, ServerConfig};
use super::{Channel, ChannelSpec, FoxgloveError, ServerStats};
use crate::msgs::sink::{Record, Sink, SinkStatus};
use crate::msgs::streams::Stream;
use crate::msgs::{self as m, cdr};
use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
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

/// The time a message is logged at (ns): the simulated time the node has reached, in lockstep.
pub type SimClock = Arc<dyn Fn() -> i64 + Send + Sync>;

/// The running server as a sink of the node's streams.
pub struct NodeSink {
    server: Mutex<Option<FoxgloveServer>>,
    addr: SocketAddr,
    channels: [Option<Arc<Channel>>; Stream::ALL.len()],
    /// None: a message is logged when it was sent (wall clock); else at its own stamp, or
    /// this clock's time for a message without one.
    clock: Option<SimClock>,
    parameters: Option<Arc<dyn ParameterListener>>,
    /// Ids of the status messages raised from /diagnostics and not yet withdrawn.
    raised: Mutex<BTreeSet<String>>,
    /// The parameters as clients were last told them.
    announced: Mutex<Vec<(String, ParamValue)>>,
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

impl NodeSink {
    /// Binds the server (a busy address is an error) and opens one channel per served stream of
    /// `streams`, those of the node at `private`; `control` takes the Parameters panel, client
    /// publish and the services; `clock` (lockstep): messages are logged at simulated time.
    pub fn start(
        config: &ServerConfig,
        private: &str,
        streams: &[Stream],
        clock: Option<SimClock>,
        mut control: Control,
    ) -> Result<Self, FoxgloveError> {
        let serve = |s: Stream| served(s) && streams.contains(&s);
        let mut specs = Vec::new();
        for s in Stream::ALL.into_iter().filter(|s| serve(*s)) {
            specs.push(ChannelSpec::of_type(&s.topic(private), s.type_name())?.latched(latched(s)));
        }
        control.command_topic = Stream::Command.topic(private);
        control.service_prefix = private.to_owned();
        let parameters = control.parameters.clone();
        let mut config = config.clone();
        config.name = format!("flapwing node {private}");
        let server = FoxgloveServer::start(&config, &specs, control, None)?;
        let channels = std::array::from_fn(|i| {
            let s = Stream::ALL[i];
            serve(s)
                .then(|| server.channel(&s.topic(private)).cloned())
                .flatten()
        });
        let announced = parameters
            .as_ref()
            .map(|p| p.parameters())
            .unwrap_or_default();
        Ok(Self {
            addr: server.addr(),
            server: Mutex::new(Some(server)),
            channels,
            clock,
            parameters,
            raised: Mutex::new(BTreeSet::new()),
            announced: Mutex::new(announced),
            started: (Instant::now(), cpu_seconds(SERVER_THREAD)),
        })
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The channel of `s` if a message on it would be used now.
    fn wanted(&self, s: Stream) -> Option<&Channel> {
        self.channels[s.index()].as_deref().filter(|c| c.wanted())
    }

    fn with_server(&self, f: impl FnOnce(&FoxgloveServer)) {
        if let Some(s) = lock(&self.server).as_ref() {
            f(s);
        }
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
                self.with_server(|s| s.publish_status(level, &text, &st.name));
                raised.insert(st.name.clone());
            } else if raised.remove(&st.name) {
                self.with_server(|s| s.remove_status(&st.name));
            }
        }
    }

    /// Tells subscribed clients the parameters that changed since they were last told.
    fn announce_parameters(&self) {
        let Some(p) = &self.parameters else { return };
        let now = p.parameters();
        let mut announced = lock(&self.announced);
        let changed: Vec<(String, ParamValue)> = now
            .iter()
            .filter(|(n, v)| !announced.iter().any(|(a, w)| a == n && w == v))
            .cloned()
            .collect();
        if !changed.is_empty() {
            self.with_server(|s| s.publish_parameters(&changed));
            *announced = now;
        }
    }

    pub fn report(&self) -> LiveReport {
        let (t0, (p0, s0)) = self.started;
        let (p1, s1) = cpu_seconds(SERVER_THREAD);
        let since = |a: Option<f64>, b: Option<f64>| Some(b? - a?);
        let stats = lock(&self.server)
            .as_ref()
            .map(|s| s.stats())
            .unwrap_or_default();
        LiveReport {
            addr: self.addr,
            stats,
            sent: self.channels.iter().flatten().map(|c| c.counts().0).sum(),
            seconds: t0.elapsed().as_secs_f64(),
            cpu_process_s: since(p0, p1),
            // A worker that had not named itself yet at the start had used next to nothing.
            cpu_server_thread_s: since(s0.or(Some(0.0)), s1),
        }
    }

    /// Closes every connection (clients get up to a second for what is queued); the report
    /// of what it did until then.
    pub fn stop(&self) -> LiveReport {
        let report = self.report();
        if let Some(s) = lock(&self.server).take() {
            s.stop();
        }
        report
    }
}

impl Sink for NodeSink {
    fn name(&self) -> &str {
        "foxglove"
    }

    fn wants(&self, stream: Stream) -> bool {
        matches!(stream, Stream::Diagnostics | Stream::CommandStatus)
            || self.wanted(stream).is_some()
    }

    fn offer(&self, r: &Record) -> bool {
        if let Some(ch) = self.wanted(r.stream) {
            // In lockstep a message is logged at the simulated time it is about; the clock
            // has moved on by the time the publisher thread hands it over.
            let t = match &self.clock {
                None => r.publish_ns,
                Some(c) => r.stream.stamp_ns(&r.data).unwrap_or_else(|| c()),
            };
            ch.publish_cdr(&r.data, t.max(0) as u64);
        }
        match r.stream {
            Stream::Diagnostics => match cdr::decode::<m::DiagnosticArray>(&r.data) {
                Ok(d) => self.diagnostics(&d.status),
                Err(e) => log::warn!("/diagnostics not read for Foxglove's status: {e}"),
            },
            Stream::CommandStatus => self.announce_parameters(),
            _ => {}
        }
        true
    }

    fn status(&self) -> Option<SinkStatus> {
        // Not stats(): it folds away the clients that left, which the exit summary lists.
        let (now, connections) = lock(&self.server).as_ref()?.connection_counts();
        Some(SinkStatus {
            level: m::DiagnosticStatus::OK,
            message: format!("serving ws://{}: {now} client(s)", self.addr),
            values: vec![
                ("clients", now.to_string()),
                ("connections", connections.to_string()),
            ],
        })
    }
}
