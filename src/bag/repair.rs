//! `flapwing repair`: the readable part of a crashed (or any) MCAP file, rewritten as a
//! finished one, so that every reader accepts it (rosbag2, `rosbags` and Python's indexed
//! reader recover nothing from a file without a summary; see mcap-conventions.md).
//!
//! The output keeps the header profile, every schema and channel with its id and metadata, the
//! metadata and attachment records, and every readable message with its log time, publish time
//! and sequence, in zstd chunks with a full summary. It is written through the mcap crate's
//! writer directly (not [`super::writer::BagWriter`], which knows only the project's types), to a
//! temporary file renamed over OUT at the end, so a failed repair leaves no half-written OUT.
//!
//! Metadata records go first: the writer closes the open chunk for each, and the first chunk
//! must hold messages for rosbag2's C++ reader (mcap-conventions.md).

use super::BagError;
use super::reader::{Bag, Damage};
use mcap::records::{MessageHeader, Metadata};
use std::borrow::Cow;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct RepairReport {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The input was already a finished file.
    pub input_finished: bool,
    pub messages: u64,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub channels: usize,
    pub schemas: usize,
    pub metadata_records: usize,
    pub attachments: usize,
    /// What could not be read from the input, if anything.
    pub damage: Option<Damage>,
}

impl RepairReport {
    /// A sentence on what was lost: "nothing", or where the input stopped being readable.
    pub fn lost(&self) -> String {
        match &self.damage {
            None => "nothing".into(),
            Some(d) => format!(
                "{} bytes from byte {} on{} ({})",
                d.unreadable_bytes,
                d.offset,
                if d.in_chunk {
                    ", with the messages of that chunk"
                } else {
                    ""
                },
                d.reason
            ),
        }
    }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// True if `a` and `b` name the same file (or would: `b` may not exist yet).
fn same_file(a: &Path, b: &Path) -> bool {
    if a == b {
        return true;
    }
    let canon = |p: &Path| -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
            _ => std::env::current_dir().ok()?,
        };
        Some(parent.join(p.file_name()?))
    };
    matches!((canon(a), canon(b)), (Some(x), Some(y)) if x == y)
}

/// Copies the readable part of `bag` into a finished file at `output`.
pub fn repair_bag(bag: &Bag, output: &Path) -> Result<RepairReport, BagError> {
    if same_file(bag.path(), output) {
        return Err(BagError::Format(format!(
            "{}: the output must be a different file from the input",
            output.display()
        )));
    }
    let mut tmp_name = output
        .file_name()
        .map(|n| n.to_os_string())
        .ok_or_else(|| BagError::Format(format!("{}: not a file name", output.display())))?;
    tmp_name.push(".repair-partial");
    let tmp = output.with_file_name(tmp_name);
    // A finished file is read through its summary; if one of its chunks turns out unreadable,
    // read it again record by record, which keeps every chunk before the bad one.
    let rescanned;
    let mut bag = bag;
    let mut result = write_copy(bag, &tmp);
    if matches!(result, Err(Failure::Input(_))) && bag.damage().is_none() {
        rescanned = bag.rescanned()?;
        bag = &rescanned;
        result = write_copy(bag, &tmp);
    }
    let result = result.map_err(Failure::into_error).and_then(|messages| {
        std::fs::rename(&tmp, output).map_err(io_error(output))?;
        Ok(messages)
    });
    let messages = match result {
        Ok(n) => n,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    let span = bag.time_span();
    Ok(RepairReport {
        input: bag.path().to_path_buf(),
        output: output.to_path_buf(),
        input_finished: bag.is_finished(),
        messages,
        start_ns: span.map(|s| s.0),
        end_ns: span.map(|s| s.1),
        channels: bag.channels().count(),
        schemas: bag.schemas().count(),
        metadata_records: bag.metadata().len(),
        attachments: bag.attachments().len(),
        damage: bag.damage().cloned(),
    })
}

/// A failed copy: reading the input, or writing the output.
enum Failure {
    Input(BagError),
    Output(BagError),
}

impl Failure {
    fn into_error(self) -> BagError {
        match self {
            Failure::Input(e) | Failure::Output(e) => e,
        }
    }
}

fn write_copy(bag: &Bag, tmp: &Path) -> Result<u64, Failure> {
    let mut w = start(bag, tmp).map_err(Failure::Output)?;
    let mut n = 0u64;
    for m in bag.messages() {
        let m = m.map_err(Failure::Input)?;
        let header = MessageHeader {
            channel_id: m.channel.id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &m.data)
            .map_err(|e| Failure::Output(e.into()))?;
        n += 1;
    }
    finish(bag, w, tmp).map_err(Failure::Output)?;
    Ok(n)
}

type Out = mcap::Writer<BufWriter<std::fs::File>>;

/// Creates the output with the input's header, metadata records, schemas and channels.
fn start(bag: &Bag, tmp: &Path) -> Result<Out, BagError> {
    let file = std::fs::File::create(tmp).map_err(io_error(tmp))?;
    let header = bag.header();
    let mut w = mcap::WriteOptions::new()
        .profile(header.profile.clone())
        .library(if header.library.is_empty() {
            format!("flapwing {} repair", env!("CARGO_PKG_VERSION"))
        } else {
            format!(
                "{}; repaired by flapwing {}",
                header.library,
                env!("CARGO_PKG_VERSION")
            )
        })
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(4 << 20))
        .create(BufWriter::with_capacity(1 << 20, file))?;
    for m in bag.metadata() {
        w.write_metadata(&Metadata {
            name: m.name.clone(),
            metadata: m.entries.clone(),
        })?;
    }
    for s in bag.schemas() {
        w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)?;
    }
    for c in bag.channels() {
        let schema_id = c.schema.as_ref().map_or(0, |s| s.id);
        w.add_channel_with_id(c.id, schema_id, &c.topic, &c.message_encoding, &c.metadata)?;
    }
    Ok(w)
}

/// Attachments, the summary, the footer, and the bytes on disk.
fn finish(bag: &Bag, mut w: Out, tmp: &Path) -> Result<(), BagError> {
    for a in bag.attachments() {
        w.attach(&mcap::Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: Cow::Borrowed(&a.data),
        })?;
    }
    w.finish()?;
    let buf = w.into_inner();
    let file = buf.into_inner().map_err(|e| BagError::Io {
        path: tmp.to_path_buf(),
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io_error(tmp))?;
    Ok(())
}

/// Opens `input` and repairs it into `output` (refusing the same file).
pub fn repair(input: &Path, output: &Path) -> Result<RepairReport, BagError> {
    if same_file(input, output) {
        return Err(BagError::Format(format!(
            "{}: the output must be a different file from the input",
            output.display()
        )));
    }
    repair_bag(&Bag::open(input)?, output)
}
