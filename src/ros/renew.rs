//! Renewal of a stuck reliable writer. RustDDS keeps a reliable writer's unacknowledged samples
//! for every matched reader until that reader's participant lease expires (Fast DDS: 20 s); a
//! subscriber that dies without a goodbye (SIGKILL) therefore fills the writer's history, and
//! every later write fails (`WhenFull::Fail`) for every reader of the topic, live ones included.
//! When writes on a topic have failed without a success for [`STUCK_AFTER`], the publisher
//! thread asks the main thread (which owns the `Node`) for a fresh writer on the same topic and
//! QoS, and swaps it in: the dead reader's proxy goes with the old writer, live readers match
//! the new one within milliseconds (a transient-local reader receives its history). At most one
//! renewal per topic per [`MIN_INTERVAL`], so a reader that is slow but alive cannot cause churn.

use super::RosError;
use super::messages::{self as m, RosMessage};
use crate::bag::topics::Stream;
use ros2_client::{Name, Node, Publisher};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Failing without a success for this long makes a writer stuck.
pub const STUCK_AFTER: Duration = Duration::from_millis(500);
/// No topic is renewed more often than this.
pub const MIN_INTERVAL: Duration = Duration::from_secs(5);

/// A fresh writer, for the streams that can get stuck (the reliable ones).
pub enum Fresh {
    Wingbeat(Publisher<m::WingbeatSummary>),
    CommandStatus(Publisher<m::CommandStatus>),
    Tf(Publisher<m::TFMessage>),
    Marker(Publisher<m::Marker>),
    Diagnostics(Publisher<m::DiagnosticArray>),
}

/// Per-stream write health, kept by the publisher thread.
pub struct Health {
    failing_since: [Option<Instant>; Stream::ALL.len()],
    last_request: [Option<Instant>; Stream::ALL.len()],
    requests: mpsc::Sender<Stream>,
    /// Writers replaced so far.
    pub renewals: u64,
}

impl Health {
    pub fn new(requests: mpsc::Sender<Stream>) -> Self {
        Self {
            failing_since: [None; Stream::ALL.len()],
            last_request: [None; Stream::ALL.len()],
            requests,
            renewals: 0,
        }
    }

    /// Records the outcome of one write on `stream`; asks for a fresh writer when it is stuck.
    pub fn record(&mut self, stream: Stream, ok: bool, now: Instant) {
        let i = stream.index();
        if ok {
            self.failing_since[i] = None;
            return;
        }
        let since = *self.failing_since[i].get_or_insert(now);
        let recent = self.last_request[i].is_some_and(|t| now - t < MIN_INTERVAL);
        if now - since >= STUCK_AFTER && !recent && renewable(stream) {
            self.last_request[i] = Some(now);
            let _ = self.requests.send(stream);
        }
    }

    /// A fresh writer was installed for `stream`.
    pub fn renewed(&mut self, stream: Stream) {
        self.failing_since[stream.index()] = None;
        self.renewals += 1;
    }
}

/// The streams whose writers are reliable (best-effort writes never fail for a slow reader).
pub fn renewable(stream: Stream) -> bool {
    matches!(
        stream,
        Stream::Wingbeat
            | Stream::CommandStatus
            | Stream::Tf
            | Stream::Marker
            | Stream::Diagnostics
    )
}

fn publisher<M: RosMessage>(
    node: &mut Node,
    topic: &Name,
    stream: Stream,
) -> Result<Publisher<M>, RosError> {
    let qos = super::qos::of(stream.qos());
    let t = node
        .create_topic(topic, M::type_name(), &qos)
        .map_err(|e| RosError::Dds(format!("create topic: {e:?}")))?;
    node.create_publisher(&t, Some(qos))
        .map_err(|e| RosError::Dds(format!("create publisher: {e:?}")))
}

/// A fresh writer for `stream` of the node whose private namespace is `private` (main thread).
pub fn make(node: &mut Node, stream: Stream, private: &str) -> Result<Fresh, RosError> {
    let full = stream.topic(private);
    let (ns, base) = super::split_name(&full);
    let name = Name::new(&ns, &base).map_err(|e| RosError::Name {
        name: full.clone(),
        reason: format!("{e:?}"),
    })?;
    Ok(match stream {
        Stream::Wingbeat => Fresh::Wingbeat(publisher(node, &name, stream)?),
        Stream::CommandStatus => Fresh::CommandStatus(publisher(node, &name, stream)?),
        Stream::Tf => Fresh::Tf(publisher(node, &name, stream)?),
        Stream::Marker => Fresh::Marker(publisher(node, &name, stream)?),
        Stream::Diagnostics => Fresh::Diagnostics(publisher(node, &name, stream)?),
        other => {
            return Err(RosError::Dds(format!(
                "{} is not a renewable stream",
                other.topic(private)
            )));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asks_once_when_stuck_and_not_again_too_soon() {
        let (tx, rx) = mpsc::channel();
        let mut h = Health::new(tx);
        let t0 = Instant::now();
        h.record(Stream::Wingbeat, false, t0);
        h.record(Stream::Wingbeat, false, t0 + Duration::from_millis(400));
        assert!(rx.try_recv().is_err(), "not stuck yet");
        h.record(Stream::Wingbeat, false, t0 + Duration::from_millis(600));
        assert_eq!(rx.try_recv().ok(), Some(Stream::Wingbeat));
        h.record(Stream::Wingbeat, false, t0 + Duration::from_secs(2));
        assert!(rx.try_recv().is_err(), "rate-limited");
        // A success resets the clock; best-effort streams are never renewed.
        h.record(Stream::Wingbeat, true, t0 + Duration::from_secs(3));
        h.record(Stream::State, false, t0);
        h.record(Stream::State, false, t0 + Duration::from_secs(10));
        assert!(rx.try_recv().is_err());
        h.record(Stream::Wingbeat, false, t0 + Duration::from_secs(6));
        h.record(Stream::Wingbeat, false, t0 + Duration::from_secs(7));
        assert_eq!(
            rx.try_recv().ok(),
            Some(Stream::Wingbeat),
            "again after MIN_INTERVAL"
        );
    }
}
