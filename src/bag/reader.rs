//! Reading any MCAP file, finished or not: its header, schemas, channels, metadata records and
//! messages, with where and why reading stopped when the file is damaged.
//!
//! A finished file (footer and a complete summary) is opened from its end alone
//! ([`super::summary`]): no chunk is read, so `inspect` is fast on files of any size. Anything
//! else (a recorder killed mid-chunk, a file cut short by a full disk, a summary that fails its
//! CRC or lacks statistics or indexes) is scanned record by record from the start
//! ([`super::scan`]), and the scan stops at the first record it cannot frame. A chunk counts
//! whole or not at all (its CRC is checked before its records are used): a crash loses exactly
//! the open chunk, and the closed chunks before it are what [`Bag::messages`] yields.
//!
//! The file stays open and is read a piece at a time ([`super::source`]): the memory a read
//! takes is bounded by the chunks it holds at once (one, for a file whose chunks follow each
//! other in time), never by the file. Messages come in log-time order for chunked files (every
//! ROS 2 recording), in file order for the rare file whose messages sit outside chunks.

use super::BagError;
use super::dynamic::Decoder;
use super::integrity::{ChunkFault, CrcCheck, DamagedChunk};
use super::messages::{Messages, ReadOptions};
use super::qos::OfferedQos;
use super::scan::{Scan, scan};
use super::source::{Source, Window};
use super::summary::{self, FromSummary};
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

/// An MCAP file, opened: what its summary (or a scan) says, with the file kept open to read its
/// chunks from, one at a time.
pub struct Bag {
    path: PathBuf,
    source: Source,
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
    data_stop: u64,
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

/// One record parsed by the mcap crate, after its length fields are checked against its body
/// (the crate slices and reserves by them first).
pub(crate) fn parse(opcode: u8, body: &[u8]) -> Result<records::Record<'_>, String> {
    if !super::framing::lengths_fit(opcode, body) {
        return Err(format!(
            "{} record: a length exceeds the record",
            op_name(opcode)
        ));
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

impl Bag {
    /// Opens the file at `path`; its chunks are read from it as they are needed.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let io = |source| BagError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        Self::load(path, Source::file(file).map_err(io)?)
    }

    /// Opens an MCAP file already in memory (`path` names it in errors and reports).
    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Result<Self, BagError> {
        Self::load(path, Source::Memory(data))
    }

    fn load(path: &Path, source: Source) -> Result<Self, BagError> {
        let magic = mcap::MAGIC;
        let len = source.len();
        let start = source
            .read(0, (magic.len() as u64).min(len))
            .map_err(|source| BagError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if start.len() < magic.len() {
            return Err(bad_file(
                path,
                if magic.starts_with(&start) {
                    format!("{len} bytes, cut inside the magic")
                } else {
                    format!("{len} bytes, no MCAP magic")
                },
            ));
        }
        if start != magic {
            return Err(bad_file(path, "it does not start with the MCAP magic"));
        }
        let mut window = Window::new(&source);
        let (opcode, body) = window
            .record(magic.len() as u64)
            .map_err(|e| bad_file(path, format!("unreadable header record: {e}")))?;
        let header_end = magic.len() as u64 + 9 + body.len() as u64;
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
        drop(window);

        let end = summary::read_end(&source);
        let has_footer = end.footer.is_some();
        let mut bag = Self {
            path: path.to_path_buf(),
            header,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            metadata: Vec::new(),
            attachments: Vec::new(),
            has_footer,
            finished: has_footer && end.summary_error.is_none(),
            summary_error: end.summary_error,
            summary_crc: end.summary_crc,
            // A finished file's data end record sits before its summary.
            data_crc: if has_footer && end.data_end.is_none() {
                CrcCheck::Unreadable
            } else {
                CrcCheck::Unchecked
            },
            data_end: end.data_end,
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
            source: Source::Memory(Vec::new()),
        };
        match end.summary {
            Some(parts) => bag.fill_from_summary(parts, len),
            None => bag.fill_from_scan(scan(&source, header_end)),
        }
        bag.source = source;
        Ok(bag)
    }

    fn fill_from_summary(&mut self, parts: FromSummary, len: u64) {
        let s = &parts.summary;
        let spans = parts.spans.as_ref();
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
            let span = spans.and_then(|sp| sp.get(id).copied());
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
        self.data_stop = len;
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
        self.source.len()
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
    /// over the whole data section (read block by block), for a finished file opened from its
    /// summary. (A read of every chunk computes it on the way: [`Messages::data_section`].)
    pub fn data_section_crc(&self) -> CrcCheck {
        match (self.data_crc, self.data_end) {
            (CrcCheck::Unchecked, Some(at)) => {
                match (
                    summary::data_end_crc(&self.source, at),
                    self.source.crc32(0, at),
                ) {
                    (Some(recorded), Ok(computed)) => CrcCheck::against(recorded, computed),
                    _ => CrcCheck::Unreadable,
                }
            }
            (CrcCheck::Unchecked, None) => CrcCheck::NotRecorded,
            (c, _) => c,
        }
    }

    /// Where the data section's CRC ends and what it records, when it is still to be computed
    /// (a finished file opened from its summary).
    pub(crate) fn data_section_to_check(&self) -> Option<(u64, Option<u32>)> {
        match (self.data_crc, self.data_end) {
            (CrcCheck::Unchecked, Some(at)) => Some((at, summary::data_end_crc(&self.source, at))),
            _ => None,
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

    pub(crate) fn data_stop(&self) -> u64 {
        self.data_stop
    }

    pub(crate) fn source(&self) -> &Source {
        &self.source
    }

    /// The body of the chunk record `index` points to (after its opcode and length, both
    /// checked against the index).
    pub(crate) fn chunk_body(&self, index: &ChunkIndex) -> Result<Vec<u8>, ChunkFault> {
        let start = index.chunk_start_offset;
        let out_of_file = || ChunkFault::OutOfFile(self.source.len());
        if index.chunk_length < 9 || index.chunk_length > super::source::MAX_RECORD_BYTES {
            return Err(out_of_file());
        }
        let record = self
            .source
            .read(start, index.chunk_length)
            .map_err(|_| out_of_file())?;
        let mut n = [0u8; 8];
        n.copy_from_slice(&record[1..9]);
        if record[0] != op::CHUNK || u64::from_le_bytes(n) != index.chunk_length - 9 {
            return Err(ChunkFault::Header(
                "is not a chunk record of the length the chunk index gives".into(),
            ));
        }
        let mut body = record;
        body.drain(..9);
        Ok(body)
    }

    /// A damaged chunk, described from its index and the message indexes it points to (not
    /// covered by any chunk CRC, but the best account of what the chunk held).
    pub(crate) fn describe_chunk(&self, index: &ChunkIndex, fault: ChunkFault) -> DamagedChunk {
        let mut topics = Vec::new();
        let mut messages = Some(0u64);
        for &id in index.message_index_offsets.keys() {
            if let Some(c) = self.channels.get(&id)
                && !topics.contains(&c.topic)
            {
                topics.push(c.topic.clone());
            }
            let count = summary::message_index(&self.source, index, id).map(|t| t.len() as u64);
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
            file: None,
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
