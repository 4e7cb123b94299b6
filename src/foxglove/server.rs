//! The server: the foxglove SDK's WebSocket server on a tokio runtime (its own, or the caller's),
//! bound to 127.0.0.1:8765 unless told otherwise, with one [`Channel`] per stream and the
//! listeners of [`Control`] wired to the protocol's parameters, client publish and services.

use super::FoxgloveError;
use super::channels::{Channel, ChannelSpec};
use super::clients::{Listener, ServerStats};
use super::control::{Control, ParamValue, ServiceCall, ServiceListener, StatusLevel};
use super::parameters::{Parameters, to_parameter};
use crate::bag::writer::cdr_bytes;
use crate::msgs::TriggerResponse;
use foxglove::websocket::service::{Request, Service, ServiceSchema};
use foxglove::websocket::{Capability, Status};
use foxglove::{Context, WebSocketServer, WebSocketServerHandle};
use std::collections::BTreeMap;
use std::net::{SocketAddr, ToSocketAddrs};
use std::sync::{Arc, Mutex};

/// The address Foxglove's "Open connection" proposes.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Name of the server runtime's threads (what `top -H` and /proc show; 15 characters at most).
pub const SERVER_THREAD: &str = "fw-foxglove";

/// How long a stopping server waits for its clients to close.
const STOP_WAIT: std::time::Duration = std::time::Duration::from_secs(1);

/// Per-client queue of data messages: beyond it the oldest are dropped, for that client only.
pub const DEFAULT_QUEUE: usize = 1024;

/// `HOST:PORT` (an IP or a name that resolves; port 0 picks a free one) as a socket address.
pub fn parse_addr(text: &str) -> Result<SocketAddr, FoxgloveError> {
    let bad = |reason: String| FoxgloveError::Address {
        addr: text.to_owned(),
        reason,
    };
    if let Ok(a) = text.parse::<SocketAddr>() {
        return Ok(a);
    }
    if !text.contains(':') {
        return Err(bad("expected HOST:PORT, e.g. 127.0.0.1:8765".into()));
    }
    let mut addrs = text.to_socket_addrs().map_err(|e| bad(e.to_string()))?;
    addrs
        .next()
        .ok_or_else(|| bad("the name resolves to no address".into()))
}

#[derive(Debug, Clone)]
pub struct ServerConfig {
    pub addr: SocketAddr,
    /// Shown by Foxglove as the server's name.
    pub name: String,
    /// Per-client data queue, messages.
    pub queue: usize,
    /// For a recording: its (first, last) log time, ns, which Foxglove shows as the time range.
    pub time_range: Option<(u64, u64)>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            addr: DEFAULT_ADDR.parse().expect("a literal address"),
            name: "flapwing".into(),
            queue: DEFAULT_QUEUE,
            time_range: None,
        }
    }
}

/// A running server; [`FoxgloveServer::stop`] (or dropping it) closes every connection.
pub struct FoxgloveServer {
    /// Ours, unless the caller gave one.
    runtime: Option<tokio::runtime::Runtime>,
    /// Where the server's tasks run (ours or the caller's).
    rt: tokio::runtime::Handle,
    handle: Arc<Mutex<Option<WebSocketServerHandle>>>,
    channels: BTreeMap<String, Arc<Channel>>,
    listener: Arc<Listener>,
    addr: SocketAddr,
    _context: Arc<Context>,
}

impl std::fmt::Debug for FoxgloveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FoxgloveServer")
            .field("addr", &self.addr)
            .field("channels", &self.channels.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// A Trigger answer in the encoding the call came in (`json` or `cdr`).
fn trigger_reply(encoding: &str, success: bool, message: String) -> Result<Vec<u8>, String> {
    let r = TriggerResponse { success, message };
    match encoding {
        "cdr" => cdr_bytes(&r).map_err(|e| e.to_string()),
        _ => serde_json::to_vec(&serde_json::json!({"success": r.success, "message": r.message}))
            .map_err(|e| e.to_string()),
    }
}

fn services(
    listener: &Arc<dyn ServiceListener>,
    prefix: &str,
    counts: &Arc<Listener>,
) -> Vec<Service> {
    ServiceCall::ALL
        .into_iter()
        .map(|call| {
            let (l, counts) = (listener.clone(), counts.clone());
            Service::builder(
                format!("{prefix}/{}", call.name()),
                ServiceSchema::new("std_srvs/srv/Trigger"),
            )
            .async_handler_fn(move |req: Request| {
                let (answer, encoding) = (l.call(call), req.encoding().to_owned());
                let counts = counts.clone();
                async move {
                    let answer = answer.await;
                    counts.count_service_answer(answer.is_ok());
                    match answer {
                        Ok(message) => trigger_reply(&encoding, true, message),
                        Err(refusal) => trigger_reply(&encoding, false, refusal.to_string()),
                    }
                }
            })
        })
        .collect()
}

impl FoxgloveServer {
    /// Binds `config.addr` and serves `channels`; `runtime`: the caller's tokio runtime, or None
    /// for one of the server's own (one worker thread). Call from outside any runtime.
    pub fn start(
        config: &ServerConfig,
        channels: &[ChannelSpec],
        control: Control,
        runtime: Option<tokio::runtime::Handle>,
    ) -> Result<Self, FoxgloveError> {
        let (own, rt) = match runtime {
            Some(h) => (None, h),
            None => {
                let r = tokio::runtime::Builder::new_multi_thread()
                    .worker_threads(1)
                    .thread_name(SERVER_THREAD)
                    .enable_all()
                    .build()
                    .map_err(FoxgloveError::Runtime)?;
                let h = r.handle().clone();
                (Some(r), h)
            }
        };
        let context = Context::new();
        let mut open = BTreeMap::new();
        for spec in channels {
            if open.contains_key(&spec.topic) {
                return Err(FoxgloveError::Channel {
                    topic: spec.topic.clone(),
                    reason: "given twice".into(),
                });
            }
            open.insert(spec.topic.clone(), Arc::new(Channel::open(&context, spec)?));
        }
        let latched = open
            .values()
            .filter(|c| c.latched())
            .map(|c| (c.id(), c.clone()))
            .collect();
        let listener = Arc::new(Listener::new(
            control.commands.clone(),
            control.command_topic.clone(),
            latched,
        ));
        let handle_slot = Arc::new(Mutex::new(None));
        let mut capabilities = Vec::new();
        let mut ws = WebSocketServer::new()
            .name(config.name.clone())
            .bind(config.addr.ip().to_string(), config.addr.port())
            .message_backlog_size(config.queue.max(1))
            .listener(listener.clone())
            .context(&context)
            .tokio_runtime(&rt)
            .supported_encodings(["json", "cdr"]);
        if control.commands.is_some() {
            capabilities.push(Capability::ClientPublish);
        }
        if let Some(p) = &control.parameters {
            ws = ws.parameter_handler(Arc::new(Parameters {
                listener: p.clone(),
                server: handle_slot.clone(),
                runtime: rt.clone(),
            }));
        }
        if let Some(s) = &control.services {
            ws = ws.services(services(s, &control.service_prefix, &listener));
        }
        if let Some((a, b)) = config.time_range {
            ws = ws.playback_time_range(a, b.max(a));
        }
        ws = ws.capabilities(capabilities);
        let handle = rt.block_on(ws.start()).map_err(|e| FoxgloveError::Bind {
            addr: config.addr,
            reason: e.to_string(),
        })?;
        let addr = SocketAddr::new(config.addr.ip(), handle.port());
        if let Ok(mut slot) = handle_slot.lock() {
            *slot = Some(handle);
        }
        Ok(Self {
            runtime: own,
            rt,
            handle: handle_slot,
            channels: open,
            listener,
            addr,
            _context: context,
        })
    }

    /// The address it listens on (the real port if 0 was asked for).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn channel(&self, topic: &str) -> Option<&Arc<Channel>> {
        self.channels.get(topic)
    }

    pub fn channels(&self) -> impl Iterator<Item = &Arc<Channel>> {
        self.channels.values()
    }

    /// Clients connected now and connections since the start (cheap; changes nothing).
    pub fn connection_counts(&self) -> (usize, u64) {
        self.listener.connection_counts()
    }

    /// Clients, subscriptions and what slow clients lost; the clients that left are reported
    /// once, then folded into the total.
    pub fn stats(&self) -> ServerStats {
        self.listener.stats()
    }

    fn with_handle(&self, f: impl FnOnce(&WebSocketServerHandle)) {
        if let Ok(guard) = self.handle.lock()
            && let Some(h) = guard.as_ref()
        {
            f(h);
        }
    }

    /// A status message to every client; `id` names it for [`Self::remove_status`] (and a new
    /// status of the same id replaces it in Foxglove's list).
    pub fn publish_status(&self, level: StatusLevel, message: &str, id: &str) {
        let s = match level {
            StatusLevel::Info => Status::info(message),
            StatusLevel::Warning => Status::warning(message),
            StatusLevel::Error => Status::error(message),
        }
        .with_id(id);
        self.with_handle(|h| h.publish_status(s));
    }

    pub fn remove_status(&self, id: &str) {
        self.with_handle(|h| h.remove_status(vec![id.to_owned()]));
    }

    /// Tells subscribed clients that these parameters changed (a change made elsewhere, e.g.
    /// over ROS).
    pub fn publish_parameters(&self, values: &[(String, ParamValue)]) {
        let ps = values.iter().map(|(n, v)| to_parameter(n, v)).collect();
        self.with_handle(|h| h.publish_parameter_values(ps));
    }

    /// Waits until every client's queue is empty (what was published has been handed to the
    /// sockets), at most `timeout`; false if some queue still held messages (a stuck client).
    pub fn flush(&self, timeout: std::time::Duration) -> bool {
        let end = std::time::Instant::now() + timeout;
        loop {
            if self.listener.queued() == 0 {
                // The last message may still be on its way into the socket.
                std::thread::sleep(std::time::Duration::from_millis(20));
                return true;
            }
            if std::time::Instant::now() >= end {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    /// Closes every connection and waits for the server's tasks to end.
    pub fn stop(self) {
        drop(self);
    }
}

impl Drop for FoxgloveServer {
    fn drop(&mut self) {
        let handle = self.handle.lock().ok().and_then(|mut h| h.take());
        if let Some(h) = handle {
            let shutdown = h.stop();
            // Each client gets its close frame, but one that stopped reading never takes it:
            // past STOP_WAIT the handle is dropped, which aborts the clients' tasks.
            if tokio::runtime::Handle::try_current().is_err() {
                let bounded = async { tokio::time::timeout(STOP_WAIT, shutdown.wait()).await };
                if self.rt.block_on(bounded).is_err() {
                    log::warn!(
                        "Foxglove server: a client did not close within {} s (aborted)",
                        STOP_WAIT.as_secs_f64()
                    );
                }
            }
        }
        if let Some(r) = self.runtime.take() {
            r.shutdown_timeout(std::time::Duration::from_secs(1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses() {
        assert_eq!(parse_addr("127.0.0.1:8765").expect("ip").port(), 8765);
        assert!(parse_addr("[::1]:0").expect("v6").is_ipv6());
        assert!(
            parse_addr("localhost:9000")
                .expect("name")
                .ip()
                .is_loopback()
        );
        for bad in ["8765", "127.0.0.1", "127.0.0.1:99999", "nowhere.invalid:1"] {
            assert!(parse_addr(bad).is_err(), "{bad}");
        }
        assert_eq!(ServerConfig::default().addr.to_string(), DEFAULT_ADDR);
    }
}
