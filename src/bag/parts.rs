//! Several MCAP files read as one recording: the parts of a split recording, in order (one file
//! is the case of one part). What `export`, `replay` and `replay --to-node` read goes through
//! here, so a bag folder and a single file give the same messages.
//!
//! The parts are read one after the other, each in its own log-time order, as rosbag2's
//! sequential reader does: a split recording's parts follow each other in time, and only the
//! part being read holds a chunk in memory. A channel is the same in every part if its topic,
//! encoding and schema (name, encoding, text) are; it keeps the id of the part that first has it
//! (so one file reads exactly as before) and takes a free id if that one is taken.

use super::BagError;
use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::{Messages, ReadOptions};
use super::reader::{Bag, BagMessage, ChannelInfo, Damage};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Anything that reads as one recording: a [`Bag`], or a [`super::folder::BagSet`].
pub trait Recording {
    fn parts(&self) -> Parts<'_>;
}

impl Recording for Bag {
    fn parts(&self) -> Parts<'_> {
        Parts::new(self.path(), vec![self])
    }
}

/// The files of one recording, in order, with one table of channels over them.
pub struct Parts<'b> {
    path: &'b Path,
    bags: Vec<&'b Bag>,
    channels: BTreeMap<u16, ChannelInfo>,
    /// (part, the part's channel id) → the channel's id here.
    ids: HashMap<(usize, u16), u16>,
    /// Parts left out before these (indexes into `bags`): the recording has a gap there.
    gaps: Vec<usize>,
}

/// The identity of a channel across files.
fn same_channel(a: &ChannelInfo, b: &ChannelInfo) -> bool {
    let schema = |c: &ChannelInfo| {
        c.schema
            .as_ref()
            .map(|s| (s.name.clone(), s.encoding.clone(), s.data.clone()))
    };
    a.topic == b.topic && a.message_encoding == b.message_encoding && schema(a) == schema(b)
}

impl<'b> Parts<'b> {
    /// `bags` in order; `path` names them together (the folder, or the one file).
    pub fn new(path: &'b Path, bags: Vec<&'b Bag>) -> Self {
        let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
        let mut ids = HashMap::new();
        for (i, bag) in bags.iter().enumerate() {
            for c in bag.channels() {
                let found = channels
                    .iter()
                    .find(|(_, u)| same_channel(u, c))
                    .map(|(id, _)| *id);
                let id = match found {
                    Some(id) => {
                        let u = channels.get_mut(&id).expect("just found");
                        u.message_count += c.message_count;
                        u.first_log_time = min_some(u.first_log_time, c.first_log_time);
                        u.last_log_time = max_some(u.last_log_time, c.last_log_time);
                        id
                    }
                    None => {
                        let id = if channels.contains_key(&c.id) {
                            (0..=u16::MAX)
                                .find(|k| !channels.contains_key(k))
                                .unwrap_or(c.id)
                        } else {
                            c.id
                        };
                        channels.insert(id, ChannelInfo { id, ..c.clone() });
                        id
                    }
                };
                ids.insert((i, c.id), id);
            }
        }
        Self {
            path,
            bags,
            channels,
            ids,
            gaps: Vec::new(),
        }
    }

    /// Marks a gap before each of `before` (a part that could not be opened was left out).
    pub fn with_gaps(mut self, before: Vec<usize>) -> Self {
        self.gaps = before;
        self
    }

    /// The log time where the first gap in the recording ends: what comes after it followed
    /// a part that was left out (None: no gap, or only at the end).
    pub fn first_gap_end(&self) -> Option<u64> {
        self.gaps
            .iter()
            .filter_map(|&i| self.bags.get(i).and_then(|b| b.time_span()))
            .map(|(start, _)| start)
            .min()
    }

    /// Parts left out (a gap before each of these indexes into [`Parts::bags`]).
    pub fn gaps(&self) -> &[usize] {
        &self.gaps
    }

    /// The folder, or the one file.
    pub fn path(&self) -> &Path {
        self.path
    }

    /// The files, in order.
    pub fn bags(&self) -> &[&'b Bag] {
        &self.bags
    }

    pub fn channels(&self) -> impl Iterator<Item = &ChannelInfo> {
        self.channels.values()
    }

    pub fn channels_on(&self, topic: &str) -> impl Iterator<Item = &ChannelInfo> {
        self.channels.values().filter(move |c| c.topic == topic)
    }

    /// Readable messages in every part.
    pub fn message_count(&self) -> u64 {
        self.bags.iter().map(|b| b.message_count()).sum()
    }

    /// Log times of the first and last readable message of any part.
    pub fn time_span(&self) -> Option<(u64, u64)> {
        self.bags
            .iter()
            .filter_map(|b| b.time_span())
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// The entries of the first metadata record named `name`, in the first part that has one.
    pub fn metadata_record(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.bags.iter().find_map(|b| b.metadata_record(name))
    }

    /// Where reading stopped early in the first part that is crashed or damaged, with the
    /// part's file named when there are several.
    pub fn damage(&self) -> Option<(&Path, &Damage)> {
        self.bags
            .iter()
            .find_map(|b| b.damage().map(|d| (b.path(), d)))
    }

    /// What stopped a read early, as a sentence (the part named when there are several).
    pub fn damage_reason(&self, damage: (&Path, &Damage)) -> String {
        if self.bags.len() > 1 {
            format!("{}: {}", damage.0.display(), damage.1.reason)
        } else {
            damage.1.reason.clone()
        }
    }

    /// Every readable message: part after part, each in log-time order.
    pub fn read(&self, options: ReadOptions) -> PartsMessages<'_> {
        PartsMessages {
            parts: self,
            options,
            at: 0,
            current: None,
            skipped: Vec::new(),
            lost: None,
            data_section: None,
            done: false,
        }
    }
}

fn min_some(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    }
}

fn max_some(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, y) => x.or(y),
    }
}

/// The data sections of several files as one check: the worst of them (a failing CRC, then an
/// unreadable one, then one not recorded or not checked; valid only if every one is).
fn worse(a: CrcCheck, b: CrcCheck) -> CrcCheck {
    let rank = |c: &CrcCheck| match c {
        CrcCheck::Invalid { .. } => 4,
        CrcCheck::Unreadable => 3,
        CrcCheck::NotRecorded => 2,
        CrcCheck::Unchecked => 1,
        CrcCheck::Valid => 0,
    };
    if rank(&b) > rank(&a) { b } else { a }
}

/// The iterator of [`Parts::read`]. A part's data section is checked when its last message has
/// been read: with [`super::messages::OnDamage::Stop`], a failing one ends the read with an
/// error naming the part.
pub struct PartsMessages<'p> {
    parts: &'p Parts<'p>,
    options: ReadOptions,
    at: usize,
    current: Option<Messages<'p>>,
    skipped: Vec<DamagedChunk>,
    lost: Option<Damage>,
    data_section: Option<CrcCheck>,
    done: bool,
}

impl PartsMessages<'_> {
    /// Damaged chunks left out so far, each naming its file when there are several parts.
    pub fn skipped(&self) -> Vec<DamagedChunk> {
        let mut out = self.skipped.clone();
        if let Some(m) = &self.current {
            out.extend(self.named(m.skipped()));
        }
        out
    }

    /// The unreadable end of the first finished part that could not be read through, once left
    /// out.
    pub fn lost(&self) -> Option<&Damage> {
        self.lost
            .as_ref()
            .or_else(|| self.current.as_ref().and_then(|m| m.lost()))
    }

    /// After a read to the end, the data sections' CRCs, as one (errors came during the read).
    pub fn data_section(&self) -> Result<CrcCheck, BagError> {
        Ok(self.data_section.unwrap_or(CrcCheck::Unchecked))
    }

    fn named(&self, chunks: &[DamagedChunk]) -> Vec<DamagedChunk> {
        let several = self.parts.bags.len() > 1;
        chunks
            .iter()
            .map(|c| DamagedChunk {
                file: match (several, &c.file) {
                    (true, None) => self
                        .parts
                        .bags
                        .get(self.at)
                        .map(|b| b.path().display().to_string()),
                    _ => c.file.clone(),
                },
                ..c.clone()
            })
            .collect()
    }

    /// Closes the part being read: its skipped chunks, lost end and data section kept.
    fn close_part(&mut self, m: Messages<'_>) -> Result<(), BagError> {
        let named = self.named(m.skipped());
        self.skipped.extend(named);
        if self.lost.is_none() {
            self.lost = m.lost().cloned();
        }
        let crc = m.data_section()?;
        self.data_section = Some(self.data_section.map_or(crc, |c| worse(c, crc)));
        Ok(())
    }
}

impl<'p> Iterator for PartsMessages<'p> {
    type Item = Result<BagMessage<'p>, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let parts = self.parts;
            let Some(bag) = parts.bags.get(self.at) else {
                self.done = true;
                break;
            };
            let current = self.current.get_or_insert_with(|| bag.read(self.options));
            match current.next() {
                Some(Ok(m)) => {
                    let id = parts.ids.get(&(self.at, m.channel.id)).copied();
                    let Some(channel) = id.and_then(|id| parts.channels.get(&id)) else {
                        self.done = true;
                        return Some(Err(BagError::Format(format!(
                            "{}: channel {} is not in the recording's table",
                            bag.path().display(),
                            m.channel.id
                        ))));
                    };
                    return Some(Ok(BagMessage { channel, ..m }));
                }
                Some(Err(e)) => {
                    self.done = true;
                    return Some(Err(e));
                }
                None => {
                    if let Some(m) = self.current.take()
                        && let Err(e) = self.close_part(m)
                    {
                        self.done = true;
                        return Some(Err(e));
                    }
                    self.at += 1;
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_data_section_stands_for_the_parts() {
        let bad = CrcCheck::Invalid {
            recorded: 1,
            computed: 2,
        };
        assert_eq!(worse(CrcCheck::Valid, CrcCheck::Valid), CrcCheck::Valid);
        assert_eq!(worse(CrcCheck::Valid, bad), bad);
        assert_eq!(worse(bad, CrcCheck::Unreadable), bad);
        assert_eq!(
            worse(CrcCheck::NotRecorded, CrcCheck::Valid),
            CrcCheck::NotRecorded
        );
        assert_eq!(min_some(None, Some(3)), Some(3));
        assert_eq!(max_some(Some(4), Some(3)), Some(4));
    }
}
