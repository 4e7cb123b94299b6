//! What `replay` sends, read from the file: the wanted channels and their messages in log-time
//! order, cut to the window. Over Foxglove each message goes out as recorded, under its
//! channel's own schema; over DDS ([`Playlist::ros_channels`]: topic, `pkg/msg/Type`, offered
//! QoS) as little-endian CDR decoded and re-encoded through its channel's schema
//! ([`super::dynamic`]), so any ROS 2 recording replays. The sending (DDS, WebSocket, timing) is
//! elsewhere.
//!
//! A first read checks every CRC (nothing is replayed from a damaged recording unless asked)
//! and finds the channels and the first log time in the window; [`Playlist::read`] then reads
//! the file again, a chunk at a time, each time it is played: a recording of hours is never
//! held in memory. Messages outside chunks (rare) come in file order.

use super::BagError;
use super::dynamic::Decoder;
use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::ReadOptions;
use super::parts::{Parts, Recording};
use super::reader::{BagMessage, ChannelInfo};
use super::schedule;
use crate::config::parameters::ParameterError;
use crate::msgs::run_info::RUN_METADATA;
use crate::msgs::streams::OfferedQos;
use std::collections::BTreeMap;
use std::time::Instant;

/// Which messages to replay.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Only these topics (None: every topic the node published, not what it received).
    pub topics: Option<Vec<String>>,
    /// Seconds from the recording's first message.
    pub start: f64,
    pub duration: Option<f64>,
    /// Stop at a damaged chunk (before anything is replayed) or skip it.
    pub read: ReadOptions,
}

/// One recorded channel, ready to replay over DDS.
pub struct PlayChannel {
    pub topic: String,
    /// As recorded: `pkg/msg/Type`.
    pub schema: String,
    pub package: String,
    pub type_name: String,
    /// The recorded QoS (reliable, keep last 10, volatile if the file does not say).
    pub qos: OfferedQos,
    decoder: Decoder,
}

impl PlayChannel {
    /// A recorded payload as little-endian CDR with its header, re-encoded from its values.
    pub fn cdr(&self, data: &[u8]) -> Result<Vec<u8>, BagError> {
        let value = self.decoder.decode(data)?;
        Ok(crate::msgs::cdr::encode(&value)?)
    }
}

/// The messages to replay and their channels.
pub struct Playlist<'a> {
    bag: Parts<'a>,
    selection: Selection,
    span: schedule::Span,
    /// Log time of the first message to replay (None: there is none).
    pub first: Option<u64>,
    /// Messages to replay.
    pub count: u64,
    /// By channel id, as recorded: every channel a message to replay is on.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// The node that made the recording (`flapwing` metadata), if it says.
    pub recorded_node: Option<String>,
    /// Set if the file ended early (a crashed recording): what stopped the read.
    pub truncated: Option<String>,
    /// Damaged chunks left out (only when asked to skip them).
    pub skipped: Vec<DamagedChunk>,
    pub data_section: CrcCheck,
}

/// Which recorded channels to replay.
fn wanted(topic: &str, only: &Option<Vec<String>>) -> bool {
    match only {
        Some(list) => list.iter().any(|t| t == topic),
        // What the node received (commands, parameter changes, a board's drive frames).
        None => {
            topic != "/parameter_events"
                && !topic.ends_with("/command")
                && !topic.ends_with("/drive")
        }
    }
}

/// Every asked-for topic is in the recording.
fn check_topics(bag: &Parts, only: &Option<Vec<String>>) -> Result<(), ParameterError> {
    let Some(list) = only else { return Ok(()) };
    let missing: Vec<&str> = list
        .iter()
        .filter(|t| bag.channels_on(t).next().is_none())
        .map(|s| s.as_str())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let have: Vec<&str> = bag.channels().map(|c| c.topic.as_str()).collect();
    Err(ParameterError {
        name: "topics".into(),
        reason: format!(
            "not in the recording: {}; it has {}",
            missing.join(", "),
            have.join(", ")
        ),
    })
}

/// A channel's `pkg/msg/Type` (or `pkg/Type`) as (package, type).
fn split_type(schema: &str, topic: &str) -> Result<(String, String), BagError> {
    let parts: Vec<&str> = schema.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", t] | [pkg, t] => Ok(((*pkg).to_owned(), (*t).to_owned())),
        _ => Err(BagError::Schema {
            type_name: schema.to_owned(),
            reason: format!("the schema of {topic} is not pkg/msg/Type"),
        }),
    }
}

impl<'a> Playlist<'a> {
    /// The messages of `bag` that `selection` asks for. The window is measured from the
    /// recording's first message, whatever topics are replayed (as `ros2 bag play
    /// --start-offset`). The parts of a bag folder play one after the other, on one timeline.
    pub fn new(
        recording: &'a impl Recording,
        selection: &Selection,
    ) -> Result<Self, PlaylistError> {
        let bag = recording.parts();
        check_topics(&bag, &selection.topics)?;
        let origin = bag.time_span().map(|(a, _)| a).unwrap_or(0);
        let span = schedule::Span::new(origin, selection.start, selection.duration);
        let mut channels = BTreeMap::new();
        let (mut first, mut count) = (None::<u64>, 0u64);
        let mut read = bag.read(selection.read);
        for m in &mut read {
            let m = m?;
            if !(wanted(m.topic(), &selection.topics) && span.contains(m.log_time)) {
                continue;
            }
            count += 1;
            first = Some(first.map_or(m.log_time, |f| f.min(m.log_time)));
            channels
                .entry(m.channel.id)
                .or_insert_with(|| m.channel.clone());
        }
        let data_section = read.data_section()?;
        let skipped = read.skipped();
        let truncated = bag
            .damage()
            .map(|d| bag.damage_reason(d))
            .or(read.lost().map(|d| d.reason.clone()));
        drop(read);
        let recorded_node = bag
            .metadata_record(RUN_METADATA)
            .and_then(|m| m.get("node").cloned());
        Ok(Self {
            bag,
            selection: selection.clone(),
            span,
            first,
            count,
            channels,
            recorded_node,
            truncated,
            skipped,
            data_section,
        })
    }
}

impl<'a> Playlist<'a> {
    /// The channels as DDS topics: each one's `pkg/msg/Type`, offered QoS and the decoder that
    /// re-encodes its messages; an error names the first channel that cannot be replayed so.
    pub fn ros_channels(&self) -> Result<BTreeMap<u16, PlayChannel>, BagError> {
        let mut out = BTreeMap::new();
        for (id, ch) in &self.channels {
            let schema = ch.schema_name().to_owned();
            let (package, type_name) = split_type(&schema, &ch.topic)?;
            let channel = PlayChannel {
                topic: ch.topic.clone(),
                decoder: ch.decoder()?,
                schema,
                package,
                type_name,
                qos: ch.qos().unwrap_or(crate::msgs::streams::DIAGNOSTICS),
            };
            out.insert(*id, channel);
        }
        Ok(out)
    }

    /// Plays the messages at their due times, at `rate` times the recorded speed, pass after
    /// pass with `repeat`: `wait` sleeps to a due time (false: stop now), `send` takes each
    /// message with its due time. The passes completed, or the read error that ended one (the
    /// file changed under the replay).
    pub fn play(
        &self,
        rate: f64,
        repeat: bool,
        mut wait: impl FnMut(Instant) -> bool,
        mut send: impl FnMut(&BagMessage<'_>, Instant),
    ) -> Result<u64, BagError> {
        let first = self.first.unwrap_or(0);
        let mut passes = 0;
        loop {
            let t0 = Instant::now();
            for m in self.read() {
                let m = m?;
                let due = t0 + schedule::due(m.log_time, first, rate);
                if !wait(due) {
                    return Ok(passes);
                }
                send(&m, due);
            }
            passes += 1;
            if !repeat || self.count == 0 {
                return Ok(passes);
            }
        }
    }

    /// The messages to replay, read again from the file, in log-time order.
    pub fn read(&self) -> impl Iterator<Item = Result<BagMessage<'_>, BagError>> + '_ {
        self.bag.read(self.selection.read).filter(move |m| match m {
            Ok(m) => wanted(m.topic(), &self.selection.topics) && self.span.contains(m.log_time),
            Err(_) => true,
        })
    }
}

/// Why a playlist could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlaylistError {
    #[error(transparent)]
    Selection(#[from] ParameterError),
    #[error(transparent)]
    File(#[from] BagError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_split_and_received_topics_left_out() {
        assert_eq!(
            split_type("flapwing_msgs/msg/WingState", "/s").expect("ok"),
            ("flapwing_msgs".into(), "WingState".into())
        );
        assert_eq!(
            split_type("std_msgs/Header", "/h").expect("ok"),
            ("std_msgs".into(), "Header".into())
        );
        assert!(split_type("a/b/c/d", "/x").is_err());
        assert!(split_type("", "/x").is_err());
        assert!(!wanted("/flapwing/command", &None));
        assert!(!wanted("/parameter_events", &None));
        assert!(wanted("/flapwing/state", &None));
        let only = Some(vec!["/flapwing/command".to_string()]);
        assert!(wanted("/flapwing/command", &only) && !wanted("/flapwing/state", &only));
    }
}
