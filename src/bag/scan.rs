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
use super::reader::{AttachmentRecord, Damage, Defs, MetadataRecord, Tally, frame, op_name, parse};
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
    pub data_stop: usize,
    pub damage: Option<Damage>,
    /// The data section's CRC, if the scan reached the data end record.
    pub data_crc: CrcCheck,
}

/// Reads one chunk whole: its schemas, channels and per-channel message tallies.
fn read_chunk(
    unpacker: &mut chunk::Unpacker,
    record: &[u8],
    defs: &Defs,
) -> Result<(Defs, BTreeMap<u16, Tally>), ChunkFault> {
    let mut defs = defs.clone();
    let mut tallies: BTreeMap<u16, Tally> = BTreeMap::new();
    unpacker.records(record, true, |r| {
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

impl Scan {
    fn add_chunk(
        &mut self,
        header: records::ChunkHeader,
        tallies: BTreeMap<u16, Tally>,
        at: (usize, usize),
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
                chunk_start_offset: pos as u64,
                chunk_length: (next - pos) as u64,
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
    pos: usize,
    next: usize,
    header: Option<&records::ChunkHeader>,
    fault: ChunkFault,
) -> DamagedChunk {
    DamagedChunk {
        offset: pos as u64,
        length: (next - pos) as u64,
        start_ns: header.map(|h| h.message_start_time),
        end_ns: header.map(|h| h.message_end_time),
        topics: Vec::new(),
        messages: None,
        fault,
    }
}

/// Scans `data` from `start` (the end of the header record).
pub(crate) fn scan(data: &[u8], start: usize) -> Scan {
    let mut s = Scan::default();
    let mut unpacker = chunk::Unpacker::default();
    let mut pos = start;
    // Whether the records since the last chunk follow a damaged one (its message indexes).
    let mut after_damaged = false;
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
        let next = pos + 9 + body.len();
        let record = match parse(opcode, body) {
            Ok(r) => r,
            Err(e) if opcode == op::CHUNK => {
                let fault = ChunkFault::Header(format!("is unreadable ({e})"));
                s.damaged_chunks.push(damaged(pos, next, None, fault));
                after_damaged = true;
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
                s.data_crc = CrcCheck::of(end.data_section_crc, &data[..pos]);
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
                after_damaged = false;
                match read_chunk(&mut unpacker, &data[pos..next], &s.defs) {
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
        pos = next;
    }
    s.data_stop = pos;
    s
}
