//! Reading any MCAP file, finished or not: its header, schemas, channels, metadata records and
//! messages, with where and why reading stopped when the file is damaged.
//!
//! A finished file (footer and a complete summary) is opened from its summary alone: no chunk is
//! decompressed, so `inspect` is fast on large files. Anything else (a recorder killed mid-chunk,
//! a file cut short by a full disk, a summary written without statistics or indexes) is scanned
//! record by record from the start, and the scan stops at the first record it cannot read. A
//! chunk counts whole or not at all (its CRC is checked before its records are used): a crash
//! loses exactly the open chunk (the writer leaves its lengths as placeholders, unreadable by
//! any reader), and the closed chunks before it are what [`Bag::messages`] yields.
//!
//! Messages come in log-time order for chunked files (every ROS 2 recording) through the mcap
//! crate's indexed reader, with chunk indexes from the summary or rebuilt by the scan; in file
//! order for the rare file whose messages sit outside chunks.

use super::BagError;
use super::chunk;
use super::dynamic::Decoder;
use super::integrity::{self, ChunkFault, CrcCheck, DamagedChunk};
use super::messages::{Messages, ReadOptions};
use super::qos::OfferedQos;
use super::scan::{Scan, scan};
use mcap::records::{self, ChunkIndex, MessageHeader, op};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The file's Header record.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct FileHeader {
    pub profile: String,
    pub library: String,
}

/// A Schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    pub id: u16,
    /// As written (`pkg/msg/Type` in the ROS 2 profile).
    pub name: String,
    /// `ros2msg`, `ros2idl`, ...
    pub encoding: String,
    pub data: Vec<u8>,
}

/// A Channel record with what the file says about its messages.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    /// `cdr` in the ROS 2 profile.
    pub message_encoding: String,
    /// `offered_qos_profiles`, `topic_type_hash`, ...
    pub metadata: BTreeMap<String, String>,
    pub schema: Option<Arc<SchemaInfo>>,
    /// Readable messages on this channel.
    pub message_count: u64,
    /// Log times of its first and last readable message, when known (always for a scanned
    /// file; from the message indexes for a finished one).
    pub first_log_time: Option<u64>,
    pub last_log_time: Option<u64>,
}

impl ChannelInfo {
    /// The schema name as written (`pkg/msg/Type`), or "" for a schemaless channel.
    pub fn schema_name(&self) -> &str {
        self.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("")
    }

    /// The QoS the recorded publishers offered, from `offered_qos_profiles`.
    pub fn qos(&self) -> Option<OfferedQos> {
        self.metadata
            .get("offered_qos_profiles")
            .and_then(|y| OfferedQos::from_yaml(y))
    }

    /// A decoder for this channel's payloads: `cdr` messages with a `ros2msg` schema.
    pub fn decoder(&self) -> Result<Decoder, BagError> {
        let unsupported = |why: String| BagError::Format(format!("topic {}: {why}", self.topic));
        if self.message_encoding != "cdr" {
            return Err(unsupported(format!(
                "message encoding `{}` is not cdr",
                self.message_encoding
            )));
        }
        let schema = self
            .schema
            .as_ref()
            .ok_or_else(|| unsupported("no schema".into()))?;
        if schema.encoding != "ros2msg" {
            return Err(unsupported(format!(
                "schema encoding `{}` is not ros2msg",
                schema.encoding
            )));
        }
        let text = std::str::from_utf8(&schema.data)
            .map_err(|e| unsupported(format!("schema text is not UTF-8 ({e})")))?;
        Decoder::from_schema(&schema.name, text)
    }
}

/// A Metadata record.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MetadataRecord {
    pub name: String,
    pub entries: BTreeMap<String, String>,
}

/// An Attachment record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentRecord {
    pub name: String,
    pub media_type: String,
    pub log_time: u64,
    pub create_time: u64,
    pub data: Vec<u8>,
}

/// Where reading a damaged file stopped.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Damage {
    /// Byte offset of the first record that could not be read (or the file size).
    pub offset: u64,
    /// Whether that record is a chunk (its messages are lost).
    pub in_chunk: bool,
    /// Bytes from `offset` to the end of the file.
    pub unreadable_bytes: u64,
    /// What is wrong there, as a sentence.
    pub reason: String,
}

/// One message, with the channel it was recorded on.
#[derive(Debug, Clone)]
pub struct BagMessage<'a> {
    pub channel: &'a ChannelInfo,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    /// The payload (CDR with its encapsulation header, in the ROS 2 profile).
    pub data: Vec<u8>,
}

impl BagMessage<'_> {
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }
}

/// An MCAP file in memory, opened.
pub struct Bag {
    path: PathBuf,
    data: Vec<u8>,
    header: FileHeader,
    schemas: BTreeMap<u16, Arc<SchemaInfo>>,
    channels: BTreeMap<u16, ChannelInfo>,
    metadata: Vec<MetadataRecord>,
    attachments: Vec<AttachmentRecord>,
    /// The file ends with a footer record and the end magic (its writer finished it).
    has_footer: bool,
    finished: bool,
    summary_error: Option<String>,
    summary_crc: CrcCheck,
    data_crc: CrcCheck,
    /// Offset of the data end record, where the data section's CRC ends (None if unknown).
    data_end: Option<u64>,
    damage: Option<Damage>,
    /// Closed chunks (from the summary, or rebuilt by the scan) holding messages.
    chunks: Vec<ChunkIndex>,
    /// Chunks the scan found damaged (a finished file's are found only when read).
    damaged_chunks: Vec<DamagedChunk>,
    damaged_attachments: Vec<String>,
    chunk_count: u64,
    compressions: BTreeSet<String>,
    /// Messages outside chunks (read in file order).
    loose_messages: u64,
    /// Offset where a file-order read stops (the data end, or the damage).
    data_stop: usize,
    message_count: u64,
    start: Option<u64>,
    end: Option<u64>,
}

pub(crate) fn op_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

/// One top-level record: its offset, opcode and body, or why it cannot be framed.
pub(crate) fn frame(data: &[u8], pos: usize) -> Result<(u8, &[u8]), String> {
    let left = data.len().saturating_sub(pos);
    if left < 9 {
        let what = match data.get(pos) {
            Some(&opcode) => format!("a {} record", op_name(opcode)),
            None => "a record".to_owned(),
        };
        return Err(format!(
            "the file ends inside the opcode and length of {what} ({left} of 9 bytes)"
        ));
    }
    let opcode = data[pos];
    let mut len = [0u8; 8];
    len.copy_from_slice(&data[pos + 1..pos + 9]);
    let len = u64::from_le_bytes(len);
    let avail = (left - 9) as u64;
    if len > avail {
        return Err(if opcode == op::CHUNK && len == u64::MAX {
            "the file ends inside a chunk that was never closed (the writer stopped while it was open)"
                .to_owned()
        } else {
            format!(
                "the file ends inside a {} record ({avail} of {len} bytes present)",
                op_name(opcode)
            )
        });
    }
    Ok((opcode, &data[pos + 9..pos + 9 + len as usize]))
}

/// The mcap crate slices an attachment's body before checking its length; check it first.
fn attachment_is_framed(body: &[u8]) -> bool {
    let mut at = 16usize;
    for _ in 0..2 {
        let Some(n) = body.get(at..at + 4) else {
            return false;
        };
        let n = u32::from_le_bytes([n[0], n[1], n[2], n[3]]) as usize;
        at = match at.checked_add(4 + n) {
            Some(a) => a,
            None => return false,
        };
    }
    let Some(n) = body.get(at..at + 8) else {
        return false;
    };
    let mut b = [0u8; 8];
    b.copy_from_slice(n);
    u64::from_le_bytes(b)
        .checked_add(at as u64 + 8 + 4)
        .is_some_and(|total| total <= body.len() as u64)
}

pub(crate) fn parse(opcode: u8, body: &[u8]) -> Result<records::Record<'_>, String> {
    if opcode == op::ATTACHMENT && !attachment_is_framed(body) {
        return Err("attachment lengths exceed the record".into());
    }
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// Per-channel tally while scanning.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct Tally {
    pub count: u64,
    pub first: Option<u64>,
    pub last: Option<u64>,
}

impl Tally {
    pub(crate) fn add(&mut self, log_time: u64) {
        self.count += 1;
        self.first = Some(self.first.map_or(log_time, |f| f.min(log_time)));
        self.last = Some(self.last.map_or(log_time, |l| l.max(log_time)));
    }
}

/// Schemas and channels seen so far, checked as MessageStream checks them.
#[derive(Debug, Default, Clone)]
pub(crate) struct Defs {
    pub schemas: BTreeMap<u16, Arc<SchemaInfo>>,
    pub channels: BTreeMap<u16, records::Channel>,
}

impl Defs {
    pub(crate) fn schema(
        &mut self,
        header: records::SchemaHeader,
        data: &[u8],
    ) -> Result<(), String> {
        if header.id == 0 {
            return Err("a schema has id 0".into());
        }
        let info = SchemaInfo {
            id: header.id,
            name: header.name,
            encoding: header.encoding,
            data: data.to_vec(),
        };
        match self.schemas.get(&info.id) {
            Some(old) if **old != info => Err(format!(
                "schema {} is redefined differently ({})",
                info.id, info.name
            )),
            Some(_) => Ok(()),
            None => {
                self.schemas.insert(info.id, Arc::new(info));
                Ok(())
            }
        }
    }

    pub(crate) fn channel(&mut self, ch: records::Channel) -> Result<(), String> {
        if ch.schema_id != 0 && !self.schemas.contains_key(&ch.schema_id) {
            return Err(format!(
                "channel {} ({}) names unknown schema {}",
                ch.id, ch.topic, ch.schema_id
            ));
        }
        match self.channels.get(&ch.id) {
            Some(old) if *old != ch => Err(format!(
                "channel {} is redefined differently ({})",
                ch.id, ch.topic
            )),
            Some(_) => Ok(()),
            None => {
                self.channels.insert(ch.id, ch);
                Ok(())
            }
        }
    }
}

fn bad_file(path: &Path, reason: impl Into<String>) -> BagError {
    BagError::NotMcap {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The pieces a complete summary provides, or None if it leaves something out (then the file
/// is scanned instead).
struct FromSummary {
    summary: mcap::Summary,
    metadata: Vec<MetadataRecord>,
    attachments: Vec<AttachmentRecord>,
    damaged_attachments: Vec<String>,
}

fn within(data: &[u8], offset: u64, length: u64) -> bool {
    offset
        .checked_add(length)
        .is_some_and(|end| end <= data.len() as u64)
}

fn from_summary(data: &[u8], summary: mcap::Summary) -> Option<FromSummary> {
    let stats = summary.stats.as_ref()?;
    if stats.message_count > 0 && summary.chunk_indexes.is_empty() {
        return None; // messages outside chunks, or no chunk index: scan
    }
    if stats
        .channel_message_counts
        .keys()
        .any(|id| !summary.channels.contains_key(id))
    {
        return None;
    }
    if stats.metadata_count as usize != summary.metadata_indexes.len()
        || stats.attachment_count as usize != summary.attachment_indexes.len()
    {
        return None;
    }
    for c in &summary.chunk_indexes {
        let data_offset = c.compressed_data_offset().ok()?;
        if !within(data, c.chunk_start_offset, c.chunk_length)
            || !within(data, data_offset, c.compressed_size)
            || chunk::plausible(&c.compression, c.compressed_size, c.uncompressed_size).is_err()
            || c.message_index_offsets
                .values()
                .any(|&o| o >= data.len() as u64)
        {
            return None;
        }
    }
    let mut metadata = Vec::new();
    for idx in &summary.metadata_indexes {
        if !within(data, idx.offset, idx.length) {
            return None;
        }
        let m = mcap::read::metadata(data, idx).ok()?;
        metadata.push(MetadataRecord {
            name: m.name,
            entries: m.metadata,
        });
    }
    let mut attachments = Vec::new();
    let mut damaged_attachments = Vec::new();
    for idx in &summary.attachment_indexes {
        if !within(data, idx.offset, idx.length) {
            return None;
        }
        let (opcode, body) = frame(data, idx.offset as usize).ok()?;
        match parse(opcode, body).ok()? {
            records::Record::Attachment { header, .. }
                if integrity::attachment_crc(body).is_invalid() =>
            {
                damaged_attachments.push(format!(
                    "attachment {} at byte {}: its CRC fails",
                    header.name, idx.offset
                ))
            }
            records::Record::Attachment { header, data, .. } => {
                attachments.push(AttachmentRecord {
                    name: header.name,
                    media_type: header.media_type,
                    log_time: header.log_time,
                    create_time: header.create_time,
                    data: data.into_owned(),
                })
            }
            _ => return None,
        }
    }
    Some(FromSummary {
        summary,
        metadata,
        attachments,
        damaged_attachments,
    })
}

/// First and last log time per channel from the chunks' message indexes; None if a chunk has
/// none (the times are then unknown without decompressing).
fn spans_from_indexes(data: &[u8], summary: &mcap::Summary) -> Option<BTreeMap<u16, (u64, u64)>> {
    let mut spans: BTreeMap<u16, (u64, u64)> = BTreeMap::new();
    for c in &summary.chunk_indexes {
        let indexes = summary.read_message_indexes(data, c).ok()?;
        for (channel, entries) in indexes {
            for e in entries {
                let s = spans.entry(channel.id).or_insert((e.log_time, e.log_time));
                s.0 = s.0.min(e.log_time);
                s.1 = s.1.max(e.log_time);
            }
        }
    }
    Some(spans)
}

/// Offset of the data end record just before the summary (or the footer, in a file without a
/// summary), if one is there.
fn data_end_offset(data: &[u8], summary_start: u64) -> Option<u64> {
    let next = if summary_start == 0 {
        (data.len() as u64).checked_sub(mcap::MAGIC.len() as u64 + integrity::FOOTER_RECORD)?
    } else {
        summary_start
    };
    let at = next.checked_sub(integrity::DATA_END_RECORD)?;
    let (opcode, body) = frame(data, at as usize).ok()?;
    (opcode == op::DATA_END && body.len() == 4).then_some(at)
}

impl Bag {
    /// Reads and opens the file at `path`.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let data = std::fs::read(path).map_err(|source| BagError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(path, data)
    }

    /// Opens an MCAP file already in memory (`path` names it in errors and reports).
    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Result<Self, BagError> {
        Self::load(path, data)
    }

    fn load(path: &Path, data: Vec<u8>) -> Result<Self, BagError> {
        let magic = mcap::MAGIC;
        if data.len() < magic.len() {
            return Err(bad_file(
                path,
                if magic.starts_with(&data) {
                    format!("{} bytes, cut inside the magic", data.len())
                } else {
                    format!("{} bytes, no MCAP magic", data.len())
                },
            ));
        }
        if !data.starts_with(magic) {
            return Err(bad_file(path, "it does not start with the MCAP magic"));
        }
        let (opcode, body) = frame(&data, magic.len())
            .map_err(|e| bad_file(path, format!("unreadable header record: {e}")))?;
        let header_end = magic.len() + 9 + body.len();
        let header = match parse(opcode, body) {
            Ok(records::Record::Header(h)) => FileHeader {
                profile: h.profile,
                library: h.library,
            },
            Ok(_) => {
                return Err(bad_file(
                    path,
                    format!(
                        "its first record is a {} record, not a header",
                        op_name(opcode)
                    ),
                ));
            }
            Err(e) => return Err(bad_file(path, format!("unreadable header record: {e}"))),
        };

        let footer = mcap::read::footer(&data).ok();
        let summary_crc =
            footer.as_ref().map_or(
                CrcCheck::NotRecorded,
                |f| match integrity::summary_crc_range(data.len() as u64, f.summary_start) {
                    Some(r) => CrcCheck::of(f.summary_crc, &data[r.start as usize..r.end as usize]),
                    None => CrcCheck::Invalid {
                        recorded: f.summary_crc,
                        computed: 0,
                    },
                },
            );
        let (summary, summary_error) = match (&footer, summary_crc) {
            (None, _) => (None, None),
            (Some(_), CrcCheck::Invalid { .. }) => (None, Some(format!("its CRC {summary_crc}"))),
            (Some(_), _) => match mcap::Summary::read(&data) {
                Ok(s) => (s, None),
                Err(e) => (None, Some(e.to_string())),
            },
        };
        let data_end = footer
            .as_ref()
            .and_then(|f| data_end_offset(&data, f.summary_start));
        let mut bag = Self {
            path: path.to_path_buf(),
            header,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            metadata: Vec::new(),
            attachments: Vec::new(),
            has_footer: footer.is_some(),
            finished: footer.is_some() && summary_error.is_none(),
            summary_error,
            summary_crc,
            // A finished file's data end record sits before its summary.
            data_crc: if footer.is_some() && data_end.is_none() {
                CrcCheck::Unreadable
            } else {
                CrcCheck::Unchecked
            },
            data_end,
            damage: None,
            chunks: Vec::new(),
            damaged_chunks: Vec::new(),
            damaged_attachments: Vec::new(),
            chunk_count: 0,
            compressions: BTreeSet::new(),
            loose_messages: 0,
            data_stop: header_end,
            message_count: 0,
            start: None,
            end: None,
            data: Vec::new(),
        };
        match summary.and_then(|s| from_summary(&data, s)) {
            Some(parts) => bag.fill_from_summary(&data, parts),
            None => bag.fill_from_scan(scan(&data, header_end)),
        }
        bag.data = data;
        Ok(bag)
    }

    fn fill_from_summary(&mut self, data: &[u8], parts: FromSummary) {
        let s = &parts.summary;
        let spans = spans_from_indexes(data, s);
        for (id, schema) in &s.schemas {
            self.schemas.insert(
                *id,
                Arc::new(SchemaInfo {
                    id: *id,
                    name: schema.name.clone(),
                    encoding: schema.encoding.clone(),
                    data: schema.data.to_vec(),
                }),
            );
        }
        let counts = s
            .stats
            .as_ref()
            .map(|st| st.channel_message_counts.clone())
            .unwrap_or_default();
        for (id, ch) in &s.channels {
            let span = spans.as_ref().and_then(|sp| sp.get(id).copied());
            self.channels.insert(
                *id,
                ChannelInfo {
                    id: *id,
                    topic: ch.topic.clone(),
                    message_encoding: ch.message_encoding.clone(),
                    metadata: ch.metadata.clone(),
                    schema: ch
                        .schema
                        .as_ref()
                        .and_then(|sc| self.schemas.get(&sc.id).cloned()),
                    message_count: counts.get(id).copied().unwrap_or(0),
                    first_log_time: span.map(|x| x.0),
                    last_log_time: span.map(|x| x.1),
                },
            );
        }
        if let Some(st) = &s.stats {
            self.message_count = st.message_count;
            if st.message_count > 0 {
                self.start = Some(st.message_start_time);
                self.end = Some(st.message_end_time);
            }
            self.chunk_count = u64::from(st.chunk_count);
        }
        self.compressions = s
            .chunk_indexes
            .iter()
            .map(|c| c.compression.clone())
            .collect();
        self.chunks = s.chunk_indexes.clone();
        self.metadata = parts.metadata;
        self.attachments = parts.attachments;
        self.damaged_attachments = parts.damaged_attachments;
        self.data_stop = data.len();
    }

    fn fill_from_scan(&mut self, s: Scan) {
        self.schemas = s.defs.schemas;
        for (id, ch) in s.defs.channels {
            let t = s.tallies.get(&id).copied().unwrap_or_default();
            self.message_count += t.count;
            if let (Some(f), Some(l)) = (t.first, t.last) {
                self.start = Some(self.start.map_or(f, |x| x.min(f)));
                self.end = Some(self.end.map_or(l, |x| x.max(l)));
            }
            self.channels.insert(
                id,
                ChannelInfo {
                    id,
                    topic: ch.topic,
                    message_encoding: ch.message_encoding,
                    metadata: ch.metadata,
                    schema: self.schemas.get(&ch.schema_id).cloned(),
                    message_count: t.count,
                    first_log_time: t.first,
                    last_log_time: t.last,
                },
            );
        }
        self.metadata = s.metadata;
        self.attachments = s.attachments;
        self.chunks = s.chunks;
        self.damaged_chunks = s.damaged_chunks;
        self.damaged_attachments = s.damaged_attachments;
        self.chunk_count = s.chunk_count;
        self.compressions = s.compressions;
        self.loose_messages = s.loose;
        self.data_stop = s.data_stop;
        self.damage = s.damage;
        self.data_crc = s.data_crc;
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// File size in bytes.
    pub fn size(&self) -> u64 {
        self.data.len() as u64
    }

    pub fn header(&self) -> &FileHeader {
        &self.header
    }

    /// True if the file has its footer and a readable summary (the writer finished it).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Why the summary of a file that ends with a footer could not be read, if so.
    pub fn summary_error(&self) -> Option<&str> {
        self.summary_error.as_deref()
    }

    /// Where reading stopped before the end of the data section, if it did.
    pub fn damage(&self) -> Option<&Damage> {
        self.damage.as_ref()
    }

    /// Channels by id.
    pub fn channels(&self) -> impl Iterator<Item = &ChannelInfo> {
        self.channels.values()
    }

    pub fn channel(&self, id: u16) -> Option<&ChannelInfo> {
        self.channels.get(&id)
    }

    /// The channels of a topic (usually one).
    pub fn channels_on(&self, topic: &str) -> impl Iterator<Item = &ChannelInfo> {
        self.channels.values().filter(move |c| c.topic == topic)
    }

    /// Schemas by id.
    pub fn schemas(&self) -> impl Iterator<Item = &SchemaInfo> {
        self.schemas.values().map(|s| s.as_ref())
    }

    /// Metadata records in file order.
    pub fn metadata(&self) -> &[MetadataRecord] {
        &self.metadata
    }

    /// The entries of the first metadata record named `name`.
    pub fn metadata_record(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|m| m.name == name)
            .map(|m| &m.entries)
    }

    pub fn attachments(&self) -> &[AttachmentRecord] {
        &self.attachments
    }

    /// Readable messages.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// Log times of the first and last readable message.
    pub fn time_span(&self) -> Option<(u64, u64)> {
        self.start.zip(self.end)
    }

    /// Readable chunks.
    pub fn chunk_count(&self) -> u64 {
        self.chunk_count
    }

    /// Chunk compressions used ("" = none).
    pub fn compressions(&self) -> &BTreeSet<String> {
        &self.compressions
    }

    /// A decoder per channel id (an error for a channel that is not CDR with a ros2msg schema).
    pub fn decoders(&self) -> BTreeMap<u16, Result<Decoder, BagError>> {
        self.channels
            .iter()
            .map(|(id, c)| (*id, c.decoder()))
            .collect()
    }

    /// Every readable message: in log-time order (ties in file order) when the messages are in
    /// chunks, in file order otherwise; the first damaged chunk ends the iteration with an
    /// error naming it ([`Bag::read`] can skip it instead).
    pub fn messages(&self) -> Messages<'_> {
        self.read(ReadOptions::default())
    }

    /// The messages, read as `options` say.
    pub fn read(&self, options: ReadOptions) -> Messages<'_> {
        Messages::new(self, options)
    }

    /// True if the file ends with a footer and the end magic: its writer finished it, so a
    /// part that cannot be read is damage, not the end of a crashed recording.
    pub fn has_footer(&self) -> bool {
        self.has_footer
    }

    /// The footer's summary CRC (`NotRecorded` for a file without a footer).
    pub fn summary_crc(&self) -> CrcCheck {
        self.summary_crc
    }

    /// The data section's CRC: computed by the scan of a file read record by record, and here,
    /// over the whole data section, for a finished file opened from its summary.
    pub fn data_section_crc(&self) -> CrcCheck {
        match (self.data_crc, self.data_end) {
            (CrcCheck::Unchecked, Some(at)) => {
                let at = at as usize;
                match frame(&self.data, at).ok().and_then(|(_, b)| b.get(..4)) {
                    Some(b) => CrcCheck::of(
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                        &self.data[..at],
                    ),
                    None => CrcCheck::NotRecorded,
                }
            }
            (CrcCheck::Unchecked, None) => CrcCheck::NotRecorded,
            (c, _) => c,
        }
    }

    /// Chunks the scan of a file read record by record found damaged (those of a finished
    /// file are found as they are read: [`Messages::skipped`]).
    pub fn damaged_chunks(&self) -> &[DamagedChunk] {
        &self.damaged_chunks
    }

    /// Attachments left out because their CRC fails.
    pub fn damaged_attachments(&self) -> &[String] {
        &self.damaged_attachments
    }

    pub(crate) fn chunk_indexes(&self) -> &[ChunkIndex] {
        &self.chunks
    }

    pub(crate) fn loose_messages(&self) -> u64 {
        self.loose_messages
    }

    pub(crate) fn data_stop(&self) -> usize {
        self.data_stop
    }

    pub(crate) fn bytes(&self) -> &[u8] {
        &self.data
    }

    /// The whole record of the chunk `index` points to.
    pub(crate) fn chunk_record(&self, index: &ChunkIndex) -> Result<&[u8], ChunkFault> {
        let start = index.chunk_start_offset;
        start
            .checked_add(index.chunk_length)
            .and_then(|end| self.data.get(start as usize..end as usize))
            .ok_or(ChunkFault::OutOfFile(self.data.len() as u64))
    }

    /// A damaged chunk, described from its index and the message indexes it points to (not
    /// covered by any chunk CRC, but the best account of what the chunk held).
    pub(crate) fn describe_chunk(&self, index: &ChunkIndex, fault: ChunkFault) -> DamagedChunk {
        let mut topics = Vec::new();
        let mut messages = Some(0u64);
        for (&id, &offset) in &index.message_index_offsets {
            if let Some(c) = self.channels.get(&id)
                && !topics.contains(&c.topic)
            {
                topics.push(c.topic.clone());
            }
            let count = frame(&self.data, offset as usize)
                .ok()
                .and_then(|(opcode, body)| match parse(opcode, body) {
                    Ok(records::Record::MessageIndex(m)) if m.channel_id == id => {
                        Some(m.records.len() as u64)
                    }
                    _ => None,
                });
            messages = messages.zip(count).map(|(a, b)| a + b);
        }
        if index.message_index_offsets.is_empty() {
            messages = None;
        }
        DamagedChunk {
            offset: index.chunk_start_offset,
            length: index.chunk_length,
            start_ns: Some(index.message_start_time),
            end_ns: Some(index.message_end_time),
            topics,
            messages,
            fault,
        }
    }

    pub(crate) fn message(
        &self,
        header: MessageHeader,
        data: Vec<u8>,
    ) -> Result<BagMessage<'_>, BagError> {
        let channel = self.channels.get(&header.channel_id).ok_or_else(|| {
            BagError::Format(format!(
                "{}: a message names unknown channel {}",
                self.path.display(),
                header.channel_id
            ))
        })?;
        Ok(BagMessage {
            channel,
            sequence: header.sequence,
            log_time: header.log_time,
            publish_time: header.publish_time,
            data,
        })
    }
}
