//! Where the node's streams go besides DDS: every message the node publishes and every command
//! and parameter change it receives is encoded once ([`super::cdr`]) and offered to each
//! subscribed [`Sink`] (the recorder, and later a Foxglove server or a HIL log). A sink never
//! blocks the caller: it queues or drops, and the [`Fanout`] counts what it dropped. Subscribing
//! and unsubscribing swap a shared list, so the senders (the publisher thread, the ROS tasks)
//! never wait for them. The loop thread never calls any of this.

use super::cdr::{self, CdrError};
use super::streams::Stream;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};

/// One message as every sink sees it.
#[derive(Debug, Clone)]
pub struct Record {
    pub stream: Stream,
    /// When it was sent (ns since the Unix epoch).
    pub publish_ns: i64,
    /// When it was received, or came back from DDS (ns since the Unix epoch).
    pub log_ns: i64,
    /// CDR with its encapsulation header, shared by all sinks.
    pub data: Arc<[u8]>,
}

/// A sink's line on `/diagnostics` (levels as `diagnostic_msgs/DiagnosticStatus`).
#[derive(Debug, Clone, PartialEq)]
pub struct SinkStatus {
    pub level: u8,
    pub message: String,
    pub values: Vec<(&'static str, String)>,
}

/// Something that takes the node's streams. Called from several threads at once.
pub trait Sink: Send + Sync {
    /// Short and stable: the diagnostics line is named after it (`flapwing: recorder`).
    fn name(&self) -> &str;
    /// Whether `stream` is wanted now (nothing is encoded for a stream no sink wants).
    fn wants(&self, _stream: Stream) -> bool {
        true
    }
    /// Takes one record without blocking; false if it was dropped.
    fn offer(&self, record: &Record) -> bool;
    /// A message of `stream` that could not be encoded (so a sink that counts can tell).
    fn lost(&self, _stream: Stream) {}
    /// How it is doing, for `/diagnostics`; None: no line.
    fn status(&self) -> Option<SinkStatus> {
        None
    }
}

/// What [`Fanout::subscribe`] returns, for [`Fanout::unsubscribe`] and the counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SinkId(u64);

struct Subscriber {
    id: SinkId,
    sink: Arc<dyn Sink>,
    offered: AtomicU64,
    dropped: AtomicU64,
}

/// Records offered to a sink and those it dropped (or that failed to encode).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SinkCounts {
    pub offered: u64,
    pub dropped: u64,
}

/// The subscribed sinks. Cheap to share (`Arc<Fanout>`); every method takes `&self`.
#[derive(Default)]
pub struct Fanout {
    subscribers: RwLock<Arc<[Arc<Subscriber>]>>,
    next_id: AtomicU64,
    encode_errors: AtomicU64,
}

impl std::fmt::Debug for Fanout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.list().iter().map(|s| s.sink.name().into()).collect();
        f.debug_struct("Fanout").field("sinks", &names).finish()
    }
}

/// A message encoded for the sinks that wanted its stream when [`Fanout::encode`] ran.
pub struct Encoded {
    stream: Stream,
    targets: Arc<[Arc<Subscriber>]>,
    /// None: no sink wanted it (nothing was encoded).
    data: Option<Result<Arc<[u8]>, CdrError>>,
}

impl Fanout {
    pub fn new() -> Self {
        Self::default()
    }

    fn list(&self) -> Arc<[Arc<Subscriber>]> {
        match self.subscribers.read() {
            Ok(l) => l.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    fn replace(&self, f: impl FnOnce(&[Arc<Subscriber>]) -> Vec<Arc<Subscriber>>) {
        let mut guard = match self.subscribers.write() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        };
        *guard = f(&guard).into();
    }

    /// Adds a sink: it gets every record offered from now on.
    pub fn subscribe(&self, sink: Arc<dyn Sink>) -> SinkId {
        let id = SinkId(self.next_id.fetch_add(1, Ordering::Relaxed));
        let sub = Arc::new(Subscriber {
            id,
            sink,
            offered: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
        });
        self.replace(|old| old.iter().cloned().chain([sub]).collect());
        id
    }

    /// Removes a sink; its counts until now. None if it was not subscribed.
    pub fn unsubscribe(&self, id: SinkId) -> Option<SinkCounts> {
        let gone = self.list().iter().find(|s| s.id == id).map(counts)?;
        self.replace(|old| old.iter().filter(|s| s.id != id).cloned().collect());
        Some(gone)
    }

    /// Records offered to and dropped by a subscribed sink.
    pub fn counts(&self, id: SinkId) -> Option<SinkCounts> {
        self.list().iter().find(|s| s.id == id).map(counts)
    }

    /// The statuses of the subscribed sinks that report one, as (name, status), in order of
    /// subscription.
    pub fn statuses(&self) -> Vec<(String, SinkStatus)> {
        self.list()
            .iter()
            .filter_map(|s| s.sink.status().map(|st| (s.sink.name().to_owned(), st)))
            .collect()
    }

    /// True if some sink wants `stream` (to skip building a message nobody takes).
    pub fn wants(&self, stream: Stream) -> bool {
        self.list().iter().any(|s| s.sink.wants(stream))
    }

    /// Messages that failed to encode so far.
    pub fn encode_errors(&self) -> u64 {
        self.encode_errors.load(Ordering::Relaxed)
    }

    /// Encodes `msg` once, if some sink wants `stream` (before the message is handed to DDS,
    /// which takes it by value).
    pub fn encode<M: serde::Serialize>(&self, stream: Stream, msg: &M) -> Encoded {
        let targets = self.list();
        let data = targets
            .iter()
            .any(|s| s.sink.wants(stream))
            .then(|| cdr::encode(msg).map(Arc::from));
        Encoded {
            stream,
            targets,
            data,
        }
    }

    /// Offers an encoded message, with the times it was sent and received, to the sinks that
    /// wanted it.
    pub fn deliver(&self, encoded: Encoded, publish_ns: i64, log_ns: i64) {
        let Encoded {
            stream,
            targets,
            data,
        } = encoded;
        let Some(data) = data else { return };
        let wanting = targets.iter().filter(|s| s.sink.wants(stream));
        match data {
            Ok(data) => {
                let record = Record {
                    stream,
                    publish_ns,
                    log_ns,
                    data,
                };
                for s in wanting {
                    s.offered.fetch_add(1, Ordering::Relaxed);
                    if !s.sink.offer(&record) {
                        s.dropped.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
            Err(e) => {
                if self.encode_errors.fetch_add(1, Ordering::Relaxed) == 0 {
                    log::error!("{stream:?} message not encoded for the sinks: {e}");
                }
                for s in wanting {
                    s.offered.fetch_add(1, Ordering::Relaxed);
                    s.dropped.fetch_add(1, Ordering::Relaxed);
                    s.sink.lost(stream);
                }
            }
        }
    }

    /// [`Fanout::encode`] then [`Fanout::deliver`]: a message not published through DDS here
    /// (one received, or queued behind a failed write).
    pub fn record<M: serde::Serialize>(
        &self,
        stream: Stream,
        msg: &M,
        publish_ns: i64,
        log_ns: i64,
    ) {
        let e = self.encode(stream, msg);
        self.deliver(e, publish_ns, log_ns);
    }
}

fn counts(s: &Arc<Subscriber>) -> SinkCounts {
    SinkCounts {
        offered: s.offered.load(Ordering::Relaxed),
        dropped: s.dropped.load(Ordering::Relaxed),
    }
}

/// A sink that queues records for a consumer of its own (a thread or a tokio task), up to
/// `capacity`: when the consumer falls behind, new records are dropped, never waited for.
pub struct QueueSink {
    name: String,
    streams: Vec<Stream>,
    tx: tokio::sync::mpsc::Sender<Record>,
}

impl QueueSink {
    /// A queue of `capacity` records of `streams` (all of them if empty), and its receiving end
    /// (`recv().await` in a task, `blocking_recv()` on a thread).
    pub fn new(
        name: &str,
        streams: &[Stream],
        capacity: usize,
    ) -> (Arc<Self>, tokio::sync::mpsc::Receiver<Record>) {
        let (tx, rx) = tokio::sync::mpsc::channel(capacity.max(1));
        let sink = Self {
            name: name.to_owned(),
            streams: streams.to_vec(),
            tx,
        };
        (Arc::new(sink), rx)
    }
}

impl Sink for QueueSink {
    fn name(&self) -> &str {
        &self.name
    }
    fn wants(&self, stream: Stream) -> bool {
        !self.tx.is_closed() && (self.streams.is_empty() || self.streams.contains(&stream))
    }
    fn offer(&self, record: &Record) -> bool {
        self.tx.try_send(record.clone()).is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs as m;
    use std::sync::Mutex;

    /// Keeps what it is offered.
    #[derive(Default)]
    struct Keep {
        got: Mutex<Vec<Record>>,
        only: Option<Stream>,
    }
    impl Sink for Keep {
        fn name(&self) -> &str {
            "keep"
        }
        fn wants(&self, s: Stream) -> bool {
            self.only.is_none_or(|o| o == s)
        }
        fn offer(&self, r: &Record) -> bool {
            self.got.lock().expect("lock").push(r.clone());
            true
        }
    }

    fn command(k: f64) -> m::WingCommand {
        m::WingCommand {
            k_phi: k,
            ..m::WingCommand::default()
        }
    }

    #[test]
    fn every_sink_gets_the_same_bytes_encoded_once() {
        let f = Fanout::new();
        let (a, b) = (Arc::new(Keep::default()), Arc::new(Keep::default()));
        f.subscribe(a.clone());
        f.subscribe(b.clone());
        f.record(Stream::Command, &command(2.0), 10, 20);
        let (ga, gb) = (a.got.lock().expect("a"), b.got.lock().expect("b"));
        assert_eq!(ga.len(), 1);
        assert!(
            Arc::ptr_eq(&ga[0].data, &gb[0].data),
            "one encoding, shared"
        );
        assert_eq!(
            &ga[0].data[..],
            &cdr::encode(&command(2.0)).expect("cdr")[..]
        );
        assert_eq!(
            (ga[0].stream, ga[0].publish_ns, ga[0].log_ns),
            (Stream::Command, 10, 20)
        );
    }

    #[test]
    fn nothing_is_encoded_for_a_stream_no_sink_wants() {
        let f = Fanout::new();
        assert!(f.encode(Stream::State, &command(1.0)).data.is_none());
        let only = Arc::new(Keep {
            only: Some(Stream::Command),
            ..Keep::default()
        });
        f.subscribe(only.clone());
        assert!(!f.wants(Stream::State) && f.wants(Stream::Command));
        assert!(f.encode(Stream::State, &command(1.0)).data.is_none());
        f.record(Stream::State, &command(1.0), 0, 0);
        f.record(Stream::Command, &command(1.0), 0, 0);
        assert_eq!(only.got.lock().expect("lock").len(), 1);
    }

    #[test]
    fn unsubscribed_sinks_get_nothing_more_and_keep_their_counts() {
        let f = Fanout::new();
        let a = Arc::new(Keep::default());
        let id = f.subscribe(a.clone());
        f.record(Stream::Command, &command(1.0), 0, 0);
        assert_eq!(
            f.unsubscribe(id),
            Some(SinkCounts {
                offered: 1,
                dropped: 0
            })
        );
        f.record(Stream::Command, &command(1.0), 0, 0);
        assert_eq!(a.got.lock().expect("lock").len(), 1);
        assert_eq!(f.unsubscribe(id), None);
        assert!(f.statuses().is_empty());
    }

    #[test]
    fn a_queue_that_falls_behind_drops_and_counts_without_blocking() {
        let f = Fanout::new();
        let (q, mut rx) = QueueSink::new("slow", &[Stream::Command], 4);
        let id = f.subscribe(q);
        // (Nobody reads: were an offer to wait for room, this would hang.)
        for i in 0..100 {
            f.record(Stream::Command, &command(f64::from(i)), i.into(), i.into());
            f.record(Stream::State, &command(0.0), 0, 0);
        }
        assert_eq!(
            f.counts(id),
            Some(SinkCounts {
                offered: 100,
                dropped: 96
            })
        );
        let first: Vec<i64> = std::iter::from_fn(|| rx.try_recv().ok())
            .map(|r| r.log_ns)
            .collect();
        assert_eq!(first, vec![0, 1, 2, 3], "the oldest are kept, in order");
        drop(rx);
        assert!(!f.wants(Stream::Command), "a closed queue wants nothing");
    }
}
