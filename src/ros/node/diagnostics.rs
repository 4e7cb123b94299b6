//! `/diagnostics` at 1 Hz, as a task: the real-time loop (rates, RTF, jitter, overruns, what
//! was dropped), each sink that reports (the recorder), and the solver (divergences, the
//! coefficients in force), `~/command`'s refused samples by kind and how long its samples took
//! to be taken and answered (`command_timing.rs`), and what discovery holds of
//! remote endpoints (so that a leak per endpoint shows as a count, not only as memory), and
//! the process's memory: resident, and the heap's live and free-held bytes (docs/soak.md).

use super::command_input::InputCounts;
use super::command_timing::{CommandTiming, Span};
use super::hil::HilDiagnostics;
use super::publishing::send;
use super::{PublishCounters, Stamper};
use crate::model::Coefficients;
use crate::msgs as m;
use crate::msgs::convert;
use crate::msgs::inbound::RefusalKind;
use crate::msgs::sink::{Fanout, SinkStatus};
use crate::msgs::streams::Stream;
use crate::realtime::ceiling::WINGBEATS_PER_SECOND;
use crate::realtime::control::Controller;
use crate::realtime::runtime::Telemetry;
use ros2_client::Publisher;
use ros2_client::dds::rustdds::DomainParticipant;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// The counters at the last publication (the figures are rates over the window since).
struct DiagWindow {
    at: Instant,
    ticks: u64,
    steps: u64,
    overruns: u64,
    divergences: u64,
    sim: f64,
    dropped: u64,
    refused: u64,
    unread: u64,
}

/// What the diagnostics task reads and where it publishes.
pub(super) struct Diagnostics {
    pub publisher: Publisher<m::DiagnosticArray>,
    pub node_name: String,
    pub telemetry: Arc<Telemetry>,
    pub controller: Arc<Controller>,
    pub counts: Arc<PublishCounters>,
    pub sinks: Arc<Fanout>,
    /// `~/command` samples refused, by kind.
    pub refusals: Arc<InputCounts>,
    /// The board's link, with a board in the loop.
    pub hil: Option<HilDiagnostics>,
    /// Publishes at once when notified (the watchdog has tripped, the peer stalled or resumed).
    pub wake: Arc<tokio::sync::Notify>,
    pub stamper: Stamper,
    /// The node's participant, whose discovery database is counted.
    pub participant: Option<DomainParticipant>,
    /// The `~/command` path's spans, on the `command input` line.
    pub timing: Option<Arc<CommandTiming>>,
    window: DiagWindow,
}

impl Diagnostics {
    pub fn new(
        publisher: Publisher<m::DiagnosticArray>,
        node_name: String,
        telemetry: Arc<Telemetry>,
        controller: Arc<Controller>,
        counts: Arc<PublishCounters>,
        sinks: Arc<Fanout>,
        refusals: Arc<InputCounts>,
    ) -> Self {
        Self {
            publisher,
            node_name,
            telemetry,
            controller,
            counts,
            sinks,
            refusals,
            hil: None,
            wake: Arc::new(tokio::sync::Notify::new()),
            stamper: Stamper::Wall,
            participant: None,
            timing: None,
            window: DiagWindow {
                at: Instant::now(),
                ticks: 0,
                steps: 0,
                overruns: 0,
                divergences: 0,
                sim: 0.0,
                dropped: 0,
                refused: 0,
                unread: 0,
            },
        }
    }

    /// With a board in the loop (`hil`), what wakes the task at once, and the stamps' clock.
    pub fn with_hil(
        mut self,
        hil: Option<HilDiagnostics>,
        wake: Arc<tokio::sync::Notify>,
        stamper: Stamper,
    ) -> Self {
        self.hil = hil;
        self.wake = wake;
        self.stamper = stamper;
        self
    }

    /// Counts the remote endpoints `participant` has discovered, on its own line.
    pub fn with_discovery(mut self, participant: DomainParticipant) -> Self {
        self.participant = Some(participant);
        self
    }

    /// Puts the `~/command` path's largest spans on the `command input` line.
    pub fn with_command_timing(mut self, timing: Arc<CommandTiming>) -> Self {
        self.timing = Some(timing);
        self
    }

    /// Publishes once a second, and at once when woken, until the task is aborted.
    pub async fn run(mut self) {
        let mut tick = tokio::time::interval_at(
            tokio::time::Instant::now() + Duration::from_secs(1),
            Duration::from_secs(1),
        );
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let wake = self.wake.clone();
        loop {
            tokio::select! {
                _ = tick.tick() => {}
                _ = wake.notified() => {}
            }
            self.publish();
        }
    }

    fn publish(&mut self) {
        let window = &self.window;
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
        let sink_lines = self
            .sinks
            .statuses()
            .into_iter()
            .map(|(name, st)| sink_status(&self.node_name, &name, st));
        let c: Coefficients = self.controller.in_force().coefficients;
        let loop_line = m::DiagnosticStatus {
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
                    "wingbeats_thinned",
                    Telemetry::get(&t.wingbeats_thinned).to_string(),
                ),
                kv("wingbeat_ceiling_hz", WINGBEATS_PER_SECOND.to_string()),
                kv(
                    "step_capacity_hz",
                    t.step_cost()
                        .map_or(0.0, |c| c.capacity())
                        .round()
                        .to_string(),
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
        };
        let solver_line = m::DiagnosticStatus {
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
        };
        let refused = self.refusals.total();
        let unread = self.refusals.unread();
        let mut input_line = input_status(
            &self.node_name,
            &self.refusals,
            refused - window.refused,
            unread - window.unread,
        );
        if let Some(timing) = &self.timing {
            input_line.values.extend(timing_values(timing));
        }
        let mut status = vec![loop_line];
        status.extend(sink_lines);
        status.push(solver_line);
        status.push(input_line);
        if let Some(h) = &mut self.hil {
            status.push(h.status(&self.node_name));
        }
        if let Some(dp) = &self.participant {
            status.push(discovery_status(&self.node_name, dp));
        }
        status.push(memory_status(&self.node_name));
        let msg = m::DiagnosticArray {
            header: convert::header(self.stamper.now_ns(), ""),
            status,
        };
        send(
            &self.publisher,
            Stream::Diagnostics,
            msg,
            &self.sinks,
            &self.counts,
        );
        self.window = DiagWindow {
            at: now,
            ticks,
            steps,
            overruns,
            divergences,
            sim,
            dropped,
            refused,
            unread,
        };
    }
}

/// `<node>: command input`: the `~/command` samples refused, by kind, and those sent but never
/// read; WARN while either grows.
fn input_status(
    node_name: &str,
    refusals: &InputCounts,
    new_refused: u64,
    new_unread: u64,
) -> m::DiagnosticStatus {
    let mut warnings = Vec::new();
    if new_refused > 0 {
        warnings.push(format!(
            "{new_refused} malformed or foreign ~/command sample(s) refused"
        ));
    }
    if new_unread > 0 {
        warnings.push(format!(
            "{new_unread} ~/command sample(s) sent but never read (a history overflowed)"
        ));
    }
    let (level, message) = if warnings.is_empty() {
        (m::DiagnosticStatus::OK, "OK".to_string())
    } else {
        (
            m::DiagnosticStatus::WARN,
            format!("WARN: {} since the last report", warnings.join("; ")),
        )
    };
    let mut values: Vec<m::KeyValue> = RefusalKind::ALL
        .iter()
        .map(|k| m::KeyValue {
            key: k.name().into(),
            value: refusals.get(*k).to_string(),
        })
        .collect();
    values.push(m::KeyValue {
        key: "refused".into(),
        value: refusals.total().to_string(),
    });
    values.push(m::KeyValue {
        key: "unread".into(),
        value: refusals.unread().to_string(),
    });
    m::DiagnosticStatus {
        level,
        name: format!("{node_name}: command input"),
        message,
        hardware_id: node_name.to_owned(),
        values,
    }
}

/// Each span's largest since the last report and since start, in ms (the window's reset).
fn timing_values(timing: &CommandTiming) -> Vec<m::KeyValue> {
    let ms = |ns: u64| format!("{:.3}", ns as f64 * 1e-6);
    Span::ALL
        .iter()
        .flat_map(|s| {
            [
                m::KeyValue {
                    key: s.key().into(),
                    value: ms(timing.maxima.end_window(*s)),
                },
                m::KeyValue {
                    key: format!("{}_since_start", s.key()),
                    value: ms(timing.maxima.since_start(*s)),
                },
            ]
        })
        .collect()
}

/// A sink's line on /diagnostics (`<node>: <sink>`, e.g. `flapwing: recorder`).
fn sink_status(node_name: &str, sink: &str, st: SinkStatus) -> m::DiagnosticStatus {
    m::DiagnosticStatus {
        level: st.level,
        name: format!("{node_name}: {sink}"),
        message: st.message,
        hardware_id: node_name.to_owned(),
        values: st
            .values
            .into_iter()
            .map(|(k, v)| m::KeyValue {
                key: k.into(),
                value: v,
            })
            .collect(),
    }
}

/// The built-in topics of endpoint discovery, whose caches RustDDS fills as clients come and go.
const SEDP_TOPICS: [&str; 3] = ["DCPSSubscription", "DCPSPublication", "DCPSTopic"];

/// `<node>: discovery`: the remote readers and writers discovered, the topic records (one per
/// remote endpoint or topic announcement of each user topic), the discovery readers' instances
/// and the endpoints kept for participants lost to their lease, which must fall back as
/// clients leave; and the samples the DDS caches of received data hold (all topics, and the
/// SEDP topics alone).
fn discovery_status(node_name: &str, dp: &DomainParticipant) -> m::DiagnosticStatus {
    let readers = dp.discovered_readers().len();
    let writers = dp.discovered_writers().len();
    let topic_records = dp.discovered_topics().len();
    let held = dp.cache_counts();
    let cached_samples: usize = held.cached_samples.iter().map(|(_, n)| n).sum();
    let sedp_samples: usize = held
        .cached_samples
        .iter()
        .filter(|(t, _)| SEDP_TOPICS.contains(&t.as_str()))
        .map(|(_, n)| n)
        .sum();
    let kv = |k: &str, v: usize| m::KeyValue {
        key: k.into(),
        value: v.to_string(),
    };
    m::DiagnosticStatus {
        level: m::DiagnosticStatus::OK,
        name: format!("{node_name}: discovery"),
        message: format!("{readers} remote readers, {writers} remote writers"),
        hardware_id: node_name.to_owned(),
        values: vec![
            kv("remote_readers", readers),
            kv("remote_writers", writers),
            kv("topic_records", topic_records),
            kv("discovery_instances", held.builtin_reader_instances),
            kv("attic_endpoints", held.attic_endpoints),
            kv("cached_samples", cached_samples),
            kv("sedp_samples", sedp_samples),
        ],
    }
}

/// `<node>: memory`: resident memory, and the heap's bytes in use and freed but held by
/// glibc's arenas, so that a growth tells live data (in use) from the allocator (free held).
fn memory_status(node_name: &str) -> m::DiagnosticStatus {
    let kv = |k: &str, v: u64| m::KeyValue {
        key: k.into(),
        value: v.to_string(),
    };
    let rss = resident_bytes();
    let mut values = vec![];
    if let Some(rss) = rss {
        values.push(kv("resident_bytes", rss));
    }
    let heap = crate::heap::figures();
    if let Some(h) = heap {
        values.push(kv("heap_in_use_bytes", h.in_use));
        values.push(kv("heap_free_held_bytes", h.free_held));
        values.push(kv("heap_arena_bytes", h.arenas));
    }
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    let message = match (rss, heap) {
        (Some(r), Some(h)) => format!(
            "{:.1} MiB resident, heap {:.1} MiB in use, {:.1} MiB free held",
            mib(r),
            mib(h.in_use),
            mib(h.free_held)
        ),
        (Some(r), None) => format!("{:.1} MiB resident", mib(r)),
        _ => "not measured here".to_owned(),
    };
    m::DiagnosticStatus {
        level: m::DiagnosticStatus::OK,
        name: format!("{node_name}: memory"),
        message,
        hardware_id: node_name.to_owned(),
        values,
    }
}

/// VmRSS of this process (/proc/self/status), where there is one.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
