//! `~/reset`, `~/pause` and `~/resume` (std_srvs/Trigger), and the `~/command` subscription:
//! each a task that hands its change to the [`Controller`] and awaits the loop's answer, so
//! that no request waits inside another's.

use super::publishing::Sinks;
use super::wall_ns;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::control::{Change, Controller, Submitted};
use crate::realtime::runtime::Telemetry;
use ros2_client::dds::rustdds::{DomainParticipant, GUID};
use ros2_client::{Server, Subscription};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// The loop answers a change within a tick; this long is a loop that is not running.
pub(super) const ANSWER_TIMEOUT: Duration = Duration::from_millis(500);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Trigger {
    Reset,
    Pause,
    Resume,
}

impl Trigger {
    pub const ALL: [Trigger; 3] = [Trigger::Reset, Trigger::Pause, Trigger::Resume];

    pub fn name(self) -> &'static str {
        match self {
            Trigger::Reset => "reset",
            Trigger::Pause => "pause",
            Trigger::Resume => "resume",
        }
    }

    fn change(self) -> Change {
        match self {
            Trigger::Reset => Change::Reset,
            Trigger::Pause => Change::Pause,
            Trigger::Resume => Change::Resume,
        }
    }
}

/// Shared by the service tasks.
pub(super) struct Services {
    pub controller: Arc<Controller>,
    pub telemetry: Arc<Telemetry>,
    pub participant: DomainParticipant,
    /// Requests answered.
    pub served: AtomicU64,
}

fn fail(message: &str) -> m::TriggerResponse {
    m::TriggerResponse {
        success: false,
        message: message.into(),
    }
}

impl Services {
    pub async fn handle(&self, kind: Trigger) -> m::TriggerResponse {
        let paused = self.telemetry.paused.load(Ordering::Relaxed);
        match kind {
            Trigger::Pause if paused => return fail("already paused"),
            Trigger::Resume if !paused => return fail("not paused"),
            _ => {}
        }
        if !self.telemetry.running.load(Ordering::Relaxed) {
            return fail("the real-time loop is not running");
        }
        let Submitted { answer, queued } = self.controller.submit(kind.change());
        if !queued {
            return fail("control queue full");
        }
        let st = match tokio::time::timeout(ANSWER_TIMEOUT, answer).await {
            Ok(Ok(st)) => st,
            _ => return fail("the real-time loop did not answer within 500 ms"),
        };
        let what = match kind {
            Trigger::Reset => "reset to rest",
            Trigger::Pause => "paused",
            Trigger::Resume => "resumed",
        };
        m::TriggerResponse {
            success: true,
            message: format!("{what} at step {}", st.step),
        }
    }
}

/// Waits (bounded) until the participant has discovered the requester's reply reader on
/// `topic`: ros2-client answers at once, and a reply written before its reply writer has matched a
/// freshly created rclpy client's reader is lost (rclpy's `wait_for_service` only sees the
/// request side). A few milliseconds after discovery the local writer has matched it too.
async fn wait_for_reply_reader(
    dp: &DomainParticipant,
    topic: &str,
    requester: GUID,
    timeout: Duration,
) {
    let t0 = tokio::time::Instant::now();
    loop {
        let found = dp.discovered_readers().iter().any(|r| {
            r.reader_proxy.remote_reader_guid.prefix == requester.prefix
                && r.subscription_topic_data.topic_name() == topic
        });
        if found {
            tokio::time::sleep(Duration::from_millis(5)).await;
            return;
        }
        if t0.elapsed() > timeout {
            return;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
}

/// Serves one Trigger service: each request in a task of its own.
pub(super) async fn serve(
    server: Server<m::TriggerRequest, m::TriggerResponse>,
    kind: Trigger,
    services: Arc<Services>,
    reply_topic: String,
) {
    let server = Arc::new(server);
    loop {
        match server.async_receive_request().await {
            Ok((id, _req)) => {
                let (server, services, reply_topic) =
                    (server.clone(), services.clone(), reply_topic.clone());
                tokio::spawn(async move {
                    let resp = services.handle(kind).await;
                    services.served.fetch_add(1, Ordering::Relaxed);
                    let requester = GUID::from(id.writer_gid);
                    let dp = &services.participant;
                    wait_for_reply_reader(dp, &reply_topic, requester, Duration::from_secs(1))
                        .await;
                    if let Err(e) = server.async_send_response(id, resp).await {
                        log::warn!("~/{} response not sent: {e}", kind.name());
                    }
                });
            }
            Err(e) => log::warn!("bad ~/{} request: {e}", kind.name()),
        }
    }
}

/// `~/command`: every WingCommand to the controller (recorded and served to Foxglove first,
/// where they take it).
pub(super) async fn commands(
    sub: Subscription<m::WingCommand>,
    controller: Arc<Controller>,
    sinks: Sinks,
    dropped: Arc<AtomicU64>,
) {
    loop {
        match sub.async_take().await {
            Ok((cmd, info)) => {
                if sinks.wants(Stream::Command) {
                    let now = wall_ns();
                    let sent = info.source_timestamp().map(|t| t.to_nanos()).unwrap_or(now);
                    sinks.received(Stream::Command, &cmd, sent, now);
                }
                if !controller
                    .submit(Change::Command(cmd.coefficients()))
                    .queued
                {
                    dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
            Err(e) => log::warn!("bad WingCommand: {e}"),
        }
    }
}
