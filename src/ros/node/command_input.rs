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

/// Samples refused, by [`RefusalKind`].
#[derive(Debug, Default)]
pub struct Refusals {
    counts: [AtomicU64; RefusalKind::ALL.len()],
}

impl Refusals {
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
pub(super) fn refuse(refusals: &Refusals, kind: RefusalKind, why: &dyn std::fmt::Display) {
    refusals.count(kind);
    let n = refusals.get(kind);
    if n.is_power_of_two() {
        log::warn!(
            "~/command sample refused ({n} {} so far): {why}",
            kind.name()
        );
    }
}
