//! MCAP recordings in the ROS 2 profile: what the node and `simulate` write, and what
//! `replay`, `inspect`, `export` and `repair` read. No ROS here (files only; the messages and
//! the list of streams are [`crate::msgs`], `scripts/check-layers.sh` checks that nothing here
//! names [`crate::ros`] or ros2-client): the DDS shell of `replay` is in [`crate::ros`].
//!
//! - [`msgdef`]: the `.msg` language and the `ros2msg` schema layout;
//! - [`schema`]: the `.msg` text of every type the project records;
//! - [`qos`]: `offered_qos_profiles` text;
//! - [`writer`]: the MCAP writer (ros2 profile, lazy channels, timed flushes);
//! - [`recorder`]: the writer on its own thread, fed by a channel, flushing on a timer;
//! - [`dynamic`]: schema-driven CDR decoding into a `Value` tree, and its exact re-encoding;
//! - [`reader`]: opening any MCAP file, finished or crashed, and iterating its messages;
//! - [`inspect`], [`export`], [`repair`]: what the commands of the same names compute;
//! - [`schedule`]: when `replay` sends each message;
//! - [`playback`]: what a replay plays (topics, window) and its clock;
//! - [`simulation`]: an offline run written as a recording (`simulate --mcap`);
//! - [`rerun`]: a node recording's controls fed into a fresh engine and compared (`replay --to-node`).

pub mod dynamic;
pub mod export;
pub mod inspect;
pub mod msgdef;
pub mod playback;
pub mod qos;
pub mod reader;
pub mod recorder;
pub mod repair;
pub mod rerun;
pub mod schedule;
pub mod schema;
pub mod simulation;
pub mod writer;

use thiserror::Error;

/// Name of the metadata record at the start of every recording the project writes: software
/// version, source, parameters in force, model options (and the engine, for the node).
pub const RUN_METADATA: &str = "flapwing";
/// Name of the metadata record a node recording ends with: messages published or received per
/// topic, as the node counted them.
pub const END_METADATA: &str = "flapwing.published";

/// What can go wrong writing or reading a recording.
#[derive(Debug, Error)]
pub enum BagError {
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The mcap crate's error, with its causes (e.g. the I/O error under a failed write) in
    /// the message, not as a source, so that a chain printer does not repeat them.
    #[error("MCAP: {}", chain(.0))]
    Mcap(mcap::McapError),
    #[error("recording to {}: {reason}", path.display())]
    Recording {
        path: std::path::PathBuf,
        reason: String,
    },
    #[error("message definition of {type_name}, line {line}: {reason}")]
    MessageDefinition {
        type_name: String,
        line: usize,
        reason: String,
    },
    #[error("no message definition for type {0}")]
    UnknownType(String),
    #[error("topic {topic} is declared as {declared}, not {requested}")]
    TopicType {
        topic: String,
        declared: String,
        requested: String,
    },
    #[error("no topic with id {0}")]
    UnknownTopic(usize),
    #[error("CDR encoding: {0}")]
    Encode(String),
    #[error("CDR decoding: {0}")]
    Decode(String),
    #[error("{0}")]
    Format(String),
    /// A metadata value that does not parse (the JSON error as the source).
    #[error("metadata {key}")]
    Metadata {
        key: &'static str,
        #[source]
        source: serde_json::Error,
    },
    /// A recorded message that does not decode.
    #[error("{topic} message {sequence}")]
    Message {
        topic: String,
        sequence: u32,
        #[source]
        source: Box<BagError>,
    },
    /// Recorded parameters the model rejects.
    #[error("recorded parameters")]
    RecordedModel(#[source] crate::model::ModelError),
    #[error("{path}: not an MCAP file: {reason}")]
    NotMcap {
        path: std::path::PathBuf,
        reason: String,
    },
    #[error("schema of {type_name}: {reason}")]
    Schema { type_name: String, reason: String },
    #[error("CDR payload of {type_name}, field {path}: {reason}")]
    Payload {
        type_name: String,
        path: String,
        reason: String,
    },
}

impl From<mcap::McapError> for BagError {
    fn from(e: mcap::McapError) -> Self {
        BagError::Mcap(e)
    }
}

/// An error and its causes, as one line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        cause = c.source();
    }
    out
}
