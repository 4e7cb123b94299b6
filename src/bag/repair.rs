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
//!
//! A chunk that fails its CRC (or cannot be unpacked) is dropped, wherever it is, finished file
//! or crashed, and the chunks after it are kept; the report lists each one dropped.

use super::BagError;
use super::integrity::{CrcCheck, DamagedChunk, skipped_summary};
use super::messages::ReadOptions;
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
    /// Where reading the input had to stop before its end, if it did.
    pub damage: Option<Damage>,
    /// The input's chunks that were damaged, left out.
    pub dropped_chunks: Vec<DamagedChunk>,
    /// Attachments left out because their CRC fails.
    pub dropped_attachments: Vec<String>,
    /// The input's data section CRC (invalid with any dropped chunk; invalid without one means
    /// a record outside the chunks is damaged, e.g. a metadata record copied as it reads).
    pub data_section: CrcCheck,
}

impl RepairReport {
    /// True if nothing of the input was lost or doubtful.
    pub fn whole(&self) -> bool {
        self.damage.is_none()
            && self.dropped_chunks.is_empty()
            && self.dropped_attachments.is_empty()
            && !self.data_section.is_invalid()
    }

    /// What was lost: "nothing", or where the input stopped being readable, and each chunk
    /// dropped (one per line after the first).
    pub fn lost(&self) -> String {
        let mut parts = Vec::new();
        if !self.dropped_chunks.is_empty() {
            parts.push(skipped_summary(&self.dropped_chunks));
            parts.extend(self.dropped_chunks.iter().map(|c| format!("  {c}")));
        }
        parts.extend(self.dropped_attachments.iter().cloned());
        if let Some(d) = &self.damage {
            parts.push(format!(
                "{} bytes from byte {} on{} ({})",
                d.unreadable_bytes,
                d.offset,
                if d.in_chunk {
                    ", with the messages of that chunk"
                } else {
                    ""
                },
                d.reason
            ));
        }
        if self.dropped_chunks.is_empty()
            && let CrcCheck::Invalid { recorded, computed } = self.data_section
        {
            parts.push(format!(
                "nothing from the chunks, but the data section fails its CRC (recorded {recorded:08x}, computed {computed:08x}): a record outside the chunks is damaged, and the header, metadata, schema and channel records were copied as they read"
            ));
        }
        if parts.is_empty() {
            "nothing".into()
        } else {
            parts.join("\n")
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
    let result = write_copy(bag, &tmp).and_then(|copied| {
        std::fs::rename(&tmp, output).map_err(io_error(output))?;
        Ok(copied)
    });
    let copied = match result {
        Ok(c) => c,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    let span = copied.span;
    Ok(RepairReport {
        input: bag.path().to_path_buf(),
        output: output.to_path_buf(),
        input_finished: bag.is_finished(),
        messages: copied.messages,
        start_ns: span.map(|s| s.0),
        end_ns: span.map(|s| s.1),
        channels: bag.channels().count(),
        schemas: bag.schemas().count(),
        metadata_records: bag.metadata().len(),
        attachments: bag.attachments().len(),
        damage: copied.lost.or_else(|| bag.damage().cloned()),
        dropped_chunks: copied.dropped,
        dropped_attachments: bag.damaged_attachments().to_vec(),
        data_section: bag.data_section_crc(),
    })
}

/// What a copy wrote and left out.
struct Copied {
    messages: u64,
    span: Option<(u64, u64)>,
    dropped: Vec<DamagedChunk>,
    /// The unreadable end of a finished input, if any.
    lost: Option<Damage>,
}

/// Copies every readable message, leaving damaged chunks out.
fn write_copy(bag: &Bag, tmp: &Path) -> Result<Copied, BagError> {
    let mut w = start(bag, tmp)?;
    let mut n = 0u64;
    let mut span: Option<(u64, u64)> = None;
    let mut read = bag.read(ReadOptions::skipping(true));
    for m in &mut read {
        let m = m?;
        let header = MessageHeader {
            channel_id: m.channel.id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &m.data)?;
        n += 1;
        let t = m.log_time;
        span = Some(span.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
    }
    let copied = Copied {
        messages: n,
        span,
        dropped: read.skipped().to_vec(),
        lost: read.lost().cloned(),
    };
    finish(bag, w, tmp)?;
    Ok(copied)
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
