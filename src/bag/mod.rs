//! MCAP recordings in the ROS 2 profile: what the node and `simulate` write, and what
//! `replay`, `inspect`, `export` and `repair` read. No ROS here: the DDS shell of `replay` is in
//! [`crate::ros`].
//!
//! - [`msgdef`]: the `.msg` language and the `ros2msg` schema layout;
//! - [`schema`]: the `.msg` text of every type the project records;
//! - [`qos`]: `offered_qos_profiles` text;
//! - [`writer`]: the MCAP writer (ros2 profile, lazy channels, timed flushes);
//! - [`recorder`]: the writer on its own thread, fed by a channel, flushing on a timer;
//! - [`topics`]: the topics the project records and their types and QoS.

pub mod msgdef;
pub mod qos;
pub mod recorder;
pub mod schema;
pub mod topics;
pub mod writer;

use thiserror::Error;

/// What can go wrong writing or reading a recording.
#[derive(Debug, Error)]
pub enum BagError {
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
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
}
