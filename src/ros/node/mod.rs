//! The ROS side of the node, assembled. Threads and tasks:
//! - the loop thread ([`crate::realtime::runtime::Loop`]) owns the engine and everything in
//!   force; every change reaches it through the one [`Controller`];
//! - the publisher thread (`publishing.rs`) drains the loop's rings, settles the statuses and
//!   publishes state, aero, power, /tf, wingbeat, command status and the marker;
//! - tokio tasks: ros2-client's spinner (discovery, the parameter services, whose callbacks are
//!   `parameters.rs`), the `~/command` subscription and each of `~/reset|pause|resume`
//!   (`services.rs`), and /diagnostics at 1 Hz (`diagnostics.rs`);
//! - with a board in the loop (`hil.rs`), the loop thread is [`crate::hil::runtime::HilLoop`]
//!   and owns the link too; the publisher hands its frames to the sinks and publishes
//!   `~/sensors` and `/clock`; a task feeds `~/drive` to the loop for a ROS board;
//! - the calling thread waits for the duration or a stop request, keeps the parameter store
//!   equal to what is in force, then shuts the others down.
//!
//! Every message published, and every command and parameter change received, also goes to the
//! sinks of [`NodeConfig::sinks`] (the recorder and the Foxglove server, when [`crate::app`]
//! subscribes them); the wing's scene goes to them only, while one wants it.

mod command_input;
mod command_timing;
mod diagnostics;
mod hil;
mod parameters;
mod publishing;
mod services;

use super::{DdsError, RosError, dds, types};
use crate::hil::runtime::{HilLoop, HilLoopConfig, HilTelemetry};
use crate::hil::session::Counters;
use crate::hil::{LinkSpec, Mode, Rig};
use crate::model::{WingModel, WingParameters};
use crate::msgs::convert::Frames;
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::budget::Pace;
use crate::realtime::calibration;
use crate::realtime::control::Controller;
use crate::realtime::pacing::{LoopStats, Rate};
use crate::realtime::runtime::{Loop, LoopConfig, Ports, Telemetry};
use crate::realtime::{Engine, EngineConfig};
use crate::scene::tap::SceneTap;
pub use command_timing::Span as CommandPathSpan;
use diagnostics::Diagnostics;
pub use hil::HilSetup;
use parameters::ParamCallbacks;
use publishing::{PublisherSide, Publishers};
use ros2_client::{Context, ContextOptions, Name, NodeName, NodeOptions, ServiceMapping};
use services::{Services, Trigger};
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How often the waiting thread hands the heap's free pages back ([`crate::heap::trim`]).
const HEAP_TRIM_EVERY: Duration = Duration::from_secs(10);

/// Everything the node is started with.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    pub name: String,
    /// "/" or "/a/b".
    pub namespace: String,
    pub domain_id: u16,
    /// The SROS2 enclave directory of a secure participant (checked by
    /// [`crate::ros::security::resolve`]); None: a plain one.
    pub enclave: Option<std::path::PathBuf>,
    pub params: WingParameters,
    pub engine: EngineConfig,
    pub rate: Rate,
    /// Hz (wall clock).
    pub publish_rate: f64,
    /// Stop after this wall time (None: until `stop`).
    pub duration: Option<Duration>,
    /// Where the node's streams go besides DDS.
    pub sinks: Arc<Fanout>,
    /// A board in the loop (None: the internal drive, paced by `rate`).
    pub hil: Option<HilSetup>,
}

/// Messages published per stream, indexed by [`Stream::index`] (the received streams stay 0):
/// what [`PublishCounters`] held at the end.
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
    /// Wingbeats not published: over the ceiling on summaries per second.
    pub wingbeats_thinned: u64,
    pub statuses_dropped: u64,
    pub commands_dropped: u64,
    /// `~/command` samples refused before decoding (malformed, oversized, of another type).
    pub commands_refused: u64,
    /// `~/command` samples sent but never read (gaps in their writers' sequence numbers).
    pub commands_unread: u64,
    /// The `~/command` path's largest spans over the run, in ms, in [`CommandPathSpan::ALL`]
    /// order (names: [`CommandPathSpan::key`]).
    pub command_path_max_ms: [f64; CommandPathSpan::ALL.len()],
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
    pub hil: Option<HilSummary>,
}

/// What the board's link did.
#[derive(Debug, Clone)]
pub struct HilSummary {
    pub link: String,
    pub counters: Counters,
    pub ticks: u64,
    pub sim_seconds: f64,
    /// Frames and sensor frames lost for the recording and `~/sensors` (the ring was full).
    pub events_dropped: u64,
    pub send_errors: u64,
    /// `~/drive` frames lost before the loop (the ROS link's ring was full).
    pub drives_dropped: u64,
    /// Why the link stopped the loop, if it failed.
    pub link_error: Option<String>,
}

/// The fully qualified names of the node's endpoints.
#[derive(Debug, Clone)]
pub struct Endpoints {
    /// The node's fully qualified name: its private namespace `~`.
    pub node: String,
    pub topics: Vec<String>,
    pub services: Vec<String>,
    pub decimation: u64,
}

/// What other front ends (the Foxglove server) share with the node's own: the one control
/// path into the loop, the loop's telemetry, the node's streams and its clock.
#[derive(Clone)]
pub struct Handles {
    pub controller: Arc<Controller>,
    pub telemetry: Arc<Telemetry>,
    /// Every stream this node has, over DDS or to the sinks only, in [`Stream::ALL`] order (the
    /// HIL ones with `--hil`, `/clock` in lockstep only).
    pub streams: Vec<Stream>,
    /// The stamp of what the node makes outside its loop (sim time in lockstep).
    pub stamper: Stamper,
}

/// Messages published per stream, counted as they go (shared by the publisher thread and the
/// tasks that publish).
#[derive(Debug, Default)]
pub struct PublishCounters {
    sent: [AtomicU64; Stream::ALL.len()],
    attempted: [AtomicU64; Stream::ALL.len()],
    errors: AtomicU64,
    status_retries: AtomicU64,
    statuses_unsent: AtomicU64,
}

impl PublishCounters {
    fn attempt(&self, s: Stream) {
        self.attempted[s.index()].fetch_add(1, Ordering::Relaxed);
    }
    fn result(&self, s: Stream, ok: bool) {
        if ok {
            self.sent[s.index()].fetch_add(1, Ordering::Relaxed);
        } else {
            self.errors.fetch_add(1, Ordering::Relaxed);
        }
    }
    /// A write that succeeded on a retry (attempted earlier).
    fn sent_late(&self, s: Stream) {
        self.sent[s.index()].fetch_add(1, Ordering::Relaxed);
    }
    fn status_retry(&self) {
        self.status_retries.fetch_add(1, Ordering::Relaxed);
    }
    fn status_unsent(&self, n: u64) {
        self.statuses_unsent.fetch_add(n, Ordering::Relaxed);
    }

    /// The counts now.
    pub fn snapshot(&self) -> Published {
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        Published {
            sent: std::array::from_fn(|i| get(&self.sent[i])),
            attempted: std::array::from_fn(|i| get(&self.attempted[i])),
            errors: get(&self.errors),
            status_retries: get(&self.status_retries),
            statuses_unsent: get(&self.statuses_unsent),
        }
    }
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// The stamp of what the node makes outside its loop: the wall clock, or in lockstep the
/// simulated time the loop has reached.
#[derive(Clone)]
pub enum Stamper {
    Wall,
    Sim(Arc<HilTelemetry>),
}

impl Stamper {
    pub fn now_ns(&self) -> i64 {
        match self {
            Stamper::Wall => wall_ns(),
            Stamper::Sim(t) => t.sim_ns.load(Ordering::Relaxed),
        }
    }
}

/// The loop thread: paced by the wall clock, or by a board's link.
enum RtLoop {
    Paced(Box<Loop>),
    Hil(Box<HilLoop>),
}

impl RtLoop {
    fn run(self) -> (Engine, LoopStats, Option<std::io::Error>) {
        match self {
            RtLoop::Paced(l) => {
                let (e, s) = l.run();
                (e, s, None)
            }
            RtLoop::Hil(l) => {
                let (rig, s, err) = l.run();
                (rig.engine().clone(), s, err)
            }
        }
    }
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

/// A fully qualified topic or service name as ros2-client's `Name`.
fn topic_name(full: &str) -> Result<Name, RosError> {
    let (ns, base) = super::split_name(full);
    Name::new(&ns, &base).map_err(|e| RosError::Name {
        name: full.to_owned(),
        reason: e.to_string(),
    })
}

/// Builds the node, runs it until `duration` or `stop`, and shuts it down cleanly.
/// `before_publishing` is called once the loop is built and before anything is published (a
/// sink subscribed then sees every message; an error there stops the start, before DDS),
/// `on_start` once everything is up.
/// The node's participant: secure with the enclave in `enclave`, plain without one.
fn participant(domain_id: u16, enclave: Option<&std::path::Path>) -> Result<Context, RosError> {
    let options = ContextOptions::new().domain_id(domain_id);
    let Some(dir) = enclave else {
        return Context::with_options(options).map_err(dds("create participant"));
    };
    #[cfg(feature = "security")]
    {
        // sros2 writes unencrypted keys: no password.
        Context::with_options(options.enable_security(dir, String::new())).map_err(|e| {
            super::security::SecurityError::Refused {
                dir: dir.to_path_buf(),
                reason: e.to_string(),
            }
            .into()
        })
    }
    #[cfg(not(feature = "security"))]
    {
        let _ = (dir, options);
        Err(super::security::SecurityError::NotBuilt.into())
    }
}

pub fn run(
    config: NodeConfig,
    stop: &AtomicBool,
    before_publishing: impl FnOnce(&Endpoints, &Handles) -> Result<(), DdsError>,
    on_start: impl FnOnce(&Endpoints),
) -> Result<Summary, RosError> {
    let bounds = config.engine.bounds;
    config.params.coefficients.validate_within(&bounds)?;
    config.engine.validate()?;
    let model = WingModel::new(config.params)?;
    let lockstep = config
        .hil
        .as_ref()
        .is_some_and(|h| h.config.mode == Mode::Lockstep);
    let engine = match &config.hil {
        None => Engine::new(model, config.engine),
        Some(setup) => Engine::with_drive(model, config.engine, setup.drive)?,
    };
    // Refused before anything starts if the loop cannot integrate the case at this rate (with
    // a board: in real time on the wall clock; in lockstep the board waits for the wing).
    let pace = Pace {
        rate: match &config.hil {
            None => config.rate,
            Some(_) if lockstep => Rate::Max,
            Some(_) => Rate::Factor(1.0),
        },
        steps_per_beat: config.engine.steps_per_beat,
    };
    let cost = calibration::calibrate(&engine);
    pace.check(engine.model(), Some(cost))?;
    let ns = normalise_namespace(&config.namespace);
    let node_name = config.name.clone();
    let frames = Frames::new(&node_name);
    let private = private_ns(&ns, &node_name);

    let telemetry = Arc::new(Telemetry::default());
    telemetry.set_step_cost(cost);
    let loop_stop = Arc::new(AtomicBool::new(false));
    let hil_telemetry = Arc::new(HilTelemetry::default());
    let (rt_loop, ring, outputs, decimation, hil_parts) = match &config.hil {
        None => {
            let loop_config = LoopConfig::new(config.rate, config.publish_rate);
            let (l, ring, outputs) =
                Loop::new(engine, loop_config, telemetry.clone(), loop_stop.clone());
            let d = l.decimation();
            (RtLoop::Paced(Box::new(l)), ring, outputs, d, None)
        }
        Some(setup) => {
            let rig = Rig::new(engine, setup.config)?;
            let (link, feeder) = hil::open_link(setup)?;
            let (ports, ring, outputs) = Ports::new(rig.engine(), pace.rate, telemetry.clone());
            let lc = HilLoopConfig {
                publish_rate: config.publish_rate,
            };
            let (l, events) = HilLoop::new(
                rig,
                link,
                ports,
                lc,
                hil_telemetry.clone(),
                loop_stop.clone(),
            );
            let loop_ = RtLoop::Hil(Box::new(l));
            (loop_, ring, outputs, 1, Some((events, feeder)))
        }
    };
    let stamper = if lockstep {
        Stamper::Sim(hil_telemetry.clone())
    } else {
        Stamper::Wall
    };
    let (controller, rejections) =
        Controller::new(ring, config.params, bounds, pace, telemetry.clone());
    let controller = Arc::new(controller);
    let sinks = config.sinks.clone();
    let endpoints = Endpoints {
        node: private.clone(),
        topics: Stream::ALL
            .iter()
            .filter(|s| s.over_dds() && **s != Stream::ParameterEvents)
            .filter(|s| match s {
                Stream::Drive | Stream::Sensors => {
                    config.hil.as_ref().is_some_and(|h| h.link == LinkSpec::Ros)
                }
                Stream::Clock => lockstep,
                _ => true,
            })
            .map(|s| s.topic(&private))
            .collect(),
        services: Trigger::ALL
            .iter()
            .map(|k| format!("{private}/{}", k.name()))
            .collect(),
        decimation,
    };
    let handles = Handles {
        controller: controller.clone(),
        telemetry: telemetry.clone(),
        streams: Stream::of_node(config.hil.is_some())
            .filter(|s| *s != Stream::Clock || lockstep)
            .collect(),
        stamper: stamper.clone(),
    };
    before_publishing(&endpoints, &handles).map_err(RosError::Setup)?;

    // ---- the ROS node -----------------------------------------------------------------
    let context = participant(config.domain_id, config.enclave.as_deref())?;
    let node_name_ros = NodeName::new(&ns, &node_name).map_err(|e| RosError::Name {
        name: format!("{ns}/{node_name}"),
        reason: e.to_string(),
    })?;
    let callbacks = Arc::new(ParamCallbacks {
        controller: controller.clone(),
        ready: AtomicBool::new(false),
        sinks: sinks.clone(),
        node_fqn: private.clone(),
    });
    let mut options = NodeOptions::new().enable_rosout(true);
    for (n, v, d) in crate::config::parameters::declarations(&config.params, &bounds) {
        let v = super::params::to_ros(&v);
        let d = super::params::descriptor_to_ros(&d, &v);
        options = options.declare_parameter_with_descriptor(n, v, d);
    }
    if let Some(h) = &config.hil {
        for (n, v, d) in crate::config::parameters::actuator_declarations(&h.drive.actuator) {
            let v = super::params::to_ros(&v);
            let d = super::params::descriptor_to_ros(&d, &v);
            options = options.declare_parameter_with_descriptor(n, v, d);
        }
    }
    // `ros2 param set /flapwing k_psi 9` sends an integer: taken as 9.0, the type stays double.
    options = options.integers_for_doubles(true);
    let (pv, pa) = (callbacks.clone(), callbacks.clone());
    options = options
        .parameter_validator(Box::new(move |n, v| pv.validate(n, v)))
        .parameter_set_action(Box::new(move |n, v| pa.apply(n, v)));
    let mut node = context
        .new_node(node_name_ros, options)
        .map_err(dds("create node"))?;

    let pubs = Publishers::new(&mut node, &private)?;
    let diagnostics_pub = publishing::publisher(&mut node, &private, Stream::Diagnostics)?;
    let cmd_qos = super::qos::of(Stream::Command.qos());
    let cmd_topic = node
        .create_topic(
            &topic_name(&Stream::Command.topic(&private))?,
            types::type_name::<m::WingCommand>(),
            &cmd_qos,
        )
        .map_err(dds("create topic"))?;
    let cmd_sub = node
        .create_subscription::<command_input::Inbound>(&cmd_topic, Some(cmd_qos))
        .map_err(dds("create subscription"))?;
    let mut servers = Vec::new();
    for kind in Trigger::ALL {
        let server = node
            .create_server(
                ServiceMapping::Enhanced,
                &topic_name(&format!("{private}/{}", kind.name()))?,
                &types::trigger_type(),
                super::qos::services(),
                super::qos::services(),
            )
            .map_err(dds("create service"))?;
        servers.push((kind, server));
    }
    // ---- a board in the loop: ~/sensors and ~/drive (ROS link), /clock (lockstep) ----------
    let drives_dropped = Arc::new(AtomicU64::new(0));
    let mut drive_task = None;
    let mut hil_side = None;
    if let (Some(setup), Some((events, feeder))) = (&config.hil, hil_parts) {
        let ros_link = feeder.is_some();
        let sensors = if ros_link {
            Some(publishing::publisher(&mut node, &private, Stream::Sensors)?)
        } else {
            None
        };
        let clock = if lockstep {
            Some(publishing::publisher(&mut node, &private, Stream::Clock)?)
        } else {
            None
        };
        if let Some(feeder) = feeder {
            let qos = super::qos::of(Stream::Drive.qos());
            let topic = node
                .create_topic(
                    &topic_name(&Stream::Drive.topic(&private))?,
                    types::type_name::<m::DriveSample>(),
                    &qos,
                )
                .map_err(dds("create topic"))?;
            let sub = node
                .create_subscription::<m::DriveSample>(&topic, Some(qos))
                .map_err(dds("create subscription"))?;
            drive_task = Some((sub, feeder));
        }
        hil_side = Some(hil::HilSide {
            events,
            sensors,
            clock,
            telemetry: hil_telemetry.clone(),
            frame_id: frames.body.clone(),
            last_clock_ns: i64::MIN,
            last_clock_at: Instant::now() - Duration::from_secs(1),
        });
        log::info!(
            "hardware in the loop: {} {}, {} at {} Hz, watchdog {} ms",
            setup.link_name(),
            if lockstep { "lockstep" } else { "wall clock" },
            setup.drive.actuator.kind.name(),
            setup.drive.control_rate.unwrap_or(0.0),
            setup.config.watchdog * 1e3
        );
    }
    let spinner = node.spinner().map_err(dds("create spinner"))?;
    let rosout = super::rosout::attach(node.logging_handle());
    debug_assert_eq!(node.fully_qualified_name(), endpoints.node);

    // ---- threads and tasks ----------------------------------------------------------------
    let loop_thread = std::thread::Builder::new()
        .name("flapwing-rt".into())
        .spawn(move || rt_loop.run())
        .map_err(|e| RosError::Thread(format!("flapwing-rt: {e}")))?;

    let counts = Arc::new(PublishCounters::default());
    let timing = Arc::new(command_timing::CommandTiming::default());
    let diag_wake = Arc::new(tokio::sync::Notify::new());
    let (in_force_tx, mut in_force_rx) = tokio::sync::watch::channel(config.params);
    let pub_done = Arc::new(AtomicBool::new(false));
    let side = PublisherSide {
        pubs,
        outputs,
        rejections,
        controller: controller.clone(),
        in_force: in_force_tx,
        scene: SceneTap::new(&config.params, frames.clone(), config.publish_rate),
        frames,
        counts: counts.clone(),
        sinks: sinks.clone(),
        pending_statuses: VecDeque::new(),
        hil: hil_side,
        diag_wake: diag_wake.clone(),
        stamper: stamper.clone(),
        timing: timing.clone(),
    };
    let (done2, initial) = (pub_done.clone(), config.params);
    let pub_thread = std::thread::Builder::new()
        .name("flapwing-pub".into())
        .spawn(move || side.run(done2, initial))
        .map_err(|e| RosError::Thread(format!("flapwing-pub: {e}")))?;

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("flapwing-ros")
        .enable_time()
        .build()
        .map_err(|e| RosError::Thread(format!("flapwing-ros: {e}")))?;
    let commands_dropped = Arc::new(AtomicU64::new(0));
    let refusals = Arc::new(command_input::InputCounts::default());
    let writer_types = command_input::WriterTypes::new(
        context.domain_participant(),
        types::type_name::<m::WingCommand>().dds_msg_type(),
    );
    let services = Arc::new(Services {
        controller: controller.clone(),
        telemetry: telemetry.clone(),
        participant: context.domain_participant(),
        served: AtomicU64::new(0),
    });
    let mut tasks = vec![
        runtime.spawn(async move {
            if let Err(e) = spinner.spin().await {
                log::error!("spinner stopped: {e}");
            }
        }),
        runtime.spawn(services::commands(
            cmd_sub,
            controller.clone(),
            sinks.clone(),
            commands_dropped.clone(),
            refusals.clone(),
            writer_types,
            timing.clone(),
        )),
        runtime.spawn(command_timing::probe_runtime(timing.clone())),
        runtime.spawn(
            Diagnostics::new(
                diagnostics_pub,
                node_name.clone(),
                telemetry.clone(),
                controller.clone(),
                counts.clone(),
                sinks.clone(),
                refusals.clone(),
            )
            .with_hil(
                config.hil.as_ref().map(|setup| hil::HilDiagnostics {
                    telemetry: hil_telemetry.clone(),
                    setup: setup.clone(),
                    drives_dropped: drives_dropped.clone(),
                    last: Counters::default(),
                }),
                diag_wake.clone(),
                stamper.clone(),
            )
            .with_discovery(context.domain_participant())
            .with_command_timing(timing.clone())
            .run(),
        ),
    ];
    if let Some((sub, feeder)) = drive_task {
        tasks.push(runtime.spawn(hil::drives(sub, feeder, drives_dropped.clone())));
    }
    for (kind, server) in servers {
        let reply = format!("rr{private}/{}Reply", kind.name());
        tasks.push(runtime.spawn(services::serve(server, kind, services.clone(), reply)));
    }

    callbacks.ready.store(true, Ordering::Release);
    on_start(&endpoints);

    // ---- wait -----------------------------------------------------------------------------
    let started = Instant::now();
    let mut last_sync = started;
    let mut last_trim = started;
    loop {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        if config.duration.is_some_and(|d| started.elapsed() >= d) {
            break;
        }
        // A link that failed stops the loop: the node stops too, and says why.
        if config.hil.is_some()
            && telemetry_stopped(&telemetry)
            && started.elapsed() > Duration::from_millis(100)
        {
            break;
        }
        // The parameter store follows what is in force: at once after a change, and every
        // 100 ms besides (a value ros2-client stored after a later change was settled).
        if in_force_rx.has_changed().unwrap_or(false)
            || last_sync.elapsed() >= Duration::from_millis(100)
        {
            in_force_rx.mark_unchanged();
            parameters::sync_store(&node, &controller);
            last_sync = Instant::now();
        }
        // glibc keeps what the DDS and recorder threads free resident in their arenas; without
        // this the node's RSS creeps up while its live heap is flat (docs/soak.md).
        if last_trim.elapsed() >= HEAP_TRIM_EVERY {
            crate::heap::trim();
            last_trim = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let wall_seconds = started.elapsed().as_secs_f64();

    // ---- shut down: loop, then publisher (drains), then ROS ----------------------------
    loop_stop.store(true, Ordering::SeqCst);
    let (engine, stats, link_error): (Engine, LoopStats, Option<std::io::Error>) = loop_thread
        .join()
        .map_err(|_| RosError::Thread("flapwing-rt panicked".into()))?;
    pub_done.store(true, Ordering::Release);
    pub_thread
        .join()
        .map_err(|_| RosError::Thread("flapwing-pub panicked".into()))?;
    node.stop_spinner();
    for t in &tasks {
        t.abort();
    }
    runtime.shutdown_timeout(Duration::from_secs(2));
    drop(rosout);
    drop(node);
    drop(context);
    let published = counts.snapshot();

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
        wingbeats_thinned: Telemetry::get(&t.wingbeats_thinned),
        statuses_dropped: Telemetry::get(&t.statuses_dropped),
        commands_dropped: commands_dropped.load(Ordering::Relaxed),
        commands_refused: refusals.total(),
        commands_unread: refusals.unread(),
        command_path_max_ms: timing.since_start_ms(),
        service_calls: services.served.load(Ordering::Relaxed),
        rebases: Telemetry::get(&t.rebases),
        backpressure: Telemetry::get(&t.backpressure),
        ticks: stats.ticks,
        overruns: stats.overruns,
        jitter_p50_us: stats.percentile(0.5),
        jitter_p99_us: stats.percentile(0.99),
        jitter_max_us: stats.max_jitter_us,
        hil: config.hil.as_ref().map(|setup| HilSummary {
            link: setup.link_name(),
            counters: hil_telemetry.counters(),
            ticks: hil_telemetry.ticks.load(Ordering::Relaxed),
            sim_seconds: hil_telemetry.sim_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            events_dropped: hil_telemetry.events_dropped.load(Ordering::Relaxed),
            send_errors: hil_telemetry.send_errors.load(Ordering::Relaxed),
            drives_dropped: drives_dropped.load(Ordering::Relaxed),
            link_error: link_error.map(|e| e.to_string()),
        }),
    })
}

/// The loop has run and stopped on its own (its link failed).
fn telemetry_stopped(t: &Telemetry) -> bool {
    !t.running.load(Ordering::Relaxed) && Telemetry::get(&t.ticks) > 0
}
