//! `/diagnostics` at 1 Hz, as a task: the real-time loop (rates, RTF, jitter, overruns, what
//! was dropped), the recorder, and the solver (divergences, the coefficients in force). Lines at
//! WARN or ERROR also go to Foxglove's clients as server status messages.

use super::publishing::{Sinks, send};
use super::{PublishCounters, wall_ns};
use crate::model::Coefficients;
use crate::msgs as m;
use crate::msgs::convert;
use crate::msgs::streams::Stream;
use crate::realtime::control::Controller;
use crate::realtime::runtime::Telemetry;
use crate::ros::tap::Tap;
use ros2_client::Publisher;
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
}

/// What the diagnostics task reads and where it publishes.
pub(super) struct Diagnostics {
    pub publisher: Publisher<m::DiagnosticArray>,
    pub node_name: String,
    pub telemetry: Arc<Telemetry>,
    pub controller: Arc<Controller>,
    pub counts: Arc<PublishCounters>,
    pub sinks: Sinks,
    /// Why the recorder did not start, if it was asked to and failed.
    pub record_error: Option<String>,
    window: DiagWindow,
}

impl Diagnostics {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        publisher: Publisher<m::DiagnosticArray>,
        node_name: String,
        telemetry: Arc<Telemetry>,
        controller: Arc<Controller>,
        counts: Arc<PublishCounters>,
        sinks: Sinks,
        record_error: Option<String>,
    ) -> Self {
        Self {
            publisher,
            node_name,
            telemetry,
            controller,
            counts,
            sinks,
            record_error,
            window: DiagWindow {
                at: Instant::now(),
                ticks: 0,
                steps: 0,
                overruns: 0,
                divergences: 0,
                sim: 0.0,
                dropped: 0,
            },
        }
    }

    /// Publishes once a second until the task is aborted.
    pub async fn run(mut self) {
        let mut tick = tokio::time::interval_at(
            tokio::time::Instant::now() + Duration::from_secs(1),
            Duration::from_secs(1),
        );
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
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
        let c: Coefficients = self.controller.in_force().coefficients;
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
                recorder_status(
                    &self.node_name,
                    self.sinks.tap.as_ref(),
                    self.record_error.as_deref(),
                ),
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
        if let Some(live) = &self.sinks.live {
            live.diagnostics(&msg.status);
        }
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
        };
    }
}

/// The recorder's line on /diagnostics: OK, WARN when the writer falls behind (more than
/// one second of messages queued), ERROR after a write error or if it could not start.
fn recorder_status(
    node_name: &str,
    tap: Option<&Tap>,
    record_error: Option<&str>,
) -> m::DiagnosticStatus {
    let kv = |k: &str, v: String| m::KeyValue {
        key: k.into(),
        value: v,
    };
    let name = format!("{}: recorder", node_name);
    let Some(tap) = tap else {
        let (level, message) = match record_error {
            Some(e) => (m::DiagnosticStatus::ERROR, format!("not recording: {e}")),
            None => (m::DiagnosticStatus::OK, "not recording".to_string()),
        };
        return m::DiagnosticStatus {
            level,
            name,
            message,
            hardware_id: node_name.to_owned(),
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
        hardware_id: node_name.to_owned(),
        values: vec![
            kv("written", h.written().to_string()),
            kv("backlog", backlog.to_string()),
            kv("lost", h.lost().to_string()),
        ],
    }
}
