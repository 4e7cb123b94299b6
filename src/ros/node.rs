//! The ROS side of the node. Four threads:
//! - the loop thread ([`super::runtime::Loop`]) owns the engine;
//! - the publisher thread drains the loop's rings and publishes (state, aero, power, /tf,
//!   wingbeat, command status), the marker on change and /diagnostics at 1 Hz;
//! - the ROS thread runs ros2-client's spinner (discovery, parameter services) and the
//!   `~/command` subscription and the `~/reset|pause|resume` services, which push controls into
//!   the loop's control ring;
//! - the calling thread waits for the duration or a stop request, then shuts the others down.

use super::RosError;
use super::convert::{self, Frames};
use super::messages::{self as m, RosMessage};
use super::params;
use super::qos;
use super::runtime::{Control, Loop, LoopConfig, LoopOutputs, Source, Telemetry};
use super::tap::{self, RunInfo, Tap};
use crate::bag::recorder::{RecorderConfig, RecorderReport};
use crate::bag::topics::Stream;
use crate::model::{CoefficientBounds, Coefficients, WingModel, WingParameters};
use crate::realtime::pacing::{LoopStats, Rate};
use crate::realtime::{Engine, EngineConfig};
use futures::FutureExt;
use ros2_client::dds::rustdds::{DomainParticipant, GUID};
use ros2_client::{
    Context, ContextOptions, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, Server,
    ServiceMapping, Subscription,
};
use rtrb::Producer;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Everything the node is started with.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    pub name: String,
    /// "/" or "/a/b".
    pub namespace: String,
    pub domain_id: u16,
    pub params: WingParameters,
    pub engine: EngineConfig,
    pub rate: Rate,
    /// Hz (wall clock).
    pub publish_rate: f64,
    /// Stop after this wall time (None: until `stop`).
    pub duration: Option<Duration>,
    /// Record everything to this MCAP file.
    pub record: Option<RecorderConfig>,
    /// Extra entries for the recording's metadata record (e.g. the command line).
    pub record_extra: Vec<(&'static str, String)>,
}

/// Messages published per stream, indexed by [`Stream::index`] (the received streams stay 0).
#[derive(Debug, Clone, Default)]
pub struct Published {
    /// Publish calls that succeeded.
    pub sent: [u64; Stream::ALL.len()],
    /// Publish calls, successful or not: what a recording must hold.
    pub attempted: [u64; Stream::ALL.len()],
    /// Publish calls that failed (a command status retried later counts once).
    pub errors: u64,
    /// Command statuses whose first write failed and that were queued for a retry.
    pub status_retries: u64,
    /// Command statuses never sent: the retry queue was full, or still waiting at exit.
    pub statuses_unsent: u64,
}

impl Published {
    pub fn sent(&self, s: Stream) -> u64 {
        self.sent[s.index()]
    }
}

/// What the node did, for the exit summary.
#[derive(Debug, Clone)]
pub struct Summary {
    pub wall_seconds: f64,
    pub sim_seconds: f64,
    pub steps: u64,
    /// Wingbeats completed (over all resets).
    pub wingbeats: u64,
    pub divergences: u64,
    pub published: Published,
    pub samples_dropped: u64,
    pub wingbeats_dropped: u64,
    pub statuses_dropped: u64,
    pub commands_dropped: u64,
    /// Requests to ~/reset, ~/pause, ~/resume answered.
    pub service_calls: u64,
    pub rebases: u64,
    /// Free-running ticks cut short to let the publisher catch up (`--rate max`).
    pub backpressure: u64,
    pub ticks: u64,
    pub overruns: u64,
    pub jitter_p50_us: f64,
    pub jitter_p99_us: f64,
    pub jitter_max_us: f64,
    pub recording: Option<Recording>,
}

/// What a recording holds against what the node published and received.
#[derive(Debug, Clone)]
pub struct Recording {
    /// None if the recorder could not start (the reason is in `start_error`).
    pub report: Option<RecorderReport>,
    pub start_error: Option<String>,
    /// (topic, in the file, published or received): equal unless something was lost.
    pub per_topic: Vec<(String, u64, u64)>,
}

impl Recording {
    /// True if every message published or received is in the file.
    pub fn complete(&self) -> bool {
        self.report
            .as_ref()
            .is_some_and(|r| r.error.is_none() && r.lost == 0)
            && self.per_topic.iter().all(|(_, file, sent)| file == sent)
    }
}

/// The fully qualified names of the node's endpoints.
#[derive(Debug, Clone)]
pub struct Endpoints {
    pub node: String,
    pub topics: Vec<String>,
    pub services: Vec<String>,
    pub decimation: u64,
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> RosError + '_ {
    move |e| RosError::Dds(format!("{what}: {e:?}"))
}

/// "/", "ns", "/ns/" → "/", "/ns", "/ns".
fn normalise_namespace(ns: &str) -> String {
    let t = ns.trim_matches('/');
    if t.is_empty() {
        "/".into()
    } else {
        format!("/{t}")
    }
}

/// The private namespace `~` of a node: `<ns>/<name>`.
fn private_ns(ns: &str, name: &str) -> String {
    if ns == "/" {
        format!("/{name}")
    } else {
        format!("{ns}/{name}")
    }
}

fn name(ns: &str, base: &str) -> Result<Name, RosError> {
    Name::new(ns, base).map_err(|e| RosError::Name {
        name: format!("{ns}/{base}"),
        reason: format!("{e:?}"),
    })
}

/// The control ring's producer, shared by the ROS-side callbacks (never by the loop thread).
type Controls = Arc<Mutex<Producer<Control>>>;

fn push_control(controls: &Controls, c: Control) -> bool {
    match controls.lock() {
        Ok(mut p) => p.push(c).is_ok(),
        Err(_) => false,
    }
}

thread_local! {
    /// Set while the main thread copies commanded coefficients into the parameter store: the
    /// store's validator and set action must then not act again (the engine has them already).
    static SYNCING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// State shared by the parameter callbacks.
struct ParamState {
    current: Mutex<WingParameters>,
    /// Coefficients put in force by a WingCommand, to be copied into the parameter store.
    pending_sync: Mutex<Option<crate::model::Coefficients>>,
    bounds: CoefficientBounds,
    ready: AtomicBool,
    controls: Controls,
    rejections: Mutex<mpsc::Sender<m::CommandStatus>>,
    markers: Mutex<mpsc::Sender<WingParameters>>,
    telemetry: Arc<Telemetry>,
    tap: Option<Tap>,
    /// Fully qualified node name (for recorded parameter events).
    node_fqn: String,
}

impl ParamState {
    fn current(&self) -> WingParameters {
        match self.current.lock() {
            Ok(p) => *p,
            Err(p) => *p.into_inner(),
        }
    }

    fn reject(&self, source: Source, field: &str, reason: &str) {
        let p = self.current();
        let st = convert::rejection(
            wall_ns(),
            source,
            field,
            reason,
            Telemetry::get(&self.telemetry.steps),
            p.coefficients,
        );
        if let Ok(tx) = self.rejections.lock() {
            let _ = tx.send(st);
        }
    }

    fn validate(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        if !self.ready.load(Ordering::Acquire) || SYNCING.with(|s| s.get()) {
            return Ok(());
        }
        match params::validate_change(&self.current(), name, value, &self.bounds) {
            Ok(_) => Ok(()),
            Err(e) => {
                let (field, reason) = match &e {
                    RosError::Parameter { name, reason } => (name.clone(), reason.clone()),
                    other => (name.to_owned(), other.to_string()),
                };
                self.reject(Source::Parameter("parameter"), &field, &reason);
                Err(format!("{field}: {reason}"))
            }
        }
    }

    fn apply(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        if !self.ready.load(Ordering::Acquire) || SYNCING.with(|s| s.get()) {
            return Ok(());
        }
        let parameter = params::static_name(name).unwrap_or("parameter");
        let mut cur = match self.current.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        let (next, model) =
            params::validate_change(&cur, name, value, &self.bounds).map_err(|e| e.to_string())?;
        if !push_control(&self.controls, Control::Model { model, parameter }) {
            let reason = "control queue full: change not applied";
            drop(cur);
            self.reject(Source::Parameter(parameter), parameter, reason);
            return Err(reason.into());
        }
        if let Some(tap) = &self.tap {
            // Recorded in the order the loop receives the changes (under the `current` lock).
            let now = wall_ns();
            let ev = convert::parameter_event(now, &self.node_fqn, name, value);
            tap.record(Stream::ParameterEvents, &ev, now, now);
        }
        let morphology_changed = next.chord() != cur.chord()
            || next.morphology.wing_length != cur.morphology.wing_length
            || next.morphology.mean_chord != cur.morphology.mean_chord
            || next.aero.rotation_axis_position != cur.aero.rotation_axis_position;
        *cur = next;
        drop(cur);
        if morphology_changed {
            if let Ok(tx) = self.markers.lock() {
                let _ = tx.send(next);
            }
        }
        Ok(())
    }
}

/// The node's publishers (moved to the publisher thread).
struct Publishers {
    state: Publisher<m::WingState>,
    aero: Publisher<m::WingAero>,
    power: Publisher<m::WingPower>,
    wingbeat: Publisher<m::WingbeatSummary>,
    status: Publisher<m::CommandStatus>,
    tf: Publisher<m::TFMessage>,
    marker: Publisher<m::Marker>,
    diagnostics: Publisher<m::DiagnosticArray>,
}

fn publisher<M: RosMessage>(
    node: &mut Node,
    topic: &Name,
    qos: ros2_client::QosProfile,
) -> Result<Publisher<M>, RosError> {
    let t = node
        .create_topic(topic, M::type_name(), &qos)
        .map_err(dds("create topic"))?;
    node.create_publisher(&t, Some(qos))
        .map_err(dds("create publisher"))
}

/// Publishes `msg` on `stream` and, when recording, hands it to the recorder with the times it
/// was sent and came back from DDS; true if the write succeeded.
fn send<M: serde::Serialize>(
    p: &Publisher<M>,
    stream: Stream,
    msg: M,
    tap: Option<&Tap>,
    published: &mut Published,
) -> bool {
    published.attempted[stream.index()] += 1;
    let t_pub = wall_ns();
    let encoded = tap.map(|_| crate::bag::writer::cdr_bytes(&msg));
    let ok = p.publish(msg).is_ok();
    if ok {
        published.sent[stream.index()] += 1;
    } else {
        published.errors += 1;
    }
    if let (Some(tap), Some(data)) = (tap, encoded) {
        tap.record_encoded(stream, data, t_pub, wall_ns());
    }
    ok
}

/// At most this many command statuses wait for a retry; beyond it new ones are dropped (counted).
const MAX_PENDING_STATUSES: usize = 10_000;

/// A command status: like [`send`], but a failed write is kept and sent again later, in order
/// (a lagging or vanished reliable reader must not leave a command unanswered). Recorded once,
/// at the first attempt.
fn send_status(
    p: &Publisher<m::CommandStatus>,
    msg: m::CommandStatus,
    tap: Option<&Tap>,
    published: &mut Published,
    pending: &mut VecDeque<m::CommandStatus>,
) {
    let stream = Stream::CommandStatus;
    if pending.is_empty() {
        if !send(p, stream, msg.clone(), tap, published) {
            published.status_retries += 1;
            pending.push_back(msg);
        }
        return;
    }
    // Behind older waiting statuses: queued, not written (recorded now, when it was made).
    published.attempted[stream.index()] += 1;
    if let Some(tap) = tap {
        let now = wall_ns();
        tap.record(stream, &msg, now, now);
    }
    if pending.len() < MAX_PENDING_STATUSES {
        pending.push_back(msg);
    } else {
        published.statuses_unsent += 1;
    }
}

/// Sends the waiting statuses, oldest first, until one fails; true if any went out.
fn retry_statuses(
    p: &Publisher<m::CommandStatus>,
    pending: &mut VecDeque<m::CommandStatus>,
    published: &mut Published,
) -> bool {
    let mut any = false;
    while let Some(msg) = pending.front() {
        if p.publish(msg.clone()).is_err() {
            break;
        }
        pending.pop_front();
        published.sent[Stream::CommandStatus.index()] += 1;
        any = true;
    }
    any
}

/// The publisher thread's state.
struct PublisherSide {
    pubs: Publishers,
    outputs: LoopOutputs,
    rejections: mpsc::Receiver<m::CommandStatus>,
    markers: mpsc::Receiver<WingParameters>,
    frames: Frames,
    node_name: String,
    telemetry: Arc<Telemetry>,
    params: Arc<ParamState>,
    published: Published,
    tap: Option<Tap>,
    /// Why the recorder did not start, if it was asked to and failed.
    record_error: Option<String>,
    /// Command statuses whose write failed, sent again in order before any newer one.
    pending_statuses: VecDeque<m::CommandStatus>,
    /// The scene, when recording.
    scene: Option<super::scene_tap::SceneTap>,
}

/// Wingbeats fitted and published per [`PublisherSide::drain`] (free-running, about a
/// millisecond's worth).
const WINGBEATS_PER_DRAIN: usize = 32;

impl PublisherSide {
    fn drain(&mut self) -> bool {
        let mut any = retry_statuses(
            &self.pubs.status,
            &mut self.pending_statuses,
            &mut self.published,
        );
        let p = &mut self.published;
        let tap = self.tap.as_ref();
        // Command statuses first: few, and what a controller waits for. Free-running, the
        // wingbeats below (each fitted here) can take most of a millisecond.
        while let Ok(st) = self.outputs.statuses.pop() {
            any = true;
            if st.error.is_none() && st.source == Source::Command {
                // Later parameter changes build on the coefficients a command put in force.
                if let Ok(mut cur) = self.params.current.lock() {
                    cur.coefficients = st.coefficients;
                }
                if let Ok(mut p) = self.params.pending_sync.lock() {
                    *p = Some(st.coefficients);
                }
            }
            let msg = convert::command_status(&st);
            send_status(&self.pubs.status, msg, tap, p, &mut self.pending_statuses);
        }
        while let Ok(msg) = self.rejections.try_recv() {
            any = true;
            send_status(&self.pubs.status, msg, tap, p, &mut self.pending_statuses);
        }
        while let Ok(s) = self.outputs.samples.pop() {
            any = true;
            let f = &self.frames;
            let (v, ns) = (&s.value, s.stamp_ns);
            send(
                &self.pubs.state,
                Stream::State,
                convert::wing_state(v, ns, f),
                tap,
                p,
            );
            send(
                &self.pubs.aero,
                Stream::Aero,
                convert::wing_aero(v, ns, f),
                tap,
                p,
            );
            send(
                &self.pubs.power,
                Stream::Power,
                convert::wing_power(v, ns, f),
                tap,
                p,
            );
            send(
                &self.pubs.tf,
                Stream::Tf,
                convert::transform(v, ns, f),
                tap,
                p,
            );
            if let (Some(sc), Some(tap)) = (self.scene.as_mut(), tap) {
                if let Some(u) = sc.on_sample(v, ns) {
                    p.attempted[Stream::Scene.index()] += 1;
                    p.sent[Stream::Scene.index()] += 1;
                    tap.record(Stream::Scene, &u, ns, wall_ns());
                }
            }
        }
        // At most WINGBEATS_PER_DRAIN, so that a status is never queued behind a long run of
        // them (the caller drains again at once while there is work).
        for _ in 0..WINGBEATS_PER_DRAIN {
            let Some(w) = self.outputs.wingbeats.pop() else {
                break;
            };
            any = true;
            if let Some(sc) = self.scene.as_mut() {
                sc.on_wingbeat(self.outputs.wingbeats.last_angles());
            }
            let msg = convert::wingbeat(&w.value, w.stamp_ns, &self.frames);
            send(&self.pubs.wingbeat, Stream::Wingbeat, msg, tap, p);
        }
        let mut latest = None;
        while let Ok(params) = self.markers.try_recv() {
            latest = Some(params);
        }
        if let Some(params) = latest {
            any = true;
            self.publish_marker(&params);
        }
        any
    }

    fn publish_marker(&mut self, params: &WingParameters) {
        if let Some(sc) = self.scene.as_mut() {
            sc.on_parameters(params);
        }
        let mk = convert::planform(params, wall_ns(), &self.frames);
        let p = &mut self.published;
        send(&self.pubs.marker, Stream::Marker, mk, self.tap.as_ref(), p);
    }

    /// The recorder's line on /diagnostics: OK, WARN when the writer falls behind (more than
    /// one second of messages queued), ERROR after a write error or if it could not start.
    fn recorder_status(&self) -> m::DiagnosticStatus {
        let kv = |k: &str, v: String| m::KeyValue {
            key: k.into(),
            value: v,
        };
        let name = format!("{}: recorder", self.node_name);
        let Some(tap) = &self.tap else {
            let (level, message) = match &self.record_error {
                Some(e) => (m::DiagnosticStatus::ERROR, format!("not recording: {e}")),
                None => (m::DiagnosticStatus::OK, "not recording".to_string()),
            };
            return m::DiagnosticStatus {
                level,
                name,
                message,
                hardware_id: self.node_name.clone(),
                values: Vec::new(),
            };
        };
        let h = tap.handle();
        let backlog = h.backlog();
        let (level, message) = match h.error() {
            Some(e) => (m::DiagnosticStatus::ERROR, e),
            None if backlog > 20_000 => (
                m::DiagnosticStatus::WARN,
                format!("writer behind: {backlog} messages queued"),
            ),
            None => (m::DiagnosticStatus::OK, "recording".to_string()),
        };
        m::DiagnosticStatus {
            level,
            name,
            message,
            hardware_id: self.node_name.clone(),
            values: vec![
                kv("written", h.written().to_string()),
                kv("backlog", backlog.to_string()),
                kv("lost", h.lost().to_string()),
            ],
        }
    }

    fn diagnostics(&mut self, window: &mut DiagWindow) {
        let t = &self.telemetry;
        let now = Instant::now();
        let dt = (now - window.at).as_secs_f64().max(1e-9);
        let ticks = Telemetry::get(&t.ticks);
        let steps = Telemetry::get(&t.steps);
        let overruns = Telemetry::get(&t.overruns);
        let divergences = Telemetry::get(&t.divergences);
        let sim = t.sim_seconds();
        let dropped = Telemetry::get(&t.samples_dropped)
            + Telemetry::get(&t.wingbeats_dropped)
            + Telemetry::get(&t.statuses_dropped);
        let loop_rate = (ticks - window.ticks) as f64 / dt;
        let step_rate = (steps - window.steps) as f64 / dt;
        let rtf = (sim - window.sim) / dt;
        let new_div = divergences - window.divergences;
        let new_over = overruns - window.overruns;
        let new_drop = dropped - window.dropped;
        let (p50, p99, max) = t.jitter_us();
        let paused = t.paused.load(Ordering::Relaxed);
        let kv = |k: &str, v: String| m::KeyValue {
            key: k.into(),
            value: v,
        };
        let loop_level =
            if new_drop > 0 || (ticks > window.ticks && new_over * 20 > ticks - window.ticks) {
                m::DiagnosticStatus::WARN
            } else {
                m::DiagnosticStatus::OK
            };
        let (solver_level, solver_msg) = match new_div {
            0 => (m::DiagnosticStatus::OK, "OK".to_string()),
            1..=2 => (
                m::DiagnosticStatus::WARN,
                format!("WARN: {new_div} divergence(s) in the last second (reset to rest)"),
            ),
            _ => (
                m::DiagnosticStatus::ERROR,
                format!(
                    "ERROR: {new_div} divergences in the last second (reset to rest each time)"
                ),
            ),
        };
        let c: Coefficients = self.params.current().coefficients;
        let msg = m::DiagnosticArray {
            header: convert::header(wall_ns(), ""),
            status: vec![
                m::DiagnosticStatus {
                    level: loop_level,
                    name: format!("{}: real-time loop", self.node_name),
                    message: if paused {
                        "paused".into()
                    } else {
                        format!("{loop_rate:.0} Hz, RTF {rtf:.3}")
                    },
                    hardware_id: self.node_name.clone(),
                    values: vec![
                        kv("loop_rate_hz", format!("{loop_rate:.1}")),
                        kv("step_rate_hz", format!("{step_rate:.1}")),
                        kv("real_time_factor", format!("{rtf:.4}")),
                        kv("jitter_p50_us", format!("{p50:.0}")),
                        kv("jitter_p99_us", format!("{p99:.0}")),
                        kv("jitter_max_us", format!("{max:.0}")),
                        kv("overruns", overruns.to_string()),
                        kv("ticks", ticks.to_string()),
                        kv("steps", steps.to_string()),
                        kv("wingbeats", Telemetry::get(&t.wingbeats).to_string()),
                        kv(
                            "samples_dropped",
                            Telemetry::get(&t.samples_dropped).to_string(),
                        ),
                        kv(
                            "wingbeats_dropped",
                            Telemetry::get(&t.wingbeats_dropped).to_string(),
                        ),
                        kv(
                            "statuses_dropped",
                            Telemetry::get(&t.statuses_dropped).to_string(),
                        ),
                        kv("backlog_skips", Telemetry::get(&t.rebases).to_string()),
                        kv(
                            "backpressure_ticks",
                            Telemetry::get(&t.backpressure).to_string(),
                        ),
                        kv("paused", paused.to_string()),
                    ],
                },
                self.recorder_status(),
                m::DiagnosticStatus {
                    level: solver_level,
                    name: format!("{}: solver", self.node_name),
                    message: solver_msg,
                    hardware_id: self.node_name.clone(),
                    values: vec![
                        kv("divergences", divergences.to_string()),
                        kv("k_phi", c.k_phi.to_string()),
                        kv("k_theta", c.k_theta.to_string()),
                        kv("k_psi", c.k_psi.to_string()),
                        kv("m_max", c.m_max.to_string()),
                    ],
                },
            ],
        };
        let p = &mut self.published;
        send(
            &self.pubs.diagnostics,
            Stream::Diagnostics,
            msg,
            self.tap.as_ref(),
            p,
        );
        *window = DiagWindow {
            at: now,
            ticks,
            steps,
            overruns,
            divergences,
            sim,
            dropped,
        };
    }

    fn run(mut self, done: Arc<AtomicBool>, initial: WingParameters) -> Published {
        self.publish_marker(&initial);
        let mut window = DiagWindow {
            at: Instant::now(),
            ticks: 0,
            steps: 0,
            overruns: 0,
            divergences: 0,
            sim: 0.0,
            dropped: 0,
        };
        let mut grace: Option<Instant> = None;
        loop {
            let finishing = done.load(Ordering::Acquire);
            let any = self.drain();
            if window.at.elapsed() >= Duration::from_secs(1) {
                self.diagnostics(&mut window);
            }
            if finishing && !any {
                // Waiting statuses get up to a second more before the node stops.
                let deadline =
                    *grace.get_or_insert_with(|| Instant::now() + Duration::from_secs(1));
                if self.pending_statuses.is_empty() || Instant::now() >= deadline {
                    break;
                }
            }
            if !any {
                std::thread::sleep(Duration::from_micros(500));
            }
        }
        self.published.statuses_unsent += self.pending_statuses.len() as u64;
        self.published
    }
}

struct DiagWindow {
    at: Instant,
    ticks: u64,
    steps: u64,
    overruns: u64,
    divergences: u64,
    sim: f64,
    dropped: u64,
}

#[derive(Debug, Clone, Copy)]
enum Trigger {
    Reset,
    Pause,
    Resume,
}

/// Shared by the service handlers.
struct ServiceState {
    controls: Controls,
    telemetry: Arc<Telemetry>,
    tickets: AtomicU64,
    /// Requests answered.
    served: AtomicU64,
}

impl ServiceState {
    fn handle(&self, kind: Trigger) -> m::TriggerResponse {
        let paused = self.telemetry.paused.load(Ordering::Relaxed);
        let fail = |message: &str| m::TriggerResponse {
            success: false,
            message: message.into(),
        };
        match kind {
            Trigger::Pause if paused => return fail("already paused"),
            Trigger::Resume if !paused => return fail("not paused"),
            _ => {}
        }
        if !self.telemetry.running.load(Ordering::Relaxed) {
            return fail("the real-time loop is not running");
        }
        let ticket = self.tickets.fetch_add(1, Ordering::Relaxed) + 1;
        let c = match kind {
            Trigger::Reset => Control::Reset { ticket },
            Trigger::Pause => Control::Pause { ticket },
            Trigger::Resume => Control::Resume { ticket },
        };
        if !push_control(&self.controls, c) {
            return fail("control queue full");
        }
        let t0 = Instant::now();
        while self.telemetry.acked_ticket.load(Ordering::Acquire) < ticket {
            if t0.elapsed() > Duration::from_millis(500) {
                return fail("the real-time loop did not answer within 500 ms");
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        let step = Telemetry::get(&self.telemetry.steps);
        let what = match kind {
            Trigger::Reset => "reset to rest",
            Trigger::Pause => "paused",
            Trigger::Resume => "resumed",
        };
        m::TriggerResponse {
            success: true,
            message: format!("{what} at step {step}"),
        }
    }
}

/// Waits (bounded) until the participant has discovered the requester's reply reader on
/// `topic`: ros2-client answers at once, and a reply written before its reply writer has matched a
/// freshly created rclpy client's reader is lost (rclpy's `wait_for_service` only sees the
/// request side). A few milliseconds after discovery the local writer has matched it too.
fn wait_for_reply_reader(dp: &DomainParticipant, topic: &str, requester: GUID, timeout: Duration) {
    let t0 = Instant::now();
    loop {
        let found = dp.discovered_readers().iter().any(|r| {
            r.reader_proxy.remote_reader_guid.prefix == requester.prefix
                && r.subscription_topic_data.topic_name() == topic
        });
        if found {
            std::thread::sleep(Duration::from_millis(5));
            return;
        }
        if t0.elapsed() > timeout {
            return;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

async fn serve(
    server: Server<m::TriggerRequest, m::TriggerResponse>,
    kind: Trigger,
    st: Arc<ServiceState>,
    dp: DomainParticipant,
    reply_topic: String,
) {
    loop {
        match server.async_receive_request().await {
            Ok((id, _req)) => {
                let resp = st.handle(kind);
                st.served.fetch_add(1, Ordering::Relaxed);
                let requester = GUID::from(id.writer_gid);
                wait_for_reply_reader(&dp, &reply_topic, requester, Duration::from_secs(1));
                if let Err(e) = server.async_send_response(id, resp).await {
                    eprintln!("flapwing node: {kind:?} response not sent: {e:?}");
                }
            }
            Err(e) => eprintln!("flapwing node: bad {kind:?} request: {e:?}"),
        }
    }
}

async fn commands(
    sub: Subscription<m::WingCommand>,
    controls: Controls,
    params: Arc<ParamState>,
    dropped: Arc<AtomicU64>,
) {
    loop {
        match sub.async_take().await {
            Ok((cmd, info)) => {
                if let Some(tap) = &params.tap {
                    let now = wall_ns();
                    let sent = info.source_timestamp().map(|t| t.to_nanos()).unwrap_or(now);
                    tap.record(Stream::Command, &cmd, sent, now);
                }
                if !push_control(&controls, Control::Coefficients(cmd.coefficients())) {
                    dropped.fetch_add(1, Ordering::Relaxed);
                    params.reject(
                        Source::Command,
                        "",
                        "control queue full: command not applied",
                    );
                }
            }
            Err(e) => eprintln!("flapwing node: bad WingCommand: {e:?}"),
        }
    }
}

/// Builds the node, runs it until `duration` or `stop`, and shuts it down cleanly.
/// `on_start` is called once everything is up.
pub fn run(
    config: NodeConfig,
    stop: &AtomicBool,
    on_start: impl FnOnce(&Endpoints),
) -> Result<Summary, RosError> {
    let bounds = config.engine.bounds;
    config.params.coefficients.validate_within(&bounds)?;
    let model = WingModel::new(config.params)?;
    let engine = Engine::new(model, config.engine);
    let ns = normalise_namespace(&config.namespace);
    let node_name = config.name.clone();
    let frames = Frames::new(&node_name);
    let private = private_ns(&ns, &node_name);

    let telemetry = Arc::new(Telemetry::default());
    let loop_stop = Arc::new(AtomicBool::new(false));
    let loop_config = LoopConfig::new(config.rate, config.publish_rate);
    let (rt_loop, ctl, outputs) =
        Loop::new(engine, loop_config, telemetry.clone(), loop_stop.clone());
    let decimation = rt_loop.decimation();
    let controls: Controls = Arc::new(Mutex::new(ctl));
    let (rej_tx, rej_rx) = mpsc::channel();
    let (mk_tx, mk_rx) = mpsc::channel();
    // ---- the recorder, before anything is published -----------------------------------------
    let (recorder, tap, record_error) = match &config.record {
        None => (None, None, None),
        Some(rc) => {
            let mut extra: Vec<(&'static str, String)> = vec![
                ("rate", format!("{:?}", config.rate)),
                ("publish_rate_hz", config.publish_rate.to_string()),
                ("decimation", decimation.to_string()),
                ("started_at_ns", wall_ns().to_string()),
                (
                    "flush_interval_ms",
                    rc.flush_interval.as_millis().to_string(),
                ),
            ];
            extra.extend(config.record_extra.iter().cloned());
            let info = RunInfo {
                source: "node",
                node: &private,
                params: &config.params,
                engine: Some(&config.engine),
                extra,
            };
            match tap::start(rc.clone(), &private, tap::run_metadata(&info)) {
                Ok((r, t)) => (Some(r), Some(t), None),
                Err(e) => {
                    eprintln!(
                        "flapwing node: error: cannot record: {e}; the node runs without recording"
                    );
                    (None, None, Some(e.to_string()))
                }
            }
        }
    };

    let pstate = Arc::new(ParamState {
        current: Mutex::new(config.params),
        pending_sync: Mutex::new(None),
        bounds,
        ready: AtomicBool::new(false),
        controls: controls.clone(),
        rejections: Mutex::new(rej_tx),
        markers: Mutex::new(mk_tx),
        telemetry: telemetry.clone(),
        tap: tap.clone(),
        node_fqn: private.clone(),
    });

    // ---- the ROS node -----------------------------------------------------------------
    let context = Context::with_options(ContextOptions::new().domain_id(config.domain_id))
        .map_err(dds("create participant"))?;
    let node_name_ros = NodeName::new(&ns, &node_name).map_err(|e| RosError::Name {
        name: format!("{ns}/{node_name}"),
        reason: format!("{e:?}"),
    })?;
    let mut options = NodeOptions::new().enable_rosout(true);
    for (n, v) in params::values(&config.params) {
        options = options.declare_parameter(n, v);
    }
    let (pv, pa) = (pstate.clone(), pstate.clone());
    options = options
        .parameter_validator(Box::new(move |n, v| pv.validate(n, v)))
        .parameter_set_action(Box::new(move |n, v| pa.apply(n, v)));
    let mut node = context
        .new_node(node_name_ros, options)
        .map_err(dds("create node"))?;

    let t = |base: &str| name(&private, base);
    let pubs = Publishers {
        state: publisher(&mut node, &t("state")?, qos::sensor_data())?,
        aero: publisher(&mut node, &t("aero")?, qos::sensor_data())?,
        power: publisher(&mut node, &t("power")?, qos::sensor_data())?,
        wingbeat: publisher(&mut node, &t("wingbeat")?, qos::latched_events())?,
        status: publisher(&mut node, &t("command_status")?, qos::latched_events())?,
        tf: publisher(&mut node, &name("/", "tf")?, qos::tf())?,
        marker: publisher(&mut node, &t("marker")?, qos::marker())?,
        diagnostics: publisher(&mut node, &name("/", "diagnostics")?, qos::diagnostics())?,
    };
    let cmd_topic = node
        .create_topic(&t("command")?, m::WingCommand::type_name(), &qos::command())
        .map_err(dds("create topic"))?;
    let cmd_sub: Subscription<m::WingCommand> = node
        .create_subscription(&cmd_topic, Some(qos::command()))
        .map_err(dds("create subscription"))?;
    let mut server =
        |base: &str| -> Result<Server<m::TriggerRequest, m::TriggerResponse>, RosError> {
            node.create_server(
                ServiceMapping::Enhanced,
                &name(&private, base)?,
                &m::trigger_type(),
                qos::services(),
                qos::services(),
            )
            .map_err(dds("create service"))
        };
    let reset_srv = server("reset")?;
    let pause_srv = server("pause")?;
    let resume_srv = server("resume")?;
    let spinner = node.spinner().map_err(dds("create spinner"))?;

    let endpoints = Endpoints {
        node: node.fully_qualified_name(),
        topics: [
            "state",
            "aero",
            "power",
            "wingbeat",
            "command_status",
            "marker",
            "command",
        ]
        .iter()
        .map(|b| format!("{private}/{b}"))
        .chain(["/tf".to_string(), "/diagnostics".to_string()])
        .collect(),
        services: ["reset", "pause", "resume"]
            .iter()
            .map(|b| format!("{private}/{b}"))
            .collect(),
        decimation,
    };

    // ---- threads ------------------------------------------------------------------------
    let loop_thread = std::thread::Builder::new()
        .name("flapwing-rt".into())
        .spawn(move || rt_loop.run())
        .map_err(|e| RosError::Thread(format!("flapwing-rt: {e}")))?;

    let pub_done = Arc::new(AtomicBool::new(false));
    let side = PublisherSide {
        pubs,
        outputs,
        rejections: rej_rx,
        markers: mk_rx,
        frames,
        node_name: node_name.clone(),
        telemetry: telemetry.clone(),
        params: pstate.clone(),
        published: Published::default(),
        tap: tap.clone(),
        record_error: record_error.clone(),
        pending_statuses: VecDeque::new(),
        scene: tap.as_ref().map(|_| {
            super::scene_tap::SceneTap::new(
                &config.params,
                Frames::new(&config.name),
                config.publish_rate,
            )
        }),
    };
    let (done2, initial) = (pub_done.clone(), config.params);
    let pub_thread = std::thread::Builder::new()
        .name("flapwing-pub".into())
        .spawn(move || side.run(done2, initial))
        .map_err(|e| RosError::Thread(format!("flapwing-pub: {e}")))?;

    let commands_dropped = Arc::new(AtomicU64::new(0));
    let sstate = Arc::new(ServiceState {
        controls: controls.clone(),
        telemetry: telemetry.clone(),
        tickets: AtomicU64::new(0),
        served: AtomicU64::new(0),
    });
    let (ros_stop_tx, ros_stop_rx) = futures::channel::oneshot::channel::<()>();
    let (cd, ps, ss) = (commands_dropped.clone(), pstate.clone(), sstate.clone());
    let dp = context.domain_participant();
    let reply = |base: &str| format!("rr{private}/{base}Reply");
    let (reset_reply, pause_reply, resume_reply) =
        (reply("reset"), reply("pause"), reply("resume"));
    let ros_thread = std::thread::Builder::new()
        .name("flapwing-ros".into())
        .spawn(move || {
            futures::executor::block_on(async move {
                let spin = spinner.spin().fuse();
                let cmd = commands(cmd_sub, controls, ps, cd).fuse();
                let reset =
                    serve(reset_srv, Trigger::Reset, sstate.clone(), dp.clone(), reset_reply).fuse();
                let pause =
                    serve(pause_srv, Trigger::Pause, sstate.clone(), dp.clone(), pause_reply).fuse();
                let resume = serve(resume_srv, Trigger::Resume, sstate, dp, resume_reply).fuse();
                let stop = ros_stop_rx.fuse();
                futures::pin_mut!(spin, cmd, reset, pause, resume, stop);
                futures::select! {
                    r = spin => if let Err(e) = r { eprintln!("flapwing node: spinner stopped: {e:?}") },
                    _ = cmd => {},
                    _ = reset => {},
                    _ = pause => {},
                    _ = resume => {},
                    _ = stop => {},
                }
            })
        })
        .map_err(|e| RosError::Thread(format!("flapwing-ros: {e}")))?;

    pstate.ready.store(true, Ordering::Release);
    on_start(&endpoints);

    // ---- wait -----------------------------------------------------------------------------
    let started = Instant::now();
    loop {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        if config.duration.is_some_and(|d| started.elapsed() >= d) {
            break;
        }
        // Commanded coefficients into the parameter store, so `get_parameters` tells the truth.
        let pending = pstate.pending_sync.lock().ok().and_then(|mut p| p.take());
        if let Some(c) = pending {
            SYNCING.with(|s| s.set(true));
            for (k, v) in c.fields() {
                if let Err(e) = node.set_parameter(k, ParameterValue::Double(v)) {
                    eprintln!("flapwing node: parameter {k} not updated after a command: {e}");
                }
            }
            SYNCING.with(|s| s.set(false));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let wall_seconds = started.elapsed().as_secs_f64();

    // ---- shut down: loop, then publisher (drains), then ROS ----------------------------
    loop_stop.store(true, Ordering::SeqCst);
    let (engine, stats): (Engine, LoopStats) = loop_thread
        .join()
        .map_err(|_| RosError::Thread("flapwing-rt panicked".into()))?;
    pub_done.store(true, Ordering::Release);
    let published = pub_thread
        .join()
        .map_err(|_| RosError::Thread("flapwing-pub panicked".into()))?;
    let _ = ros_stop_tx.send(());
    node.stop_spinner();
    let _ = ros_thread.join();
    drop(node);
    drop(context);
    let recording = config
        .record
        .as_ref()
        .map(|_| finish_recording(recorder, tap, &published, record_error));

    let t = &telemetry;
    Ok(Summary {
        wall_seconds,
        sim_seconds: t.sim_seconds(),
        steps: engine.step_index(),
        wingbeats: Telemetry::get(&t.wingbeats_total),
        divergences: engine.divergences(),
        published,
        samples_dropped: Telemetry::get(&t.samples_dropped),
        wingbeats_dropped: Telemetry::get(&t.wingbeats_dropped),
        statuses_dropped: Telemetry::get(&t.statuses_dropped),
        commands_dropped: commands_dropped.load(Ordering::Relaxed),
        service_calls: ss.served.load(Ordering::Relaxed),
        rebases: Telemetry::get(&t.rebases),
        backpressure: Telemetry::get(&t.backpressure),
        ticks: stats.ticks,
        overruns: stats.overruns,
        jitter_p50_us: stats.percentile(0.5),
        jitter_p99_us: stats.percentile(0.99),
        jitter_max_us: stats.max_jitter_us,
        recording,
    })
}

/// Writes the end-of-run metadata record (messages per topic as the node counted them), finishes
/// the file and compares the file's counts with the node's.
fn finish_recording(
    recorder: Option<crate::bag::recorder::Recorder>,
    tap: Option<Tap>,
    published: &Published,
    start_error: Option<String>,
) -> Recording {
    let (Some(recorder), Some(tap)) = (recorder, tap) else {
        return Recording {
            report: None,
            start_error,
            per_topic: Vec::new(),
        };
    };
    let sent = |s: Stream| {
        if s.received() {
            tap.count(s)
        } else {
            published.attempted[s.index()]
        }
    };
    let end: std::collections::BTreeMap<String, String> = tap::topics_of(&tap)
        .iter()
        .map(|(topic, s)| (topic.clone(), sent(*s).to_string()))
        .collect();
    tap.handle().metadata(tap::END_METADATA, end);
    let report = recorder.finish();
    let per_topic = tap::topics_of(&tap)
        .into_iter()
        .zip(&report.counts)
        .map(|((topic, s), c)| (topic, c.messages, sent(s)))
        .collect();
    Recording {
        report: Some(report),
        start_error,
        per_topic,
    }
}
