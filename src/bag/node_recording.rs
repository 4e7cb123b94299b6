//! A node's recording: the [`Recorder`] with one topic per stream ([`Stream::ALL`]) and the run's
//! metadata record, taking the node's streams as a [`Sink`] (on the publisher thread and the ROS
//! tasks, never the loop thread); at the end, the node's own counts as the last metadata record
//! and the file's counts against them.

use super::BagError;
use super::recorder::{RecordHandle, Recorder, RecorderConfig, RecorderReport, TopicSpec};
use super::writer::TopicId;
use crate::msgs::DiagnosticStatus as D;
use crate::msgs::run_info::{END_METADATA, RUN_METADATA};
use crate::msgs::sink::{Record, Sink, SinkStatus};
use crate::msgs::streams::Stream;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// The name of the recorder's sink (and of its `/diagnostics` line).
pub const SINK_NAME: &str = "recorder";

/// A recorder backlog above this many messages (about a second of the node's output) shows as
/// WARN on `/diagnostics`.
const BACKLOG_WARN: u64 = 20_000;

/// The recorder as a sink of the node's streams.
#[derive(Debug)]
pub struct RecorderSink {
    handle: RecordHandle,
    ids: [TopicId; Stream::ALL.len()],
    /// Messages offered per stream (those that failed to encode too).
    offered: [AtomicU64; Stream::ALL.len()],
}

impl RecorderSink {
    /// Messages offered on `stream` so far.
    pub fn count(&self, stream: Stream) -> u64 {
        self.offered[stream.index()].load(Ordering::Relaxed)
    }
}

impl Sink for RecorderSink {
    fn name(&self) -> &str {
        SINK_NAME
    }
    fn offer(&self, r: &Record) -> bool {
        let i = r.stream.index();
        self.offered[i].fetch_add(1, Ordering::Relaxed);
        self.handle.record(
            self.ids[i],
            r.log_ns.max(0) as u64,
            r.publish_ns.max(0) as u64,
            r.data.clone(),
        )
    }
    fn lost(&self, stream: Stream) {
        self.offered[stream.index()].fetch_add(1, Ordering::Relaxed);
        self.handle.count_lost();
    }
    /// OK, WARN when the writer falls behind, ERROR after a write error.
    fn status(&self) -> Option<SinkStatus> {
        let h = &self.handle;
        let backlog = h.backlog();
        let (level, message) = match h.error() {
            Some(e) => (D::ERROR, e),
            None if backlog > BACKLOG_WARN => {
                (D::WARN, format!("writer behind: {backlog} messages queued"))
            }
            None => (D::OK, "recording".to_string()),
        };
        Some(SinkStatus {
            level,
            message,
            values: vec![
                ("written", h.written().to_string()),
                ("flushed", h.flushed().to_string()),
                ("backlog", backlog.to_string()),
                ("lost", h.lost().to_string()),
            ],
        })
    }
}

/// The recorder's `/diagnostics` line when there is no recording: OK if none was asked for,
/// ERROR with the reason if it could not start. Takes no stream.
#[derive(Debug)]
pub struct NotRecording {
    pub reason: Option<String>,
}

impl Sink for NotRecording {
    fn name(&self) -> &str {
        SINK_NAME
    }
    fn wants(&self, _stream: Stream) -> bool {
        false
    }
    fn offer(&self, _record: &Record) -> bool {
        false
    }
    fn status(&self) -> Option<SinkStatus> {
        let (level, message) = match &self.reason {
            Some(e) => (D::ERROR, format!("not recording: {e}")),
            None => (D::OK, "not recording".to_string()),
        };
        Some(SinkStatus {
            level,
            message,
            values: Vec::new(),
        })
    }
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
    /// A recording that never started.
    pub fn failed(start_error: String) -> Self {
        Self {
            report: None,
            start_error: Some(start_error),
            per_topic: Vec::new(),
        }
    }

    /// True if every message published or received is in the file.
    pub fn complete(&self) -> bool {
        self.report
            .as_ref()
            .is_some_and(|r| r.error.is_none() && r.lost == 0)
            && self.per_topic.iter().all(|(_, file, sent)| file == sent)
    }
}

/// The topics of a node whose private namespace is `private`, in [`Stream::ALL`] order.
pub fn topics(private: &str) -> Vec<TopicSpec> {
    Stream::ALL
        .iter()
        .map(|s| (s.topic(private), s.type_name(), s.qos()))
        .collect()
}

/// A running node recording.
pub struct NodeRecording {
    recorder: Recorder,
    sink: Arc<RecorderSink>,
    private: String,
}

impl NodeRecording {
    /// Creates the file with the node's topics and the run's metadata record (`metadata`).
    pub fn start(
        config: RecorderConfig,
        private: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<Self, BagError> {
        let (recorder, ids) = Recorder::start(
            config,
            &topics(private),
            &[(RUN_METADATA.to_string(), metadata)],
        )?;
        let ids: [TopicId; Stream::ALL.len()] = ids
            .try_into()
            .map_err(|_| BagError::Format("topic table and recorder disagree".into()))?;
        let sink = Arc::new(RecorderSink {
            handle: recorder.handle(),
            ids,
            offered: std::array::from_fn(|_| AtomicU64::new(0)),
        });
        Ok(Self {
            recorder,
            sink,
            private: private.to_owned(),
        })
    }

    /// The sink to subscribe to the node's streams.
    pub fn sink(&self) -> Arc<RecorderSink> {
        self.sink.clone()
    }

    /// Writes the end-of-run metadata record (per topic: `published(stream)` for what the node
    /// published, what this sink was offered for what it received), finishes the file and
    /// compares the file's counts with those.
    pub fn finish(self, published: impl Fn(Stream) -> u64) -> Recording {
        let sink = &self.sink;
        let sent = |s: Stream| {
            if s.received() {
                sink.count(s)
            } else {
                published(s)
            }
        };
        let end: BTreeMap<String, String> = Stream::ALL
            .iter()
            .map(|s| (s.topic(&self.private), sent(*s).to_string()))
            .collect();
        sink.handle.metadata(END_METADATA, end);
        let report = self.recorder.finish();
        let per_topic = Stream::ALL
            .iter()
            .zip(&report.counts)
            .map(|(s, c)| (s.topic(&self.private), c.messages, sent(*s)))
            .collect();
        Recording {
            report: Some(report),
            start_error: None,
            per_topic,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::reader::Bag;
    use crate::bag::writer::BagOptions;
    use crate::msgs as m;
    use crate::msgs::sink::Fanout;
    use std::time::Duration;

    #[test]
    fn a_node_recording_takes_the_fanned_out_streams_and_counts_them() {
        let path =
            std::env::temp_dir().join(format!("flapwing-noderec-{}-sink.mcap", std::process::id()));
        let config = RecorderConfig {
            path: path.clone(),
            options: BagOptions::default(),
            flush_interval: Duration::from_millis(10),
            split: Default::default(),
        };
        let meta = BTreeMap::from([("node".to_string(), "/flapwing".to_string())]);
        let rec = NodeRecording::start(config, "/flapwing", meta).expect("starts");
        let fanout = Fanout::new();
        fanout.subscribe(rec.sink());
        let cmd = m::WingCommand {
            k_psi: 3.0,
            ..m::WingCommand::default()
        };
        for i in 0..5 {
            fanout.record(Stream::Command, &cmd, i, i + 1);
        }
        fanout.record(Stream::Wingbeat, &m::WingbeatSummary::default(), 7, 8);
        let status = fanout.statuses();
        assert_eq!(status.len(), 1);
        assert_eq!(
            (status[0].0.as_str(), status[0].1.level),
            ("recorder", D::OK)
        );
        // The node says it published one wingbeat: the file agrees.
        let r = rec.finish(|s| u64::from(s == Stream::Wingbeat));
        assert!(r.complete(), "{r:?}");
        let bag = Bag::open(&path).expect("opens");
        let end = bag.metadata_record(END_METADATA).expect("end record");
        assert_eq!(end["/flapwing/command"], "5");
        assert_eq!(end["/flapwing/wingbeat"], "1");
        let first = bag.messages().next().expect("one").expect("readable");
        assert_eq!(first.topic(), "/flapwing/command");
        assert_eq!((first.publish_time, first.log_time), (0, 1));
        assert_eq!(
            crate::msgs::cdr::decode::<m::WingCommand>(&first.data).expect("decodes"),
            cmd
        );
        let _ = std::fs::remove_file(&path);
    }
}
