//! `flapwing node`: the wing as a ROS 2 node, integrated in real time (see `flapwing::ros`),
//! recording its streams and serving them to Foxglove when asked (`flapwing::app::node`).

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use flapwing::analysis::RunOptions;
use flapwing::app::node::{NodeRun, RecordSetup};
use flapwing::bag::node_recording::Recording;
use flapwing::bag::recorder::{RecorderConfig, Split};
use flapwing::bag::writer::{BagOptions, Compression};
use flapwing::config::ParamsFile;
use flapwing::foxglove::LiveReport;
use flapwing::hil::{EncoderConfig, HilConfig, LinkSpec, Mode};
use flapwing::model::WingParameters;
use flapwing::model::{ActuatorKind, ActuatorParams};
use flapwing::msgs::streams::Stream;
use flapwing::readable::Readable;
use flapwing::realtime::DriveConfig;
use flapwing::realtime::EngineConfig;
use flapwing::realtime::ceiling::WINGBEATS_PER_SECOND;
use flapwing::realtime::pacing::Rate;
use flapwing::ros::node::{CommandPathSpan, Endpoints, HilSetup, HilSummary, NodeConfig};
use flapwing::ros::shutdown;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Parameter file in the ROS 2 layout (e.g. params/defaults.yaml).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Node name.
    #[arg(long, default_value = "flapwing")]
    name: String,
    /// Node namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Real-time factor: simulated seconds per wall second (1.0, 0.01, ...) or `max`.
    #[arg(long, default_value = "1.0", value_parser = Rate::parse, allow_hyphen_values = true)]
    rate: Rate,
    /// Integration steps per drive period [default: 120: L and PL within 1e-4 of a converged
    /// solution at 305 of 309 measured periodic cases of Table 4.1's box, median 2e-6; stiff
    /// springs get substeps on top; docs/model.md §15]; 16 to 20000.
    #[arg(long, value_name = "N")]
    steps_per_beat: Option<u32>,
    /// Wall-clock publish rate of state/aero/power and /tf, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 1000.0,
        allow_negative_numbers = true
    )]
    publish_rate: f64,
    /// Stop after this many wall seconds (default: run until SIGINT/SIGTERM).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    duration: Option<f64>,
    #[command(flatten)]
    record: RecordArgs,
    #[command(flatten)]
    foxglove: super::foxglove_args::FoxgloveArgs,
    /// DDS Security: the SROS2 enclave directory (cert.pem, key.pem, the two CA certificates,
    /// governance.p7s, permissions.p7s; scripts/make-keystore.sh writes one), enforced: the node
    /// does not start without valid files. Without it, ROS_SECURITY_ENABLE=true,
    /// ROS_SECURITY_KEYSTORE, ROS_SECURITY_ENCLAVE_OVERRIDE (default enclave /flapwing) and
    /// ROS_SECURITY_STRATEGY=Enforce|Permissive have their ROS meaning.
    #[arg(long, value_name = "DIR")]
    enclave: Option<PathBuf>,
    #[command(flatten)]
    hil: HilArgs,
}

/// Hardware in the loop (docs/hil.md): a drive board drives the wing's stroke over a link.
#[derive(ClapArgs, Debug)]
pub struct HilArgs {
    /// The board's link: udp://127.0.0.1:9870 (the address bound; replies go to the sender of
    /// the last valid frame), serial:///dev/ttyACM0?baud=921600 (COBS-framed), or ros
    /// (~/drive in, ~/sensors out). Needs an external actuator (params-file key `actuator`
    /// or --actuator).
    #[arg(long, value_name = "LINK", value_parser = parse_link)]
    hil: Option<LinkSpec>,
    /// What the board drives: torque, dc_motor or piezo (default: the params file's
    /// `actuator`).
    #[arg(long, value_name = "KIND")]
    actuator: Option<String>,
    /// Control ticks per second: one drive value holds for one tick, a whole number of
    /// physics steps.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 1000.0,
        allow_negative_numbers = true
    )]
    control_rate: f64,
    /// The wing waits for the drive frame of each tick and answers it (else: wall clock).
    #[arg(long)]
    lockstep: bool,
    /// Wall clock: no valid frame for this long puts the drive in its safe state; lockstep:
    /// the stalled peer is reported after this long.
    #[arg(
        long,
        value_name = "MS",
        default_value_t = 20.0,
        allow_negative_numbers = true
    )]
    watchdog_ms: f64,
    /// The stroke encoder's counts per revolution (0: exact).
    #[arg(long, value_name = "N", default_value_t = 0)]
    encoder_counts_per_rev: u32,
    /// Gaussian noise on the encoder reading, rad (standard deviation; 0: none).
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    encoder_noise: f64,
    /// The encoder reading is this many control ticks old.
    #[arg(long, value_name = "TICKS", default_value_t = 0)]
    encoder_delay: u32,
    /// Seed of the encoder noise.
    #[arg(long, value_name = "N", default_value_t = 0)]
    encoder_seed: u64,
}

fn parse_link(s: &str) -> std::result::Result<LinkSpec, String> {
    s.parse()
}

impl HilArgs {
    /// The HIL setup, if `--hil` was given, for the actuator the file set up.
    fn setup(&self, file_actuator: ActuatorParams) -> Result<Option<HilSetup>> {
        let mut actuator = file_actuator;
        if let Some(name) = &self.actuator {
            let kind = ActuatorKind::from_name(name).with_context(|| {
                format!("--actuator `{name}` is not one of torque, dc_motor, piezo")
            })?;
            actuator = actuator.as_kind(kind);
        }
        let Some(link) = &self.hil else {
            if self.actuator.is_some() || self.lockstep {
                bail!("--actuator and --lockstep need --hil (a board to drive the wing)");
            }
            return Ok(None);
        };
        if actuator.is_internal() {
            bail!(
                "--hil needs an external actuator: set `actuator: torque|dc_motor|piezo` in the \
                 params file (params/hummingbird-dc.yaml, params/robobee-piezo.yaml) or give --actuator"
            );
        }
        if !(self.control_rate.is_finite() && self.control_rate > 0.0 && self.control_rate <= 1e6) {
            bail!(
                "--control-rate {} must be a number of Hz in (0, 1e6]",
                self.control_rate
            );
        }
        if !(self.watchdog_ms.is_finite() && self.watchdog_ms > 0.0) {
            bail!(
                "--watchdog-ms {} must be a number of milliseconds > 0",
                self.watchdog_ms
            );
        }
        let config = HilConfig {
            mode: if self.lockstep {
                Mode::Lockstep
            } else {
                Mode::WallClock
            },
            watchdog: self.watchdog_ms / 1000.0,
            encoder: EncoderConfig {
                counts_per_rev: self.encoder_counts_per_rev,
                noise: self.encoder_noise,
                delay_ticks: self.encoder_delay,
                seed: self.encoder_seed,
            },
        };
        config
            .encoder
            .validate()
            .map_err(|e| anyhow::anyhow!("--encoder-*: {e}"))?;
        Ok(Some(HilSetup {
            link: link.clone(),
            config,
            drive: DriveConfig {
                actuator,
                control_rate: Some(self.control_rate),
            },
        }))
    }
}

/// Recording flags (shared with `simulate --mcap`).
#[derive(ClapArgs, Debug)]
pub struct RecordArgs {
    /// Record every published and received message to this MCAP file (ROS 2 profile).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Replace the --record file if it exists (by default an existing recording is never
    /// overwritten).
    #[arg(long)]
    pub overwrite: bool,
    /// Close and write the open chunk at least this often: a crash loses at most about this
    /// span of the recording.
    #[arg(
        long,
        value_name = "MS",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    pub flush_ms: f64,
    /// Chunk compression.
    #[arg(long, value_name = "zstd|lz4|none", default_value = "zstd", value_parser = parse_compression)]
    pub compression: Compression,
    /// Split the recording into files of about this many megabytes (as `ros2 bag record -b`):
    /// --record then names a bag folder, holding FOLDER_0.mcap, FOLDER_1.mcap, ... (each a
    /// finished MCAP that stands alone) and a rosbag2 metadata.yaml listing them.
    #[arg(long, value_name = "MB", allow_negative_numbers = true)]
    pub record_split_size: Option<f64>,
    /// Split the recording into files of this many seconds of log time (as `ros2 bag record
    /// -d`); with --record-split-size too, whichever comes first.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub record_split_duration: Option<f64>,
}

fn parse_compression(s: &str) -> std::result::Result<Compression, String> {
    match s {
        "zstd" => Ok(Compression::Zstd),
        "lz4" => Ok(Compression::Lz4),
        "none" => Ok(Compression::None),
        other => Err(format!("`{other}`: expected zstd, lz4 or none")),
    }
}

impl RecordArgs {
    /// The recorder configuration, if recording was asked for (path `path`).
    pub fn config(&self, path: Option<&PathBuf>) -> Result<Option<RecorderConfig>> {
        let Some(path) = path else { return Ok(None) };
        let split = self.split()?;
        // Only a regular file (or, split, a folder with something in it) holds an earlier
        // recording (a device such as /dev/full is fine).
        let taken = if split.is_active() {
            path.is_file() || std::fs::read_dir(path).is_ok_and(|mut d| d.next().is_some())
        } else {
            path.is_file()
        };
        if taken && !self.overwrite {
            bail!(
                "--record {}: {} exists; choose another name or add --overwrite",
                path.display(),
                if path.is_dir() {
                    "the folder"
                } else {
                    "the file"
                }
            );
        }
        if split.is_active() && path.is_file() {
            bail!(
                "--record {}: a split recording is a folder, and this is a file",
                path.display()
            );
        }
        if !(self.flush_ms.is_finite() && self.flush_ms >= 1.0) {
            bail!(
                "--flush-ms {} must be a number of milliseconds >= 1",
                Readable(self.flush_ms)
            );
        }
        Ok(Some(RecorderConfig {
            path: path.clone(),
            options: BagOptions {
                compression: self.compression,
                ..BagOptions::default()
            },
            flush_interval: Duration::from_secs_f64(self.flush_ms / 1000.0),
            split,
        }))
    }

    fn split(&self) -> Result<Split> {
        let mut split = Split::default();
        if let Some(mb) = self.record_split_size {
            if !(mb.is_finite() && mb >= 1.0) {
                bail!("--record-split-size {mb} must be a number of megabytes >= 1");
            }
            split.max_bytes = Some((mb * 1e6) as u64);
        }
        if let Some(s) = self.record_split_duration {
            if !(s.is_finite() && s >= 1.0) {
                bail!("--record-split-duration {s} must be a number of seconds >= 1");
            }
            split.max_duration = Some(Duration::from_secs_f64(s));
        }
        Ok(split)
    }
}

pub fn domain_id() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => bail!("ROS_DOMAIN_ID `{s}` must be an integer in 0..=232"),
        },
    }
}

/// The enclave directory of a secure node, from `--enclave` or the ROS_SECURITY_* variables.
fn security(enclave: Option<&std::path::Path>) -> Result<Option<PathBuf>> {
    use flapwing::ros::security::{Security, resolve};
    match resolve(
        enclave,
        |k| std::env::var(k).ok(),
        cfg!(feature = "security"),
    )
    .context("DDS Security")?
    {
        Security::Off => Ok(None),
        Security::Unsecured { warning } => {
            log::warn!("{warning}");
            Ok(None)
        }
        Security::Enclave(dir) => Ok(Some(dir)),
    }
}

fn print_start(
    e: &Endpoints,
    foxglove: Option<SocketAddr>,
    domain: u16,
    enclave: Option<&std::path::Path>,
    rate: Rate,
    hil: Option<&HilSetup>,
) {
    let rate = match (rate, hil) {
        (_, Some(h)) => format!(
            "hil {} ({}, {} at {} Hz)",
            h.link_name(),
            match h.config.mode {
                Mode::Lockstep => "lockstep",
                Mode::WallClock => "wall clock",
            },
            h.drive.actuator.kind.name(),
            h.drive.control_rate.unwrap_or(0.0)
        ),
        (Rate::Max, None) => "max".to_string(),
        (Rate::Factor(f), None) => format!("{f}"),
    };
    let security = enclave
        .map(|d| format!(" (DDS Security, enclave {})", d.display()))
        .unwrap_or_default();
    println!(
        "flapwing node: domain {domain}{security}, node {}, rate {rate}, decimation {}, topics {}, services {}{}",
        e.node,
        e.decimation,
        e.topics.join(" "),
        e.services.join(" "),
        foxglove
            .map(|a| format!(", serving Foxglove on ws://{a}"))
            .unwrap_or_default()
    );
}

fn print_foxglove(r: &LiveReport) {
    let pct = |cpu: Option<f64>| match cpu {
        Some(c) if r.seconds > 0.0 => format!("{:.1} %", 100.0 * c / r.seconds),
        _ => "n/a".into(),
    };
    let s = &r.stats;
    println!(
        "flapwing node: Foxglove on ws://{}: {} connection(s), {} messages sent, {} dropped for slow clients; \
         {} commands taken, {} refused; {} service calls succeeded, {} failed; CPU over {:.1} s: process {}, server thread {} of a core",
        r.addr,
        s.connections,
        r.sent,
        s.dropped,
        s.commands_taken,
        s.commands_refused,
        s.services_succeeded,
        s.services_failed,
        r.seconds,
        pct(r.cpu_process_s),
        pct(r.cpu_server_thread_s)
    );
    for c in &s.clients {
        println!(
            "  client {}: {} subscriptions, {} dropped{}",
            c.id,
            c.subscriptions,
            c.dropped,
            if c.connected { "" } else { " (gone)" }
        );
    }
}

fn print_summary(run: &NodeRun) {
    let s = &run.summary;
    let p = &s.published;
    let published: Vec<String> = Stream::ALL
        .iter()
        .filter(|st| !st.received())
        .map(|st| format!("{} {}", st.topic("~").trim_start_matches("~/"), p.sent(*st)))
        .collect();
    println!(
        "flapwing node: stopped after {:.2} s: {} steps ({:.3} simulated s, RTF {:.3}), {} wingbeats \
         ({} not published: over {} per second), {} divergences; published {} (errors {}; statuses retried {}, unsent {}); dropped samples {} wingbeats {} statuses {} \
         commands {}; refused commands {}; unread commands {}; {} service calls; loop {} ticks, {} overruns, {} backlog skips, {} backpressure ticks, jitter p50 {:.0} us p99 {:.0} us \
         max {:.0} us",
        s.wall_seconds,
        s.steps,
        s.sim_seconds,
        s.sim_seconds / s.wall_seconds.max(1e-9),
        s.wingbeats,
        s.wingbeats_thinned,
        WINGBEATS_PER_SECOND,
        s.divergences,
        published.join(" "),
        p.errors,
        p.status_retries,
        p.statuses_unsent,
        s.samples_dropped,
        s.wingbeats_dropped,
        s.statuses_dropped,
        s.commands_dropped,
        s.commands_refused,
        s.commands_unread,
        s.service_calls,
        s.ticks,
        s.overruns,
        s.rebases,
        s.backpressure,
        s.jitter_p50_us,
        s.jitter_p99_us,
        s.jitter_max_us
    );
    let path: Vec<String> = CommandPathSpan::ALL
        .iter()
        .zip(s.command_path_max_ms)
        .map(|(span, ms)| format!("{} {ms:.3}", span.key()))
        .collect();
    println!(
        "flapwing node: command path (since start): {}",
        path.join(" ")
    );
    if let Some(h) = &s.hil {
        print_hil(h);
    }
    if let Some(r) = &run.recording {
        print_recording(r);
    }
    if let Some(f) = &run.foxglove {
        print_foxglove(f);
    }
}

fn print_hil(h: &HilSummary) {
    let c = &h.counters;
    let counts: Vec<String> = flapwing::hil::Counters::NAMES
        .iter()
        .zip(c.values())
        .filter(|(_, v)| *v > 0)
        .map(|(n, v)| format!("{n} {v}"))
        .collect();
    println!(
        "flapwing node: hil {}: {} ticks ({:.3} simulated s); frames: {}; lost events {}, send errors {}, ~/drive dropped {}{}",
        h.link,
        h.ticks,
        h.sim_seconds,
        if counts.is_empty() {
            "none".to_string()
        } else {
            counts.join(", ")
        },
        h.events_dropped,
        h.send_errors,
        h.drives_dropped,
        h.link_error
            .as_ref()
            .map(|e| format!("; LINK FAILED: {e}"))
            .unwrap_or_default()
    );
}

fn print_recording(r: &Recording) {
    let Some(report) = &r.report else {
        let why = r.start_error.as_deref().unwrap_or("unknown reason");
        println!("flapwing node: not recorded: {why}");
        return;
    };
    let topics: Vec<String> = r
        .per_topic
        .iter()
        .map(|(t, file, sent)| {
            if file == sent {
                format!("{t} {file}")
            } else {
                format!("{t} {file} of {sent}")
            }
        })
        .collect();
    let verdict = if r.complete() {
        "complete: every message published or received is in the file".to_string()
    } else {
        format!(
            "INCOMPLETE: {} lost{}",
            report.lost,
            report
                .error
                .as_ref()
                .map(|e| format!(" ({e})"))
                .unwrap_or_default()
        )
    };
    let files = if report.files.len() > 1 {
        format!(" in {} files and metadata.yaml", report.files.len())
    } else {
        String::new()
    };
    println!(
        "flapwing node: recorded {}{files} ({:.2} MB, {} messages, {} flushes): {}; {}",
        report.path.display(),
        report.bytes as f64 / 1e6,
        report.written,
        report.flushes,
        topics.join(" "),
        verdict
    );
}

/// glibc's arenas for the node's threads: the default (eight per core) let a day's run hold
/// megabytes of partly used pages (docs/soak.md); two keep DDS's threads apart from the rest.
const NODE_ARENAS: u16 = 2;

pub fn run(args: Args) -> Result<()> {
    flapwing::heap::limit_arenas(NODE_ARENAS); // before any thread starts
    let mut params = WingParameters::default();
    let mut actuator = ActuatorParams::default();
    if let Some(path) = &args.params {
        let file = ParamsFile::load(path)?;
        let mut run = RunOptions::default();
        let origin = path.display().to_string();
        file.apply(&mut params, &mut run, &origin)?;
        actuator = file.actuator(&origin)?;
    }
    let hil = args.hil.setup(actuator)?;
    if hil.is_some() && args.rate != Rate::Factor(1.0) {
        bail!(
            "--rate does not apply with --hil: the wall clock at --control-rate, or the board's \
             frames in --lockstep, set the pace"
        );
    }
    let mut engine = EngineConfig::default();
    if let Some(n) = args.steps_per_beat {
        engine.steps_per_beat = n;
        engine.validate().context("--steps-per-beat")?;
    }
    if !(args.publish_rate.is_finite() && args.publish_rate > 0.0) {
        bail!(
            "--publish-rate {} must be a number > 0",
            Readable(args.publish_rate)
        );
    }
    let duration = match args.duration {
        None => None,
        Some(d) if d.is_finite() && d >= 0.0 => Some(Duration::from_secs_f64(d)),
        Some(d) => bail!(
            "--duration {} must be a number of seconds >= 0",
            Readable(d)
        ),
    };
    let foxglove = args.foxglove.server()?;
    let domain = domain_id()?;
    let enclave = security(args.enclave.as_deref())?;
    let config = NodeConfig {
        name: args.name,
        namespace: args.namespace,
        domain_id: domain,
        enclave,
        params,
        engine,
        rate: args.rate,
        publish_rate: args.publish_rate,
        duration,
        sinks: Default::default(),
        hil,
    };
    let record = args
        .record
        .config(args.record.record.as_ref())?
        .map(|config| RecordSetup {
            config,
            extra: vec![(
                "command_line",
                std::env::args().collect::<Vec<_>>().join(" "),
            )],
        });
    let stop = shutdown::install();
    let rate = config.rate;
    let hil = config.hil.clone();
    let enclave = config.enclave.clone();
    let run = flapwing::app::node::run(config, record, foxglove, stop, |e, f| {
        print_start(e, f, domain, enclave.as_deref(), rate, hil.as_ref())
    })
    .context("ROS 2 node")?;
    print_summary(&run);
    Ok(())
}
