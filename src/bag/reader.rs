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
use super::dynamic::Decoder;
use super::qos::OfferedQos;
use mcap::records::{self, ChunkIndex, MessageHeader, op};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A chunk larger than this once decompressed is treated as damage, not allocated.
const MAX_CHUNK_BYTES: u64 = 1 << 30;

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
    finished: bool,
    summary_error: Option<String>,
    damage: Option<Damage>,
    /// Closed chunks (from the summary, or rebuilt by the scan) holding messages.
    chunks: Vec<ChunkIndex>,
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

fn op_name(opcode: u8) -> &'static str {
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
fn frame(data: &[u8], pos: usize) -> Result<(u8, &[u8]), String> {
    let left = data.len() - pos;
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

fn parse(opcode: u8, body: &[u8]) -> Result<records::Record<'_>, String> {
    if opcode == op::ATTACHMENT && !attachment_is_framed(body) {
        return Err("attachment lengths exceed the record".into());
    }
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// Per-channel tally while scanning.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    count: u64,
    first: Option<u64>,
    last: Option<u64>,
}

impl Tally {
    fn add(&mut self, log_time: u64) {
        self.count += 1;
        self.first = Some(self.first.map_or(log_time, |f| f.min(log_time)));
        self.last = Some(self.last.map_or(log_time, |l| l.max(log_time)));
    }
}

/// Schemas and channels seen so far, checked as MessageStream checks them.
#[derive(Debug, Default, Clone)]
struct Defs {
    schemas: BTreeMap<u16, Arc<SchemaInfo>>,
    channels: BTreeMap<u16, records::Channel>,
}

impl Defs {
    fn schema(&mut self, header: records::SchemaHeader, data: &[u8]) -> Result<(), String> {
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

    fn channel(&mut self, ch: records::Channel) -> Result<(), String> {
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

/// What a record-by-record scan found.
#[derive(Default)]
struct Scan {
    defs: Defs,
    tallies: BTreeMap<u16, Tally>,
    metadata: Vec<MetadataRecord>,
    attachments: Vec<AttachmentRecord>,
    chunks: Vec<ChunkIndex>,
    chunk_count: u64,
    compressions: BTreeSet<String>,
    loose: u64,
    data_stop: usize,
    damage: Option<Damage>,
}

/// Whether a chunk's declared sizes are believable: at most 1 GiB decompressed, and no more
/// than its compression can expand to (zstd about 32768:1, lz4 255:1, none 1:1). Checked before
/// anything is allocated from them: a corrupt size must not allocate gigabytes.
fn plausible_chunk(compression: &str, compressed: u64, uncompressed: u64) -> Result<(), String> {
    let max_ratio = match compression {
        "" => 1,
        "lz4" => 256,
        _ => 65_536,
    };
    if uncompressed > MAX_CHUNK_BYTES
        || uncompressed > compressed.saturating_mul(max_ratio).saturating_add(1 << 16)
    {
        return Err(format!(
            "it declares {uncompressed} bytes uncompressed from {compressed} bytes `{compression}`"
        ));
    }
    Ok(())
}

/// Calls `f` on each record of one chunk (`record` = the whole chunk record, opcode and length
/// included), through the mcap crate's sans-io reader with the chunk's CRC checked before any
/// record is yielded and every record length bounded by the chunk's size (its `ChunkReader`
/// would allocate whatever a corrupt length says).
fn chunk_records(
    header: &records::ChunkHeader,
    record: &[u8],
    mut f: impl FnMut(records::Record<'_>) -> Result<(), String>,
) -> Result<(), String> {
    plausible_chunk(
        &header.compression,
        header.compressed_size,
        header.uncompressed_size,
    )?;
    let limit = header.uncompressed_size.max(header.compressed_size).max(64) as usize;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_record_length_limit(limit)
            .with_prevalidate_chunk_crcs(true),
    );
    let mut src = record;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(n) => {
                let k = n.min(src.len());
                reader.insert(k).copy_from_slice(&src[..k]);
                reader.notify_read(k);
                src = &src[k..];
            }
            LinearReadEvent::Record { data, opcode } => {
                if opcode == op::CHUNK {
                    return Err("a chunk inside a chunk".into());
                }
                f(parse(opcode, data)?)?;
            }
        }
    }
    Ok(())
}

/// Reads one chunk whole: its schemas, channels and per-channel message tallies, or an error.
fn read_chunk(
    header: &records::ChunkHeader,
    record: &[u8],
    defs: &Defs,
) -> Result<(Defs, BTreeMap<u16, Tally>), String> {
    let mut defs = defs.clone();
    let mut tallies: BTreeMap<u16, Tally> = BTreeMap::new();
    chunk_records(header, record, |r| {
        match r {
            records::Record::Schema { header, data } => defs.schema(header, &data)?,
            records::Record::Channel(ch) => defs.channel(ch)?,
            records::Record::Message { header, .. } => {
                if !defs.channels.contains_key(&header.channel_id) {
                    return Err(format!(
                        "a message names unknown channel {}",
                        header.channel_id
                    ));
                }
                tallies
                    .entry(header.channel_id)
                    .or_default()
                    .add(header.log_time);
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok((defs, tallies))
}

/// The schemas and channels the summary section repeats, read as far as it is readable: a
/// cut summary still names the channels that have no message (rosbag2 writes those only there).
fn summary_defs(data: &[u8], mut pos: usize, defs: &mut Defs) {
    while pos < data.len() {
        let Ok((opcode, body)) = frame(data, pos) else {
            return;
        };
        let added = match parse(opcode, body) {
            Ok(records::Record::Schema { header, data }) => defs.schema(header, &data),
            Ok(records::Record::Channel(ch)) => defs.channel(ch),
            Ok(records::Record::Footer(_)) | Err(_) => return,
            Ok(_) => Ok(()),
        };
        if added.is_err() {
            return;
        }
        pos += 9 + body.len();
    }
}

fn scan(data: &[u8], start: usize) -> Scan {
    let mut s = Scan::default();
    let mut pos = start;
    let damage = |pos: usize, in_chunk: bool, reason: String| Damage {
        offset: pos as u64,
        in_chunk,
        unreadable_bytes: (data.len() - pos) as u64,
        reason,
    };
    loop {
        if pos == data.len() {
            s.damage = Some(damage(
                pos,
                false,
                format!(
                    "the file ends at byte {pos}, after a whole record, with no data end record and no summary"
                ),
            ));
            break;
        }
        let (opcode, body) = match frame(data, pos) {
            Ok(f) => f,
            Err(reason) => {
                let in_chunk = data[pos] == op::CHUNK;
                s.damage = Some(damage(pos, in_chunk, reason));
                break;
            }
        };
        let record = match parse(opcode, body) {
            Ok(r) => r,
            Err(e) => {
                let reason = format!(
                    "the {} record at byte {pos} is unreadable: {e}",
                    op_name(opcode)
                );
                s.damage = Some(damage(pos, opcode == op::CHUNK, reason));
                break;
            }
        };
        let next = pos + 9 + body.len();
        let problem = match record {
            records::Record::DataEnd(_) => {
                summary_defs(data, next, &mut s.defs);
                break;
            }
            records::Record::Footer(_) => break,
            records::Record::Schema { header, data } => s.defs.schema(header, &data).err(),
            records::Record::Channel(ch) => s.defs.channel(ch).err(),
            records::Record::Message { header, .. } => {
                if s.defs.channels.contains_key(&header.channel_id) {
                    s.tallies
                        .entry(header.channel_id)
                        .or_default()
                        .add(header.log_time);
                    s.loose += 1;
                    None
                } else {
                    Some(format!(
                        "a message names unknown channel {}",
                        header.channel_id
                    ))
                }
            }
            records::Record::Chunk { header, .. } => {
                match read_chunk(&header, &data[pos..next], &s.defs) {
                    Ok((defs, tallies)) => {
                        s.defs = defs;
                        let (mut first, mut last) = (u64::MAX, 0u64);
                        for (id, t) in tallies {
                            let all = s.tallies.entry(id).or_default();
                            all.count += t.count;
                            if let (Some(f), Some(l)) = (t.first, t.last) {
                                first = first.min(f);
                                last = last.max(l);
                                all.first = Some(all.first.map_or(f, |x| x.min(f)));
                                all.last = Some(all.last.map_or(l, |x| x.max(l)));
                            }
                        }
                        s.chunk_count += 1;
                        s.compressions.insert(header.compression.clone());
                        if first <= last {
                            s.chunks.push(ChunkIndex {
                                message_start_time: first,
                                message_end_time: last,
                                chunk_start_offset: pos as u64,
                                chunk_length: (next - pos) as u64,
                                message_index_offsets: BTreeMap::new(),
                                message_index_length: 0,
                                compression: header.compression,
                                compressed_size: header.compressed_size,
                                uncompressed_size: header.uncompressed_size,
                            });
                        }
                        None
                    }
                    Err(e) => {
                        let reason = format!("the chunk at byte {pos} is unreadable: {e}");
                        s.damage = Some(damage(pos, true, reason));
                        break;
                    }
                }
            }
            records::Record::Metadata(m) => {
                s.metadata.push(MetadataRecord {
                    name: m.name,
                    entries: m.metadata,
                });
                None
            }
            records::Record::Attachment { header, data, .. } => {
                s.attachments.push(AttachmentRecord {
                    name: header.name,
                    media_type: header.media_type,
                    log_time: header.log_time,
                    create_time: header.create_time,
                    data: data.into_owned(),
                });
                None
            }
            _ => None,
        };
        if let Some(reason) = problem {
            let reason = format!("the {} record at byte {pos}: {reason}", op_name(opcode));
            s.damage = Some(damage(pos, false, reason));
            break;
        }
        pos = next;
    }
    s.data_stop = pos;
    s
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
            || plausible_chunk(&c.compression, c.compressed_size, c.uncompressed_size).is_err()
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
    for idx in &summary.attachment_indexes {
        if !within(data, idx.offset, idx.length) {
            return None;
        }
        let (opcode, body) = frame(data, idx.offset as usize).ok()?;
        match parse(opcode, body).ok()? {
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
        Self::load(path, data, false)
    }

    /// The same file opened by scanning every record, ignoring its summary: for a finished file
    /// whose chunks turn out damaged while reading, this finds the readable ones (the scan
    /// checks each chunk's CRC and stops at the first bad one).
    pub fn rescanned(&self) -> Result<Self, BagError> {
        Self::load(&self.path, self.data.clone(), true)
    }

    fn load(path: &Path, data: Vec<u8>, force_scan: bool) -> Result<Self, BagError> {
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

        let footer_ok = mcap::read::footer(&data).is_ok();
        let (summary, summary_error) = if footer_ok {
            match mcap::Summary::read(&data) {
                Ok(s) => (s, None),
                Err(e) => (None, Some(e.to_string())),
            }
        } else {
            (None, None)
        };
        let finished = footer_ok && summary_error.is_none();
        let mut bag = Self {
            path: path.to_path_buf(),
            header,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            metadata: Vec::new(),
            attachments: Vec::new(),
            finished,
            summary_error,
            damage: None,
            chunks: Vec::new(),
            chunk_count: 0,
            compressions: BTreeSet::new(),
            loose_messages: 0,
            data_stop: header_end,
            message_count: 0,
            start: None,
            end: None,
            data: Vec::new(),
        };
        match summary
            .filter(|_| !force_scan)
            .and_then(|s| from_summary(&data, s))
        {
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
        self.chunk_count = s.chunk_count;
        self.compressions = s.compressions;
        self.loose_messages = s.loose;
        self.data_stop = s.data_stop;
        self.damage = s.damage;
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
    /// chunks, in file order otherwise. Damage met while reading (it was already found at open)
    /// ends the iteration with an error.
    pub fn messages(&self) -> Messages<'_> {
        let inner = if self.loose_messages == 0 {
            let summary = mcap::Summary {
                chunk_indexes: self.chunks.clone(),
                ..Default::default()
            };
            match IndexedReader::new(&summary) {
                Ok(r) => Inner::Indexed(Box::new(r)),
                Err(e) => Inner::Failed(Some(e.into())),
            }
        } else {
            Inner::Linear {
                pos: mcap::MAGIC.len(),
                pending: VecDeque::new(),
            }
        };
        Messages { bag: self, inner }
    }

    fn message(&self, header: MessageHeader, data: Vec<u8>) -> Result<BagMessage<'_>, BagError> {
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

enum Inner {
    Indexed(Box<IndexedReader>),
    Linear {
        pos: usize,
        /// The messages of the chunk being read, in file order.
        pending: VecDeque<(MessageHeader, Vec<u8>)>,
    },
    Failed(Option<BagError>),
}

/// The iterator of [`Bag::messages`].
pub struct Messages<'a> {
    bag: &'a Bag,
    inner: Inner,
}

impl<'a> Messages<'a> {
    fn next_indexed(
        bag: &'a Bag,
        reader: &mut IndexedReader,
    ) -> Option<Result<BagMessage<'a>, BagError>> {
        loop {
            match reader.next_event()? {
                Err(e) => return Some(Err(e.into())),
                Ok(IndexedReadEvent::ReadChunkRequest { offset, length }) => {
                    let start = offset as usize;
                    let Some(chunk) = start
                        .checked_add(length)
                        .and_then(|end| bag.data.get(start..end))
                    else {
                        return Some(Err(BagError::Format(format!(
                            "{}: a chunk index points past the end of the file",
                            bag.path.display()
                        ))));
                    };
                    if let Err(e) = reader.insert_chunk_record_data(offset, chunk) {
                        return Some(Err(e.into()));
                    }
                }
                Ok(IndexedReadEvent::Message { header, data }) => {
                    return Some(bag.message(header, data.to_vec()));
                }
            }
        }
    }

    fn next_linear(
        bag: &'a Bag,
        pos: &mut usize,
        pending: &mut VecDeque<(MessageHeader, Vec<u8>)>,
    ) -> Option<Result<BagMessage<'a>, BagError>> {
        let data: &[u8] = &bag.data;
        loop {
            if let Some((header, data)) = pending.pop_front() {
                return Some(bag.message(header, data));
            }
            if *pos >= bag.data_stop {
                return None;
            }
            let at = *pos;
            let (opcode, body) = match frame(data, at) {
                Ok(f) => f,
                Err(e) => return Some(Err(BagError::Format(e))),
            };
            *pos += 9 + body.len();
            match parse(opcode, body) {
                Ok(records::Record::Message { header, data }) => {
                    return Some(bag.message(header, data.into_owned()));
                }
                Ok(records::Record::Chunk { header, .. }) => {
                    let read = chunk_records(&header, &data[at..*pos], |r| {
                        if let records::Record::Message { header, data } = r {
                            pending.push_back((header, data.into_owned()));
                        }
                        Ok(())
                    });
                    if let Err(e) = read {
                        return Some(Err(BagError::Format(format!(
                            "the chunk at byte {at}: {e}"
                        ))));
                    }
                }
                Ok(records::Record::DataEnd(_)) | Ok(records::Record::Footer(_)) => {
                    *pos = usize::MAX;
                    return None;
                }
                Ok(_) => {}
                Err(e) => return Some(Err(BagError::Format(e))),
            }
        }
    }
}

impl<'a> Iterator for Messages<'a> {
    type Item = Result<BagMessage<'a>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        let bag = self.bag;
        let item = match &mut self.inner {
            Inner::Indexed(reader) => Self::next_indexed(bag, reader),
            Inner::Linear { pos, pending } => Self::next_linear(bag, pos, pending),
            Inner::Failed(e) => return e.take().map(Err),
        };
        if matches!(item, Some(Err(_))) {
            self.inner = Inner::Failed(None);
        }
        item
    }
}
