//! What `~/command` takes from the network: each sample's bytes checked before anything is
//! decoded ([`crate::msgs::inbound`]), the writer's type checked against ours (RustDDS matches
//! a writer to our reader by topic name alone), and every refusal counted by kind for
//! /diagnostics.

use crate::msgs::inbound::{self, Refusal, RefusalKind};
use crate::msgs::{self as m};
use ros2_client::dds::rustdds::{self, DomainParticipant, GUID, RepresentationIdentifier};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

/// A `~/command` sample, checked: the command, or why it was refused.
pub(super) struct Inbound(pub Result<m::WingCommand, Refusal>);

/// The decoder of `~/command`: never fails, so that every refusal keeps its kind.
#[derive(Clone, Copy)]
pub(super) struct CommandDecoder;

impl<'de> rustdds::no_key::Decode<'de, Inbound> for CommandDecoder {
    type Error = rustdds::serialization::Error;

    fn decode_bytes(
        self,
        body: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<Inbound, Self::Error> {
        Ok(Inbound(inbound::command(body, encoding.to_bytes())))
    }
}

/// What `~/command` refused, by [`RefusalKind`], and how many samples it never read.
#[derive(Debug, Default)]
pub struct InputCounts {
    counts: [AtomicU64; RefusalKind::ALL.len()],
    unread: AtomicU64,
}

impl InputCounts {
    /// Samples a writer sent that never reached the node: [`Unread`]'s count.
    pub fn unread(&self) -> u64 {
        self.unread.load(Ordering::Relaxed)
    }

    pub fn count(&self, kind: RefusalKind) {
        self.counts[kind.index()].fetch_add(1, Ordering::Relaxed);
    }

    pub fn get(&self, kind: RefusalKind) -> u64 {
        self.counts[kind.index()].load(Ordering::Relaxed)
    }

    pub fn total(&self) -> u64 {
        RefusalKind::ALL.iter().map(|k| self.get(*k)).sum()
    }
}

/// Writers remembered at most (a soak's clients come and go): past it the memory is cleared.
const WRITERS_REMEMBERED: usize = 256;

/// Whether a writer publishes our type, from the participant's discovery data, remembered per
/// writer GUID.
pub(super) struct WriterTypes {
    participant: DomainParticipant,
    /// The DDS type name of ours (`flapwing_msgs::msg::dds_::WingCommand_`).
    ours: String,
    known: HashMap<GUID, Option<String>>,
}

impl WriterTypes {
    pub fn new(participant: DomainParticipant, ours: String) -> Self {
        Self {
            participant,
            ours,
            known: HashMap::new(),
        }
    }

    /// Ok for a writer of our type; the type it declared otherwise (or that it is unknown: a
    /// writer no longer in discovery, which cannot be judged, is not trusted).
    pub fn check(&mut self, writer: GUID) -> Result<(), Refusal> {
        if !self.known.contains_key(&writer) {
            let found = self
                .participant
                .discovered_writers()
                .into_iter()
                .find(|w| w.writer_proxy.remote_writer_guid == writer)
                .map(|w| w.publication_topic_data.type_name);
            let Some(type_name) = found else {
                return Err(Refusal::WrongType("(writer not in discovery)".into()));
            };
            if self.known.len() >= WRITERS_REMEMBERED {
                self.known.clear();
            }
            let verdict = (type_name != self.ours).then_some(type_name);
            self.known.insert(writer, verdict);
        }
        match self.known.get(&writer) {
            Some(Some(other)) => Err(Refusal::WrongType(other.clone())),
            _ => Ok(()),
        }
    }
}

/// Finds the `~/command` samples that were sent but never read, from each writer's sequence
/// numbers: a reliable keep-last writer overwrites what its reader has not acknowledged, and the
/// reader's own history drops what the node has not taken, both silently (the writer sends a GAP).
/// A sample that failed to deserialize has no sequence number to show, so it is set against
/// the next gap found (at most that many unread samples can be missed this way).
#[derive(Debug, Default)]
pub(super) struct Unread {
    last: HashMap<GUID, i64>,
    without_number: u64,
}

impl Unread {
    /// A sample of `writer` numbered `seq`; returns how many of its numbers were skipped. The
    /// first sample of a writer sets where it starts (a volatile reader joins a writer late).
    pub fn seen(&mut self, writer: GUID, seq: i64) -> u64 {
        if self.last.len() >= WRITERS_REMEMBERED && !self.last.contains_key(&writer) {
            self.last.clear();
        }
        let Some(last) = self.last.insert(writer, seq) else {
            return 0;
        };
        if seq <= last {
            self.last.insert(writer, last);
            return 0;
        }
        let skipped = (seq - last - 1) as u64;
        let explained = skipped.min(self.without_number);
        self.without_number -= explained;
        skipped - explained
    }

    /// A sample refused before its sequence number could be read (a read error).
    pub fn without_number(&mut self) {
        self.without_number += 1;
    }

    /// Adds what [`Self::seen`] found to the counts.
    pub fn count(counts: &InputCounts, skipped: u64) {
        if skipped == 0 {
            return;
        }
        let before = counts.unread.fetch_add(skipped, Ordering::Relaxed);
        // Logged when the total passes a power of two, so that a flood cannot flood the log.
        if before == 0 || (before + skipped).ilog2() > before.ilog2() {
            log::warn!(
                "~/command: {skipped} sample(s) sent but never read ({} so far): the sender's or this \
                 reader's history (keep last) overflowed",
                before + skipped
            );
        }
    }
}

/// The kind of a read error of `~/command` that refused a sample (None: not a sample's
/// fault). With [`CommandDecoder`], which never fails, a deserialization error is RustDDS
/// refusing a representation identifier it does not know.
pub(super) fn read_error_kind(e: &ros2_client::ReadError) -> Option<RefusalKind> {
    match e {
        ros2_client::ReadError::Deserialization { reason } => {
            Some(if reason.contains("representation id") {
                RefusalKind::Encapsulation
            } else {
                RefusalKind::Undecodable
            })
        }
        _ => None,
    }
}

/// Counts a refusal and logs it: the first of each kind and then at the 2nd, 4th, 8th...,
/// so that a flood of bad samples cannot flood the log.
pub(super) fn refuse(refusals: &InputCounts, kind: RefusalKind, why: &dyn std::fmt::Display) {
    refusals.count(kind);
    let n = refusals.get(kind);
    if n.is_power_of_two() {
        log::warn!(
            "~/command sample refused ({n} {} so far): {why}",
            kind.name()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn writer(n: u8) -> GUID {
        let mut bytes = [0u8; 16];
        bytes[0] = n;
        bytes[15] = 0x03;
        GUID::from_bytes(bytes)
    }

    #[test]
    fn a_writer_s_first_sample_sets_its_start_and_gaps_after_it_are_unread() {
        let mut u = Unread::default();
        assert_eq!(u.seen(writer(1), 500), 0, "a late reader's first sample");
        assert_eq!(u.seen(writer(1), 501), 0);
        assert_eq!(
            u.seen(writer(1), 1_502),
            1_000,
            "a keep-last-1000 history overwritten"
        );
        assert_eq!(u.seen(writer(2), 7), 0, "another writer starts apart");
        assert_eq!(u.seen(writer(2), 9), 1);
        assert_eq!(u.seen(writer(1), 1_503), 0);
    }

    #[test]
    fn repeated_or_older_numbers_are_not_gaps_and_do_not_move_the_last() {
        let mut u = Unread::default();
        u.seen(writer(1), 10);
        assert_eq!(u.seen(writer(1), 10), 0);
        assert_eq!(u.seen(writer(1), 4), 0);
        assert_eq!(u.seen(writer(1), 11), 0, "10 is still the last");
    }

    #[test]
    fn a_sample_refused_without_its_number_explains_one_skipped_number() {
        let mut u = Unread::default();
        u.seen(writer(1), 1);
        u.without_number();
        u.without_number();
        assert_eq!(u.seen(writer(1), 4), 0, "2 and 3 were the refused ones");
        u.without_number();
        assert_eq!(
            u.seen(writer(1), 8),
            2,
            "one of 5, 6, 7 was refused, two never read"
        );
        assert_eq!(u.seen(writer(1), 10), 1, "nothing left to explain 9");
    }

    #[test]
    fn counts_add_up_and_the_remembered_writers_stay_bounded() {
        let counts = InputCounts::default();
        let mut u = Unread::default();
        for w in 0..=u8::MAX {
            u.seen(writer(w), 1);
        }
        assert_eq!(u.last.len(), WRITERS_REMEMBERED);
        let mut bytes = writer(0).to_bytes();
        bytes[1] = 1;
        let other = GUID::from_bytes(bytes);
        assert_eq!(u.seen(other, 1), 0);
        assert_eq!(u.last.len(), 1, "cleared past the bound");
        Unread::count(&counts, u.seen(other, 5));
        Unread::count(&counts, u.seen(other, 7));
        assert_eq!(counts.unread(), 4);
        assert_eq!(counts.total(), 0, "unread samples are not refusals");
    }
}
