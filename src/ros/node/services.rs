//! `~/reset`, `~/pause` and `~/resume` (std_srvs/Trigger), and the `~/command` subscription:
//! each a task that hands its change to the [`Controller`] and awaits the loop's answer, so
//! that no request waits inside another's.

use super::command_input::{self, CommandDecoder, Inbound, InputCounts, Unread, WriterTypes};
use super::command_timing::{CommandTiming, Maxima, Span, TakeStalls, lag_ns};
use super::wall_ns;
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::msgs::{self as m};
use crate::realtime::control::{Change, Controller};
use crate::realtime::requests;
use crate::realtime::runtime::Telemetry;
use futures::StreamExt;
use ros2_client::dds::rustdds::{DomainParticipant, GUID};
use ros2_client::{Server, Subscription};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

pub(super) use crate::realtime::requests::Trigger;

/// Shared by the service tasks.
pub(super) struct Services {
    pub controller: Arc<Controller>,
    pub telemetry: Arc<Telemetry>,
    pub participant: DomainParticipant,
    /// Requests answered.
    pub served: AtomicU64,
}

impl Services {
    /// The request through the path every front end shares ([`requests::trigger`]).
    async fn handle(&self, kind: Trigger) -> m::TriggerResponse {
        let (success, message) =
            match requests::trigger(&self.controller, &self.telemetry, kind).await {
                Ok(m) => (true, m),
                Err(m) => (false, m),
            };
        m::TriggerResponse { success, message }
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

/// `~/command`: every WingCommand that passes the checks of [`command_input`] to the
/// controller (to the sinks first); the others counted in `refusals`.
pub(super) async fn commands(
    sub: Subscription<Inbound>,
    controller: Arc<Controller>,
    sinks: Arc<Fanout>,
    dropped: Arc<AtomicU64>,
    refusals: Arc<InputCounts>,
    mut writers: WriterTypes,
    timing: Arc<CommandTiming>,
) {
    let stream = sub.async_stream_with(CommandDecoder);
    let mut stream = std::pin::pin!(stream);
    let mut unread = Unread::default();
    let mut stalls = TakeStalls::default();
    while let Some(next) = stream.next().await {
        match next {
            Ok((Inbound(checked), info)) => {
                let now = wall_ns();
                let sent = info.source_timestamp().map(|t| t.to_nanos());
                let received = info.received_timestamp().map(|t| t.to_nanos());
                time_take(&timing.maxima, &mut stalls, sent, received, now);
                let from = GUID::from(info.publisher_gid());
                Unread::count(&refusals, unread.seen(from, info.sequence_number()));
                match writers.check(from).and(checked) {
                    Ok(cmd) => {
                        sinks.record(Stream::Command, &cmd, sent.unwrap_or(now), now);
                        let change = Change::Command(cmd.coefficients());
                        let noted = controller.submit_noting(change, |t| timing.takes.put(t, now));
                        if !noted.queued {
                            dropped.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    Err(refusal) => command_input::refuse(&refusals, refusal.kind(), &refusal),
                }
            }
            Err(e) => match command_input::read_error_kind(&e) {
                Some(kind) => {
                    unread.without_number();
                    command_input::refuse(&refusals, kind, &e)
                }
                None => log::warn!("~/command: {e}"),
            },
        }
    }
    log::error!("~/command: the subscription's stream ended");
}

/// The spans of one take at `now` of a sample sent at `sent` and received by the reader at
/// `received` (either unknown: those spans not measured).
fn time_take(
    maxima: &Maxima,
    stalls: &mut TakeStalls,
    sent: Option<i64>,
    received: Option<i64>,
    now: i64,
) {
    if let Some(sent) = sent {
        maxima.record(Span::Take, lag_ns(sent, now));
        if let Some(received) = received {
            maxima.record(Span::Receive, lag_ns(sent, received));
        }
    }
    if let Some(received) = received {
        maxima.record(Span::TakeStall, stalls.taken(received, now));
    }
}
