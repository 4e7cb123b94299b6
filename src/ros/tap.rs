//! The node's recording tap: every message the node publishes and every command and parameter
//! change it receives goes, CDR-encoded, to the [`Recorder`] thread (never from the loop thread:
//! the publisher and ROS threads call it). Also the metadata records of a recording: what
//! `replay --to-node` needs to rebuild the run (parameters, engine, software version).

use crate::bag::BagError;
use crate::bag::recorder::{RecordHandle, Recorder, RecorderConfig, TopicSpec};
use crate::bag::writer::{TopicId, cdr_bytes};
use crate::model::WingParameters;
use crate::msgs::streams::Stream;
use crate::realtime::EngineConfig;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

pub use crate::bag::{END_METADATA, RUN_METADATA};

/// Where the node's messages go when it records.
#[derive(Debug, Clone)]
pub struct Tap {
    handle: RecordHandle,
    /// The topic name of each stream.
    names: Arc<Vec<String>>,
    ids: [TopicId; Stream::ALL.len()],
    /// Messages handed to the recorder, per stream.
    counts: Arc<[AtomicU64; Stream::ALL.len()]>,
}

impl Tap {
    /// Records `msg` on `stream`: `publish_ns` when it was sent, `log_ns` when it was received
    /// (ns since the Unix epoch).
    pub fn record<M: serde::Serialize>(
        &self,
        stream: Stream,
        msg: &M,
        publish_ns: i64,
        log_ns: i64,
    ) {
        self.record_encoded(stream, cdr_bytes(msg), publish_ns, log_ns);
    }

    /// Records a message already encoded (or that failed to encode: counted as lost).
    pub fn record_encoded(
        &self,
        stream: Stream,
        data: Result<Vec<u8>, BagError>,
        publish_ns: i64,
        log_ns: i64,
    ) {
        self.counts[stream.index()].fetch_add(1, Ordering::Relaxed);
        match data {
            Ok(data) => {
                self.handle.record(
                    self.ids[stream.index()],
                    log_ns.max(0) as u64,
                    publish_ns.max(0) as u64,
                    data,
                );
            }
            Err(_) => self.handle.count_lost(),
        }
    }

    pub fn handle(&self) -> &RecordHandle {
        &self.handle
    }

    /// Messages handed to the recorder on `stream` so far.
    pub fn count(&self, stream: Stream) -> u64 {
        self.counts[stream.index()].load(Ordering::Relaxed)
    }
}

/// Everything a recording's first metadata record says about the run.
#[derive(Debug, Clone)]
pub struct RunInfo<'a> {
    /// What made the file: "node" or "simulate".
    pub source: &'a str,
    pub node: &'a str,
    pub params: &'a WingParameters,
    /// The fixed-step engine (the node); None for an adaptive offline run.
    pub engine: Option<&'a EngineConfig>,
    /// Free-form extras (rate, publish rate, protocol options...).
    pub extra: Vec<(&'static str, String)>,
}

/// The `flapwing` metadata record: software version, parameters in force at start (JSON, exact,
/// and the ROS 2 params layout for people), model options and engine configuration.
pub fn run_metadata(info: &RunInfo) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("software".into(), "flapwing".into());
    m.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    m.insert("source".into(), info.source.into());
    m.insert("node".into(), info.node.into());
    m.insert("wing_parameters".into(), json(info.params));
    m.insert("model_options".into(), json(&info.params.options));
    if let Some(e) = info.engine {
        m.insert("engine".into(), json(e));
    }
    m.insert("parameters_yaml".into(), params_yaml(info.params));
    for (k, v) in &info.extra {
        m.insert((*k).into(), v.clone());
    }
    m
}

/// The parameters in force as a params file in the ROS 2 layout (readable by `--params`).
pub fn params_yaml(p: &WingParameters) -> String {
    use crate::config::parameters::Value as P;
    let mut out = String::from("flapwing:\n  ros__parameters:\n");
    for (name, v) in crate::config::parameters::values(p) {
        let text = match v {
            P::Double(d) => format!("{d:?}"),
            P::Bool(b) => b.to_string(),
            P::String(s) => s,
            P::Integer(i) => i.to_string(),
            other => format!("{other:?}"),
        };
        out.push_str(&format!("    {name}: {text}\n"));
    }
    out
}

/// serde_json for the metadata values (plain structs: this does not fail in practice).
fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("\"unserialisable: {e}\""))
}

/// The topics of a node whose private namespace is `private`, in [`Stream::ALL`] order.
pub fn topics(private: &str) -> Vec<TopicSpec> {
    Stream::ALL
        .iter()
        .map(|s| (s.topic(private), s.type_name(), s.qos()))
        .collect()
}

/// (topic name, stream) of every stream of a tap, in [`Stream::ALL`] order.
pub fn topics_of(tap: &Tap) -> Vec<(String, Stream)> {
    tap.names.iter().cloned().zip(Stream::ALL).collect()
}

/// Starts the recorder with the node's topics and the run's metadata record.
pub fn start(
    config: RecorderConfig,
    private: &str,
    metadata: BTreeMap<String, String>,
) -> Result<(Recorder, Tap), BagError> {
    let (recorder, ids) = Recorder::start(
        config,
        &topics(private),
        &[(RUN_METADATA.to_string(), metadata)],
    )?;
    let ids: [TopicId; Stream::ALL.len()] = ids
        .try_into()
        .map_err(|_| BagError::Format("topic table and recorder disagree".into()))?;
    let tap = Tap {
        handle: recorder.handle(),
        names: Arc::new(Stream::ALL.iter().map(|s| s.topic(private)).collect()),
        ids,
        counts: Arc::new(std::array::from_fn(|_| AtomicU64::new(0))),
    };
    Ok((recorder, tap))
}
