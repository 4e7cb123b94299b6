//! The messages of an opened recording, chunk by chunk: each chunk is read, its sizes checked
//! against the summary's chunk index, decompressed and its CRC checked before any of its
//! messages is given out. A damaged chunk stops the read with an error naming it
//! ([`OnDamage::Stop`], the default) or is left out and listed ([`OnDamage::Skip`]).
//!
//! Order: log time, ties in file order, for chunked files (every ROS 2 recording), merged over
//! the chunks whose time ranges overlap, with only those chunks in memory; file order for the
//! rare file whose messages sit outside chunks.

use super::BagError;
use super::chunk;
use super::integrity::{ChunkFault, CrcCheck, DamagedChunk};
use super::reader::{Bag, BagMessage, Damage, parse};
use super::source::{Source, Window};
use mcap::records::{self, ChunkIndex, MessageHeader, op};
use std::collections::VecDeque;

/// What a read does at a damaged chunk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnDamage {
    /// End with [`BagError::DamagedChunk`] (or [`BagError::Unreadable`]) before any message
    /// of the damaged chunk or after it.
    #[default]
    Stop,
    /// Leave it out, list it in [`Messages::skipped`], and go on.
    Skip,
}

/// How to read the messages of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    pub on_damage: OnDamage,
    /// Check each chunk's CRC (always, except to measure what checking costs).
    #[doc(hidden)]
    pub check_crcs: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            on_damage: OnDamage::Stop,
            check_crcs: true,
        }
    }
}

impl ReadOptions {
    /// Stop at a damaged chunk, or (`skip`) leave it out and go on.
    pub fn skipping(skip: bool) -> Self {
        Self {
            on_damage: if skip { OnDamage::Skip } else { OnDamage::Stop },
            ..Self::default()
        }
    }
}

/// A chunk still to read: one the file's index lists, or one the scan already found damaged.
enum Planned<'a> {
    Chunk(&'a ChunkIndex),
    Damaged(&'a DamagedChunk),
}

impl Planned<'_> {
    fn key(&self) -> (u64, u64) {
        match self {
            Planned::Chunk(c) => (c.message_start_time, c.chunk_start_offset),
            Planned::Damaged(d) => (d.start_ns.unwrap_or(0), d.offset),
        }
    }
}

/// A chunk read, with the messages it still has to give, in log-time order.
struct Loaded {
    offset: u64,
    messages: VecDeque<(MessageHeader, Vec<u8>)>,
}

enum Inner<'a> {
    Chunked {
        plan: VecDeque<Planned<'a>>,
        loaded: Vec<Loaded>,
    },
    Linear {
        pos: u64,
        /// The messages of the chunk being read, in file order.
        pending: VecDeque<(MessageHeader, Vec<u8>)>,
    },
    /// The end of the messages; what remains is to report an unreadable tail, if any.
    Tail,
    Done,
}

/// The iterator of [`Bag::read`].
pub struct Messages<'a> {
    bag: &'a Bag,
    options: ReadOptions,
    inner: Inner<'a>,
    skipped: Vec<DamagedChunk>,
    lost: Option<Damage>,
    chunks_read: u64,
    chunks_without_crc: u64,
    unpacker: chunk::Unpacker,
    section: SectionCrc,
    window: Window<'a>,
}

/// The data section's CRC, computed as the chunks are read when they come in file order (the
/// usual file): each chunk record's bytes as read, and the bytes between chunks (message
/// indexes, metadata) read for it, so that a whole read reads the file once.
struct SectionCrc {
    hasher: crc32fast::Hasher,
    /// Bytes hashed so far: `0..pos`.
    pos: u64,
    /// False once a chunk came before `pos` (then the section is hashed again at the end).
    in_order: bool,
}

impl SectionCrc {
    /// The chunk record at `at` (its opcode and length, then `body`).
    fn feed(&mut self, src: &Source, at: u64, body: &[u8]) {
        if !self.in_order || at < self.pos || src.hash_into(self.pos, at, &mut self.hasher).is_err()
        {
            self.in_order = false;
            return;
        }
        self.hasher.update(&[op::CHUNK]);
        self.hasher.update(&(body.len() as u64).to_le_bytes());
        self.hasher.update(body);
        self.pos = at + 9 + body.len() as u64;
    }

    /// The CRC of `0..end`: the rest hashed on, or all of it again if the chunks came out of
    /// order.
    fn finish(&self, src: &Source, end: u64) -> Result<u32, std::io::Error> {
        if self.in_order && self.pos <= end {
            let mut h = self.hasher.clone();
            src.hash_into(self.pos, end, &mut h)?;
            Ok(h.finalize())
        } else {
            src.crc32(0, end)
        }
    }
}

impl<'a> Messages<'a> {
    pub(crate) fn new(bag: &'a Bag, options: ReadOptions) -> Self {
        let inner = if bag.loose_messages() == 0 {
            let mut plan: Vec<Planned> = bag.chunk_indexes().iter().map(Planned::Chunk).collect();
            plan.extend(bag.damaged_chunks().iter().map(Planned::Damaged));
            plan.sort_by_key(Planned::key);
            Inner::Chunked {
                plan: plan.into(),
                loaded: Vec::new(),
            }
        } else {
            Inner::Linear {
                pos: mcap::MAGIC.len() as u64,
                pending: VecDeque::new(),
            }
        };
        Self {
            bag,
            options,
            inner,
            skipped: Vec::new(),
            lost: None,
            chunks_read: 0,
            chunks_without_crc: 0,
            unpacker: chunk::Unpacker::default(),
            section: SectionCrc {
                hasher: crc32fast::Hasher::new(),
                pos: 0,
                in_order: true,
            },
            window: Window::new(bag.source()),
        }
    }

    /// The damaged chunks left out so far ([`OnDamage::Skip`]), in the order they were met.
    pub fn skipped(&self) -> &[DamagedChunk] {
        &self.skipped
    }

    /// The unreadable end of a finished file that could not be read through, once left out
    /// ([`OnDamage::Skip`]).
    pub fn lost(&self) -> Option<&Damage> {
        self.lost.as_ref()
    }

    /// Chunks read and found whole so far.
    pub fn chunks_read(&self) -> u64 {
        self.chunks_read
    }

    /// Of those, chunks whose writer recorded no CRC (0), which could not be checked.
    pub fn chunks_without_crc(&self) -> u64 {
        self.chunks_without_crc
    }

    /// After a read to the end, the data section's CRC; with [`OnDamage::Stop`], an error if it
    /// fails although every chunk was whole (a record outside the chunks is damaged: the
    /// header, a metadata, schema or channel record, a chunk header or a message index).
    pub fn data_section(&self) -> Result<CrcCheck, BagError> {
        if !self.options.check_crcs {
            return Ok(CrcCheck::Unchecked);
        }
        let crc = match self.bag.data_section_to_check() {
            Some((end, Some(recorded))) if matches!(self.inner, Inner::Done) => {
                match self.section.finish(self.bag.source(), end) {
                    Ok(computed) => CrcCheck::against(recorded, computed),
                    Err(_) => CrcCheck::Unreadable,
                }
            }
            _ => self.bag.data_section_crc(),
        };
        match crc {
            CrcCheck::Invalid { recorded, computed }
                if self.options.on_damage == OnDamage::Stop && self.skipped.is_empty() =>
            {
                Err(BagError::DataSection {
                    path: self.bag.path().to_path_buf(),
                    recorded,
                    computed,
                    chunks: self.chunks_read,
                })
            }
            c => Ok(c),
        }
    }

    /// A damaged chunk met: an error to end with, or None to go on without it.
    fn damaged(&mut self, chunk: DamagedChunk) -> Option<BagError> {
        match self.options.on_damage {
            OnDamage::Stop => Some(BagError::DamagedChunk {
                path: self.bag.path().to_path_buf(),
                chunk: Box::new(chunk),
            }),
            OnDamage::Skip => {
                self.skipped.push(chunk);
                None
            }
        }
    }

    /// The messages of one chunk, checked whole, in log-time order (ties in file order).
    fn load(&mut self, index: &ChunkIndex) -> Result<Loaded, ChunkFault> {
        let body = self.bag.chunk_body(index);
        if let (Ok(b), true) = (&body, self.options.check_crcs) {
            self.section
                .feed(self.bag.source(), index.chunk_start_offset, b);
        }
        let body = body?;
        let header = chunk::header(&body)?;
        if (
            &header.compression,
            header.compressed_size,
            header.uncompressed_size,
        ) != (
            &index.compression,
            index.compressed_size,
            index.uncompressed_size,
        ) {
            return Err(ChunkFault::Header(format!(
                "disagrees with the chunk index (`{}`, {} -> {} bytes; the index says `{}`, {} -> {})",
                header.compression,
                header.compressed_size,
                header.uncompressed_size,
                index.compression,
                index.compressed_size,
                index.uncompressed_size
            )));
        }
        let mut messages = self.unpacker.messages(&body, self.options.check_crcs)?;
        if let Some((h, _)) = messages
            .iter()
            .find(|(h, _)| self.bag.channel(h.channel_id).is_none())
        {
            return Err(ChunkFault::UnknownChannel(h.channel_id));
        }
        if !messages.is_sorted_by_key(|(h, _)| h.log_time) {
            messages.sort_by_key(|(h, _)| h.log_time);
        }
        self.chunks_read += 1;
        if header.uncompressed_crc == 0 {
            self.chunks_without_crc += 1;
        }
        Ok(Loaded {
            offset: index.chunk_start_offset,
            messages: messages.into(),
        })
    }

    fn next_chunked(&mut self) -> Option<Result<BagMessage<'a>, BagError>> {
        loop {
            let Inner::Chunked { plan, loaded } = &mut self.inner else {
                return None;
            };
            let head = loaded
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.messages.front().map(|m| (m.0.log_time, c.offset, i)))
                .min();
            let due = plan
                .front()
                .is_some_and(|p| head.is_none_or(|(t, _, _)| p.key().0 <= t));
            if due {
                let loaded_chunk = match plan.pop_front() {
                    Some(Planned::Chunk(index)) => self
                        .load(index)
                        .map_err(|fault| self.bag.describe_chunk(index, fault)),
                    Some(Planned::Damaged(d)) => Err(d.clone()),
                    None => continue,
                };
                match loaded_chunk {
                    Ok(c) => {
                        if let Inner::Chunked { loaded, .. } = &mut self.inner {
                            loaded.push(c);
                        }
                    }
                    Err(d) => {
                        if let Some(e) = self.damaged(d) {
                            return Some(Err(e));
                        }
                    }
                }
                continue;
            }
            let (_, _, i) = head?;
            let (header, data) = loaded[i].messages.pop_front()?;
            if loaded[i].messages.is_empty() {
                loaded.swap_remove(i);
            }
            return Some(self.bag.message(header, data));
        }
    }

    fn next_linear(&mut self) -> Option<Result<BagMessage<'a>, BagError>> {
        let bag = self.bag;
        loop {
            let Inner::Linear { pos, pending } = &mut self.inner else {
                return None;
            };
            if let Some((header, data)) = pending.pop_front() {
                return Some(bag.message(header, data));
            }
            if *pos >= bag.data_stop() {
                return None;
            }
            let at = *pos;
            let (opcode, body) = match self.window.record(at) {
                Ok(f) => f,
                Err(e) => return Some(Err(BagError::Format(e))),
            };
            *pos += 9 + body.len() as u64;
            let end = *pos;
            match parse(opcode, body) {
                Ok(records::Record::Message { header, data }) => {
                    return Some(bag.message(header, data.into_owned()));
                }
                Ok(records::Record::Chunk { header, .. }) => {
                    let index = ChunkIndex {
                        message_start_time: header.message_start_time,
                        message_end_time: header.message_end_time,
                        chunk_start_offset: at,
                        chunk_length: end - at,
                        message_index_offsets: Default::default(),
                        message_index_length: 0,
                        compression: header.compression.clone(),
                        compressed_size: header.compressed_size,
                        uncompressed_size: header.uncompressed_size,
                    };
                    match self.unpacker.messages(body, self.options.check_crcs) {
                        Ok(msgs) => {
                            self.chunks_read += 1;
                            if let Inner::Linear { pending, .. } = &mut self.inner {
                                pending.extend(msgs);
                            }
                        }
                        Err(fault) => {
                            let d = bag.describe_chunk(&index, fault);
                            if let Some(e) = self.damaged(d) {
                                return Some(Err(e));
                            }
                        }
                    }
                }
                Ok(records::Record::DataEnd(_)) | Ok(records::Record::Footer(_)) => {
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
        let item = match self.inner {
            Inner::Chunked { .. } => self.next_chunked(),
            Inner::Linear { .. } => self.next_linear(),
            Inner::Tail => {
                self.inner = Inner::Done;
                let damage = self.bag.damage().filter(|_| self.bag.has_footer())?;
                return match self.options.on_damage {
                    OnDamage::Stop => Some(Err(BagError::Unreadable {
                        path: self.bag.path().to_path_buf(),
                        damage: damage.clone(),
                    })),
                    OnDamage::Skip => {
                        self.lost = Some(damage.clone());
                        None
                    }
                };
            }
            Inner::Done => return None,
        };
        match &item {
            None => {
                self.inner = Inner::Tail;
                return self.next();
            }
            Some(Err(_)) => self.inner = Inner::Done,
            Some(Ok(_)) => {}
        }
        item
    }
}
