//! A finished file opened from its end: the footer, the summary's CRC (hashed block by block
//! first, so a corrupt summary offset never makes it load the file), the summary section through
//! the mcap crate's sans-io summary reader, the metadata and attachment records its indexes
//! point to, and each channel's first and last log time from as few message indexes as tell
//! them. No chunk is read: `inspect` of a file of any size reads a few kilobytes to megabytes.

use super::chunk;
use super::integrity::{self, CrcCheck};
use super::reader::{AttachmentRecord, MetadataRecord, frame, parse};
use super::source::Source;
use mcap::records::{self, ChunkIndex, op};
use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};

/// The largest summary section loaded without a CRC to vouch for where it starts.
const MAX_UNCHECKED_SUMMARY: u64 = 256 << 20;

/// What the end of a file says.
pub(crate) struct End {
    pub footer: Option<records::Footer>,
    pub summary_crc: CrcCheck,
    /// The summary and what its indexes point to; None without a usable one.
    pub summary: Option<FromSummary>,
    /// Why a footer's summary could not be used.
    pub summary_error: Option<String>,
    /// Offset of the data end record, if one sits where a finished file has it.
    pub data_end: Option<u64>,
}

/// The pieces a complete summary provides.
pub(crate) struct FromSummary {
    pub summary: mcap::Summary,
    pub metadata: Vec<MetadataRecord>,
    pub attachments: Vec<AttachmentRecord>,
    pub damaged_attachments: Vec<String>,
    /// First and last log time per channel; None if a message index needed is unreadable.
    pub spans: Option<BTreeMap<u16, (u64, u64)>>,
}

/// The file's bytes from `base` on, as a seekable reader for the crate's summary reader.
struct Tail<'a> {
    bytes: &'a [u8],
    base: u64,
    pos: u64,
    file_len: u64,
}

impl Read for Tail<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let from = self
            .pos
            .checked_sub(self.base)
            .ok_or_else(|| std::io::Error::other("a read before the summary"))?;
        let rest = self.bytes.get(from as usize..).unwrap_or(&[]);
        let n = rest.len().min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for Tail<'_> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let to = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.file_len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos = to.ok_or_else(|| std::io::Error::other("a seek out of the file"))?;
        Ok(self.pos)
    }
}

/// The footer record of a file: its last 37 bytes, between its magics.
fn footer(src: &Source) -> Option<records::Footer> {
    let magic = mcap::MAGIC.len() as u64;
    let tail = integrity::FOOTER_RECORD + magic;
    let at = src.len().checked_sub(tail)?;
    if at < magic {
        return None;
    }
    let mut bytes = src.read(0, magic).ok()?;
    bytes.extend(src.read(at, tail).ok()?);
    mcap::read::footer(&bytes).ok()
}

/// The summary section from `tail` (the file from `summary_start` on).
fn read_summary(tail: &[u8], base: u64, file_len: u64) -> Result<Option<mcap::Summary>, String> {
    let mut cursor = Tail {
        bytes: tail,
        base,
        pos: 0,
        file_len,
    };
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(file_len)
            .with_record_length_limit(tail.len()),
    );
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = cursor.read(reader.insert(n)).map_err(|e| e.to_string())?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = cursor.seek(to).map_err(|e| e.to_string())?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

/// Reads the end of a file: footer, summary CRC, summary, data end record.
pub(crate) fn read_end(src: &Source) -> End {
    let Some(f) = footer(src) else {
        return End {
            footer: None,
            summary_crc: CrcCheck::NotRecorded,
            summary: None,
            summary_error: None,
            data_end: None,
        };
    };
    let len = src.len();
    let summary_crc = match integrity::summary_crc_range(len, f.summary_start) {
        Some(r) => match src.crc32(r.start, r.end) {
            Ok(c) => CrcCheck::against(f.summary_crc, c),
            Err(_) => CrcCheck::Unreadable,
        },
        None => CrcCheck::Invalid {
            recorded: f.summary_crc,
            computed: 0,
        },
    };
    let data_end = data_end_offset(src, f.summary_start);
    let (summary, summary_error) = if summary_crc.is_invalid() {
        (None, Some(format!("its CRC {summary_crc}")))
    } else if f.summary_start == 0 {
        (None, None)
    } else if summary_crc == CrcCheck::NotRecorded && len - f.summary_start > MAX_UNCHECKED_SUMMARY
    {
        // No CRC vouches for the summary's offset: a corrupt one must not load the file.
        (
            None,
            Some(format!(
                "it would span {} bytes and no CRC vouches for its start",
                len - f.summary_start
            )),
        )
    } else {
        let base = f.summary_start;
        match src.read(base, len - base) {
            Err(e) => (None, Some(format!("unreadable ({e})"))),
            Ok(tail) => match read_summary(&tail, base, len) {
                Err(e) => (None, Some(e)),
                Ok(None) => (None, None),
                Ok(Some(s)) => (from_summary(src, s), None),
            },
        }
    };
    End {
        footer: Some(f),
        summary_crc,
        summary,
        summary_error,
        data_end,
    }
}

fn within(src: &Source, offset: u64, length: u64) -> bool {
    offset
        .checked_add(length)
        .is_some_and(|end| end <= src.len())
}

/// The record that `offset` and `length` (from an index) point to.
fn indexed_record(src: &Source, offset: u64, length: u64) -> Option<(u8, Vec<u8>)> {
    if !within(src, offset, length) || length < 9 {
        return None;
    }
    let bytes = src.read(offset, length).ok()?;
    let (opcode, body) = frame(&bytes, 0).ok()?;
    (9 + body.len() as u64 == length).then(|| (opcode, body.to_vec()))
}

/// The summary's pieces, or None if it leaves something out (then the file is scanned).
fn from_summary(src: &Source, summary: mcap::Summary) -> Option<FromSummary> {
    let len = src.len();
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
        if !within(src, c.chunk_start_offset, c.chunk_length)
            || !within(src, data_offset, c.compressed_size)
            || c.chunk_length > super::source::MAX_RECORD_BYTES
            || chunk::plausible(&c.compression, c.compressed_size, c.uncompressed_size).is_err()
            || c.message_index_offsets.values().any(|&o| o >= len)
        {
            return None;
        }
    }
    let mut metadata = Vec::new();
    for idx in &summary.metadata_indexes {
        let (opcode, body) = indexed_record(src, idx.offset, idx.length)?;
        match parse(opcode, &body).ok()? {
            records::Record::Metadata(m) => metadata.push(MetadataRecord {
                name: m.name,
                entries: m.metadata,
            }),
            _ => return None,
        }
    }
    let mut attachments = Vec::new();
    let mut damaged_attachments = Vec::new();
    for idx in &summary.attachment_indexes {
        let (opcode, body) = indexed_record(src, idx.offset, idx.length)?;
        match parse(opcode, &body).ok()? {
            records::Record::Attachment { header, .. }
                if integrity::attachment_crc(&body).is_invalid() =>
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
    let spans = spans(src, &summary.chunk_indexes);
    Some(FromSummary {
        summary,
        metadata,
        attachments,
        damaged_attachments,
        spans,
    })
}

/// The log times of one channel's messages in one chunk, from its message index record.
pub(crate) fn message_index(src: &Source, chunk: &ChunkIndex, channel: u16) -> Option<Vec<u64>> {
    let at = *chunk.message_index_offsets.get(&channel)?;
    let end = chunk
        .chunk_start_offset
        .checked_add(chunk.chunk_length)?
        .checked_add(chunk.message_index_length)?;
    let head = src.read(at, 9).ok()?;
    let mut n = [0u8; 8];
    n.copy_from_slice(&head[1..9]);
    let len = u64::from_le_bytes(n);
    // A message index lies within the chunk's message index section.
    if head[0] != op::MESSAGE_INDEX || at.checked_add(9)?.checked_add(len)? > end {
        return None;
    }
    let body = src.read(at + 9, len).ok()?;
    match parse(op::MESSAGE_INDEX, &body).ok()? {
        records::Record::MessageIndex(m) if m.channel_id == channel => {
            Some(m.records.iter().map(|e| e.log_time).collect())
        }
        _ => None,
    }
}

/// First and last log time per channel, reading the message indexes of only the chunks that
/// can hold a channel's first or last message: chunks in order of their start (end) time,
/// stopping at the first whose start is past (end is before) the earliest (latest) time found.
/// For the usual file, whose chunks follow each other in time, one or two per channel and end.
fn spans(src: &Source, chunks: &[ChunkIndex]) -> Option<BTreeMap<u16, (u64, u64)>> {
    let mut by_channel: BTreeMap<u16, Vec<&ChunkIndex>> = BTreeMap::new();
    for c in chunks {
        for &id in c.message_index_offsets.keys() {
            by_channel.entry(id).or_default().push(c);
        }
    }
    let mut out = BTreeMap::new();
    for (id, mut list) in by_channel {
        list.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        let mut first: Option<u64> = None;
        for c in &list {
            if first.is_some_and(|f| c.message_start_time >= f) {
                break;
            }
            let times = message_index(src, c, id)?;
            first = times.iter().copied().chain(first).min();
        }
        list.sort_by_key(|c| (std::cmp::Reverse(c.message_end_time), c.chunk_start_offset));
        let mut last: Option<u64> = None;
        for c in &list {
            if last.is_some_and(|l| c.message_end_time <= l) {
                break;
            }
            let times = message_index(src, c, id)?;
            last = times.iter().copied().chain(last).max();
        }
        if let Some(span) = first.zip(last) {
            out.insert(id, span);
        }
    }
    Some(out)
}

/// Offset of the data end record just before the summary (or the footer, in a file without a
/// summary), if one is there.
fn data_end_offset(src: &Source, summary_start: u64) -> Option<u64> {
    let next = if summary_start == 0 {
        src.len()
            .checked_sub(mcap::MAGIC.len() as u64 + integrity::FOOTER_RECORD)?
    } else {
        summary_start
    };
    let at = next.checked_sub(integrity::DATA_END_RECORD)?;
    let bytes = src.read(at, integrity::DATA_END_RECORD).ok()?;
    let (opcode, body) = frame(&bytes, 0).ok()?;
    (opcode == op::DATA_END && body.len() == 4).then_some(at)
}

/// The data end record's CRC field at `at`.
pub(crate) fn data_end_crc(src: &Source, at: u64) -> Option<u32> {
    let b = src.read(at + 9, 4).ok()?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}
