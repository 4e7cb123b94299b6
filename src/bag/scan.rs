//! A file read record by record from its header on, for a file whose summary is missing (a
//! crash), unreadable or fails its CRC: what it defines, what its chunks hold, which chunks are
//! damaged, and where reading had to stop.
//!
//! Every chunk is unpacked and its CRC checked here. A damaged chunk whose record is framed
//! (its length leads to the next record) is stepped over and described, with the message index
//! records that follow it; the scan stops only where the framing is lost: a record cut by the end
//! of the file (a crash) or one whose length or body is unreadable. The data section's CRC is
//! computed on the way when the scan reaches the data end record.

use super::chunk;
use super::integrity::{self, ChunkFault, CrcCheck, DamagedChunk};
use super::reader::{AttachmentRecord, Damage, Defs, MetadataRecord, Tally, op_name, parse};
use super::source::{Source, Window};
use mcap::records::{self, ChunkIndex, op};
use std::collections::{BTreeMap, BTreeSet};

/// What a record-by-record scan found.
#[derive(Default)]
pub(crate) struct Scan {
    pub defs: Defs,
    pub tallies: BTreeMap<u16, Tally>,
    pub metadata: Vec<MetadataRecord>,
    pub attachments: Vec<AttachmentRecord>,
    /// Readable chunks holding messages.
    pub chunks: Vec<ChunkIndex>,
    /// Readable chunks.
    pub chunk_count: u64,
    pub compressions: BTreeSet<String>,
    pub damaged_chunks: Vec<DamagedChunk>,
    pub damaged_attachments: Vec<String>,
    pub loose: u64,
    pub data_stop: u64,
    pub damage: Option<Damage>,
    /// The data section's CRC, if the scan reached the data end record.
    pub data_crc: CrcCheck,
}

/// Reads one chunk whole: its schemas, channels and per-channel message tallies.
fn read_chunk(
    unpacker: &mut chunk::Unpacker,
    body: &[u8],
    defs: &Defs,
) -> Result<(Defs, BTreeMap<u16, Tally>), ChunkFault> {
    let mut defs = defs.clone();
    let mut tallies: BTreeMap<u16, Tally> = BTreeMap::new();
    unpacker.records(body, true, |r| {
        match r {
            records::Record::Schema { header, data } => {
                defs.schema(header, &data).map_err(ChunkFault::Records)?
            }
            records::Record::Channel(ch) => defs.channel(ch).map_err(ChunkFault::Records)?,
            records::Record::Message { header, .. } => {
                if !defs.channels.contains_key(&header.channel_id) {
                    return Err(ChunkFault::UnknownChannel(header.channel_id));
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
fn summary_defs(window: &mut Window, mut pos: u64, end: u64, defs: &mut Defs) {
    while pos < end {
        let Ok((opcode, body)) = window.record(pos) else {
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
        pos += 9 + body.len() as u64;
    }
}

impl Scan {
    fn add_chunk(
        &mut self,
        header: records::ChunkHeader,
        tallies: BTreeMap<u16, Tally>,
        at: (u64, u64),
    ) {
        let (pos, next) = at;
        let (mut first, mut last) = (u64::MAX, 0u64);
        for (id, t) in tallies {
            let all = self.tallies.entry(id).or_default();
            all.count += t.count;
            if let (Some(f), Some(l)) = (t.first, t.last) {
                first = first.min(f);
                last = last.max(l);
                all.first = Some(all.first.map_or(f, |x| x.min(f)));
                all.last = Some(all.last.map_or(l, |x| x.max(l)));
            }
        }
        self.chunk_count += 1;
        self.compressions.insert(header.compression.clone());
        if first <= last {
            self.chunks.push(ChunkIndex {
                message_start_time: first,
                message_end_time: last,
                chunk_start_offset: pos,
                chunk_length: next - pos,
                message_index_offsets: BTreeMap::new(),
                message_index_length: 0,
                compression: header.compression,
                compressed_size: header.compressed_size,
                uncompressed_size: header.uncompressed_size,
            });
        }
    }

    /// A message index record right after a damaged chunk tells what that chunk held.
    fn describe_damaged(&mut self, index: &records::MessageIndex) {
        let Some(d) = self.damaged_chunks.last_mut() else {
            return;
        };
        let topic = self.defs.channels.get(&index.channel_id).map_or_else(
            || format!("channel {}", index.channel_id),
            |c| c.topic.clone(),
        );
        if !d.topics.contains(&topic) {
            d.topics.push(topic);
        }
        d.messages = Some(d.messages.unwrap_or(0) + index.records.len() as u64);
    }
}

fn damaged(
    pos: u64,
    next: u64,
    header: Option<&records::ChunkHeader>,
    fault: ChunkFault,
) -> DamagedChunk {
    DamagedChunk {
        offset: pos,
        length: next - pos,
        start_ns: header.map(|h| h.message_start_time),
        end_ns: header.map(|h| h.message_end_time),
        topics: Vec::new(),
        messages: None,
        fault,
        file: None,
    }
}

/// Scans `src` from `start` (the end of the header record), hashing every byte on the way for
/// the data section's CRC.
pub(crate) fn scan(src: &Source, start: u64) -> Scan {
    let mut s = Scan::default();
    let mut unpacker = chunk::Unpacker::default();
    let mut window = Window::new(src);
    let mut hasher = crc32fast::Hasher::new();
    let len = src.len();
    let mut pos = start;
    if src.hash_into(0, start, &mut hasher).is_err() {
        s.data_crc = CrcCheck::Unreadable;
    }
    // Whether the records since the last chunk follow a damaged one (its message indexes).
    let mut after_damaged = false;
    let damage = |pos: u64, in_chunk: bool, reason: String| Damage {
        offset: pos,
        in_chunk,
        unreadable_bytes: len - pos,
        reason,
    };
    loop {
        if pos == len {
            s.damage = Some(damage(
                pos,
                false,
                format!(
                    "the file ends at byte {pos}, after a whole record, with no data end record and no summary"
                ),
            ));
            break;
        }
        let (opcode, body) = match window.record(pos) {
            Ok(f) => f,
            Err(reason) => {
                let in_chunk = src.read(pos, 1).is_ok_and(|b| b[0] == op::CHUNK);
                s.damage = Some(damage(pos, in_chunk, reason));
                break;
            }
        };
        let next = pos + 9 + body.len() as u64;
        let record = match parse(opcode, body) {
            Ok(r) => r,
            Err(e) if opcode == op::CHUNK => {
                let fault = ChunkFault::Header(format!("is unreadable ({e})"));
                s.damaged_chunks.push(damaged(pos, next, None, fault));
                after_damaged = true;
                hash_record(&mut hasher, opcode, body);
                pos = next;
                continue;
            }
            Err(e) => {
                let reason = format!(
                    "the {} record at byte {pos} is unreadable: {e}",
                    op_name(opcode)
                );
                s.damage = Some(damage(pos, false, reason));
                break;
            }
        };
        let problem = match record {
            records::Record::DataEnd(end) => {
                if s.data_crc != CrcCheck::Unreadable {
                    s.data_crc = CrcCheck::against(end.data_section_crc, hasher.clone().finalize());
                }
                summary_defs(&mut window, next, len, &mut s.defs);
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
                after_damaged = false;
                match read_chunk(&mut unpacker, body, &s.defs) {
                    Ok((defs, tallies)) => {
                        s.defs = defs;
                        s.add_chunk(header, tallies, (pos, next));
                    }
                    Err(fault) => {
                        s.damaged_chunks
                            .push(damaged(pos, next, Some(&header), fault));
                        after_damaged = true;
                    }
                }
                None
            }
            records::Record::MessageIndex(index) => {
                if after_damaged {
                    s.describe_damaged(&index);
                }
                None
            }
            records::Record::Metadata(m) => {
                s.metadata.push(MetadataRecord {
                    name: m.name,
                    entries: m.metadata,
                });
                None
            }
            records::Record::Attachment { header, data, .. } => {
                match integrity::attachment_crc(body) {
                    CrcCheck::Invalid { .. } => s.damaged_attachments.push(format!(
                        "attachment {} at byte {pos}: its CRC fails",
                        header.name
                    )),
                    _ => s.attachments.push(AttachmentRecord {
                        name: header.name,
                        media_type: header.media_type,
                        log_time: header.log_time,
                        create_time: header.create_time,
                        data: data.into_owned(),
                    }),
                }
                None
            }
            _ => None,
        };
        if let Some(reason) = problem {
            let reason = format!("the {} record at byte {pos}: {reason}", op_name(opcode));
            s.damage = Some(damage(pos, false, reason));
            break;
        }
        hash_record(&mut hasher, opcode, body);
        pos = next;
    }
    s.data_stop = pos;
    s
}

/// Feeds one whole record (opcode, length, body) to the data section's hasher.
fn hash_record(hasher: &mut crc32fast::Hasher, opcode: u8, body: &[u8]) {
    hasher.update(&[opcode]);
    hasher.update(&(body.len() as u64).to_le_bytes());
    hasher.update(body);
}
