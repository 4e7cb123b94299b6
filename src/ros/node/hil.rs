//! The node's hardware-in-the-loop side (issue 12): the link, opened before the loop starts;
//! the `~/drive` subscription of the ROS link; the publisher's share (every frame to the
//! recorder, the replies on `~/sensors` for a ROS board, `/clock` in lockstep); and the link's
//! line on `/diagnostics`.

use super::publishing::send;
use super::{PublishCounters, wall_ns};
use crate::hil::convert;
use crate::hil::ring::{RingFeeder, ring_link};
use crate::hil::runtime::{HilEvent, HilTelemetry};
use crate::hil::session::Counters;
use crate::hil::{HilConfig, Link, LinkSpec, Mode, SerialLink, UdpLink};
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::DriveConfig;
use crate::ros::RosError;
use ros2_client::{Publisher, Subscription};
use rtrb::Consumer;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How the node runs with a board in the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct HilSetup {
    pub link: LinkSpec,
    /// Lockstep or wall clock, the watchdog, the encoder.
    pub config: HilConfig,
    /// The actuator the board drives and the control rate.
    pub drive: DriveConfig,
}

impl HilSetup {
    /// The link as `--hil` names it.
    pub fn link_name(&self) -> String {
        match &self.link {
            LinkSpec::Udp(a) => format!("udp://{a}"),
            LinkSpec::Serial { path, baud } => format!("serial://{}?baud={baud}", path.display()),
            LinkSpec::Ros => "ros".into(),
        }
    }

    /// What a recording's metadata says of the run (JSON): what a rerun rebuilds it from.
    pub fn metadata(&self) -> String {
        serde_json::json!({
            "link": self.link_name(),
            "config": self.config,
            "drive": self.drive,
        })
        .to_string()
    }
}

/// The link's loop-thread end, and the feeder of a ROS link.
pub(super) fn open_link(
    setup: &HilSetup,
) -> Result<(Box<dyn Link + Send>, Option<RingFeeder>), RosError> {
    let err = |source| RosError::Link {
        link: setup.link_name(),
        source,
    };
    Ok(match &setup.link {
        LinkSpec::Udp(addr) => (Box::new(UdpLink::bind(*addr).map_err(err)?), None),
        LinkSpec::Serial { path, baud } => {
            (Box::new(SerialLink::open(path, *baud).map_err(err)?), None)
        }
        LinkSpec::Ros => {
            let (link, feeder) = ring_link();
            (Box::new(link), Some(feeder))
        }
    })
}

/// `~/drive` (the ROS link): every DriveSample to the loop as the frame it carries.
pub(super) async fn drives(
    sub: Subscription<m::DriveSample>,
    mut feeder: RingFeeder,
    dropped: Arc<AtomicU64>,
) {
    loop {
        match sub.async_take().await {
            Ok((msg, _)) => {
                if !feeder.feed(convert::drive_frame(&msg).encode()) {
                    dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
            Err(e) => log::warn!("bad DriveSample: {e}"),
        }
    }
}

/// Events handled per [`HilSide::drain`], so that statuses never wait behind a long run.
const EVENTS_PER_DRAIN: usize = 512;

/// The publisher thread's share of the link.
pub(super) struct HilSide {
    pub events: Consumer<HilEvent>,
    /// `--hil ros`: the replies go out on `~/sensors`.
    pub sensors: Option<Publisher<m::SensorFrame>>,
    /// Lockstep: `/clock`.
    pub clock: Option<Publisher<m::Clock>>,
    pub telemetry: Arc<HilTelemetry>,
    /// The sensor frames' frame_id (the body frame).
    pub frame_id: String,
    pub last_clock_ns: i64,
    pub last_clock_at: Instant,
}

/// `/clock` at most this often.
const CLOCK_PERIOD: Duration = Duration::from_millis(1);

impl HilSide {
    /// Records and publishes what the loop made; true if there was anything.
    pub fn drain(&mut self, sinks: &Fanout, counts: &PublishCounters) -> bool {
        let mut any = false;
        for _ in 0..EVENTS_PER_DRAIN {
            let Ok(e) = self.events.pop() else { break };
            any = true;
            match e {
                HilEvent::Drive(r) => {
                    if sinks.wants(Stream::Drive) {
                        let msg = convert::drive_sample(&r);
                        sinks.record(Stream::Drive, &msg, r.arrival_ns, r.arrival_ns);
                    }
                }
                HilEvent::Sensor { stamp_ns, frame } => {
                    let msg = convert::sensor_msg(&frame, stamp_ns, &self.frame_id);
                    match &self.sensors {
                        Some(p) => {
                            send(p, Stream::Sensors, msg, sinks, counts);
                        }
                        // Sent on the link by the loop: counted and handed to the sinks here.
                        None => {
                            counts.attempt(Stream::Sensors);
                            counts.result(Stream::Sensors, true);
                            let now = wall_ns();
                            sinks.record(Stream::Sensors, &msg, now, now);
                        }
                    }
                }
            }
        }
        if let Some(p) = &self.clock {
            let ns = self.telemetry.sim_ns.load(Ordering::Relaxed);
            if ns != self.last_clock_ns && self.last_clock_at.elapsed() >= CLOCK_PERIOD {
                self.last_clock_ns = ns;
                self.last_clock_at = Instant::now();
                let msg = m::Clock {
                    clock: m::Time::from_nanos(ns),
                };
                send(p, Stream::Clock, msg, sinks, counts);
                any = true;
            }
        }
        any
    }
}

/// The link's line on `/diagnostics`.
pub(super) struct HilDiagnostics {
    pub telemetry: Arc<HilTelemetry>,
    pub setup: HilSetup,
    /// `~/drive` frames lost because the loop's ring was full (the ROS link).
    pub drives_dropped: Arc<AtomicU64>,
    pub last: Counters,
}

impl HilDiagnostics {
    /// ERROR while the watchdog holds the drive safe or the lockstep peer is quiet; WARN when
    /// frames were refused or the drive was cut since the last line.
    pub fn status(&mut self, node_name: &str) -> m::DiagnosticStatus {
        let t = &self.telemetry;
        let c = t.counters();
        let tripped = t.tripped.load(Ordering::Relaxed);
        let stalled = t.stalled.load(Ordering::Relaxed);
        let refused = c.refused() - self.last.refused();
        let cut = c.over_current - self.last.over_current;
        let diverged = c.diverged - self.last.diverged;
        let watchdog_ms = self.setup.config.watchdog * 1e3;
        let (level, message) = if tripped {
            (
                m::DiagnosticStatus::ERROR,
                format!(
                    "watchdog: no valid drive frame for {watchdog_ms:.0} ms, the drive is in its safe state"
                ),
            )
        } else if stalled {
            (
                m::DiagnosticStatus::ERROR,
                format!(
                    "lockstep: the board has sent no frame for {watchdog_ms:.0} ms (stalled peer); the wing waits"
                ),
            )
        } else if refused > 0 || cut > 0 || diverged > 0 {
            (
                m::DiagnosticStatus::WARN,
                format!(
                    "{refused} frame(s) refused, {cut} current-limit cut(s), {diverged} divergence(s) since the last report"
                ),
            )
        } else if c.received == 0 {
            (
                m::DiagnosticStatus::OK,
                "waiting for the board's first frame".into(),
            )
        } else {
            (m::DiagnosticStatus::OK, "OK".into())
        };
        self.last = c;
        let kv = |k: &str, v: String| m::KeyValue {
            key: k.into(),
            value: v,
        };
        let mode = match self.setup.config.mode {
            Mode::Lockstep => "lockstep",
            Mode::WallClock => "wall_clock",
        };
        let mut values = vec![
            kv("link", self.setup.link_name()),
            kv("mode", mode.into()),
            kv(
                "actuator",
                self.setup.drive.actuator.kind.name().to_string(),
            ),
            kv(
                "control_rate_hz",
                self.setup.drive.control_rate.unwrap_or(0.0).to_string(),
            ),
            kv("watchdog_ms", format!("{watchdog_ms}")),
            kv("watchdog_tripped", tripped.to_string()),
            kv("peer_stalled", stalled.to_string()),
            kv("ticks", t.ticks.load(Ordering::Relaxed).to_string()),
            kv(
                "sim_time_s",
                format!("{:.6}", t.sim_ns.load(Ordering::Relaxed) as f64 * 1e-9),
            ),
            kv("refused", c.refused().to_string()),
        ];
        for (name, v) in Counters::NAMES.iter().zip(c.values()) {
            values.push(kv(name, v.to_string()));
        }
        values.push(kv(
            "events_dropped",
            t.events_dropped.load(Ordering::Relaxed).to_string(),
        ));
        values.push(kv(
            "send_errors",
            t.send_errors.load(Ordering::Relaxed).to_string(),
        ));
        values.push(kv(
            "drives_dropped",
            self.drives_dropped.load(Ordering::Relaxed).to_string(),
        ));
        m::DiagnosticStatus {
            level,
            name: format!("{node_name}: hil link"),
            message,
            hardware_id: node_name.to_owned(),
            values,
        }
    }
}
