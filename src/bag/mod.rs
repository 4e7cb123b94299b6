//! MCAP recordings in the ROS 2 profile: what the node and `simulate` write, and what
//! `replay`, `inspect`, `export` and `repair` read. No ROS here (files only; the messages, their
//! CDR, the list of streams and the sink API are [`crate::msgs`]; `scripts/check-layers.sh`
//! checks that nothing here names [`crate::ros`] or ros2-client, and that [`crate::ros`] never
//! names this module): the node and `replay` are joined to DDS in [`crate::app`].
//!
//! - [`msgdef`]: the `.msg` language and the `ros2msg` schema layout;
//! - [`schema`]: the `.msg` text of every type the project records;
//! - [`qos`]: `offered_qos_profiles` text;
//! - [`writer`]: the MCAP writer (ros2 profile, lazy channels, timed flushes);
//! - [`recorder`]: the writer on its own thread, fed by a channel, flushing on a timer;
//! - [`node_recording`]: a node's recording, fed as a sink of its streams;
//! - [`dynamic`]: schema-driven CDR decoding into a `Value` tree, and its exact re-encoding;
//! - [`reader`]: opening any MCAP file, finished or crashed; [`summary`]: a finished file's
//!   end; [`scan`]: reading one record by record; [`messages`]: its messages, chunk by chunk;
//!   [`source`]: the file's bytes, read a piece at a time (memory bounded by a chunk);
//! - [`chunk`]: one chunk unpacked and its CRC checked; [`integrity`]: the section CRCs and
//!   what a damaged chunk is reported as;
//! - [`folder`]: a path as a recording, one file or a bag folder's files; [`parts`]: several
//!   files read as one recording;
//! - [`inspect`], [`export`], [`repair`]: what the commands of the same names compute;
//! - [`playlist`]: what `replay` sends (over DDS and Foxglove), and [`schedule`]: when it sends
//!   each message;
//! - [`simulation`]: an offline run written as a recording (`simulate --mcap`);
//! - [`rerun`]: a node recording's controls fed into a fresh engine and compared (`replay --to-node`).

pub mod chunk;
pub mod dynamic;
pub mod export;
pub mod folder;
mod framing;
pub mod inspect;
pub mod integrity;
pub mod messages;
pub mod msgdef;
pub mod node_recording;
pub mod parts;
pub mod playlist;
pub mod qos;
pub mod reader;
pub mod recorder;
pub mod repair;
pub mod rerun;
pub mod rosbag2;
pub mod scan;
pub mod schedule;
pub mod schema;
pub mod simulation;
pub mod source;
pub mod summary;
pub mod writer;

use thiserror::Error;

pub use crate::msgs::run_info::{END_METADATA, RUN_METADATA};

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
    #[error(transparent)]
    Cdr(#[from] crate::msgs::cdr::CdrError),
    #[error("{0}")]
    Format(String),
    /// A file a bag folder's `metadata.yaml` lists is not there.
    #[error("{}: listed in {} but missing", path.display(), listing.display())]
    MissingPart {
        path: std::path::PathBuf,
        listing: std::path::PathBuf,
    },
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
    /// A recorded hardware-in-the-loop configuration that cannot be rebuilt.
    #[error("recorded hardware-in-the-loop configuration: {0}")]
    RecordedHil(String),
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
    /// A chunk failed its CRC (or could not be unpacked): none of its messages was used.
    #[error("{}: {chunk}", path.display())]
    DamagedChunk {
        path: std::path::PathBuf,
        chunk: Box<integrity::DamagedChunk>,
    },
    /// Every chunk is whole, but the data section's CRC fails: a record outside the chunks'
    /// contents is damaged, which may be a metadata record a rerun takes its parameters from.
    #[error(
        "{}: the data section fails its CRC (recorded {recorded:08x}, computed {computed:08x}) although {} checked whole: a record outside the chunks' messages is damaged (the header, a metadata, schema or channel record, a chunk header or a message index)",
        path.display(),
        if *chunks == 1 { "its chunk was".to_owned() } else { format!("all {chunks} chunks were") }
    )]
    DataSection {
        path: std::path::PathBuf,
        recorded: u32,
        computed: u32,
        chunks: u64,
    },
    /// A finished file that cannot be read through: the rest of it from `damage.offset` on.
    #[error(
        "{}: unreadable from byte {} on ({} bytes), although its writer finished it: {}",
        path.display(),
        damage.offset,
        damage.unreadable_bytes,
        damage.reason
    )]
    Unreadable {
        path: std::path::PathBuf,
        damage: reader::Damage,
    },
}

impl BagError {
    /// True for damage found in a recording (exit code 1 at the command line), as opposed to a
    /// bad argument or an unreadable file.
    pub fn is_damage(&self) -> bool {
        matches!(
            self,
            BagError::DamagedChunk { .. }
                | BagError::DataSection { .. }
                | BagError::Unreadable { .. }
        )
    }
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
