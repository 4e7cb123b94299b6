//! The server's channels: one per published stream, under its ROS topic name, with the
//! `ros2msg` schema text the recordings embed and `cdr` messages (the bytes a recording holds),
//! so that Foxglove decodes the live data exactly as it decodes a bag. A channel that no client
//! subscribes to costs nothing: [`Channel::publish_with`] does not even encode.

use super::FoxgloveError;
use crate::bag::msgdef;
use crate::bag::writer::cdr_bytes;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// What a channel carries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// ROS topic name (`/flapwing/state`).
    pub topic: String,
    /// Schema name as the recordings write it (`flapwing_msgs/msg/WingState`).
    pub schema_name: String,
    /// `ros2msg` definition text (root type and every dependency).
    pub schema_text: Vec<u8>,
    /// `ros2msg` for every project type; a recording's own for a replayed channel.
    pub schema_encoding: String,
    /// `cdr` for every project type.
    pub message_encoding: String,
    /// Keep the last message and send it to each new subscriber (what a transient-local ROS
    /// topic gives a late subscriber: the planform marker, the last command status).
    pub latched: bool,
}

impl ChannelSpec {
    /// The channel of a project type (`pkg/Type`), with its embedded definition
    /// ([`crate::bag::schema`]).
    pub fn of_type(topic: &str, type_name: &str) -> Result<Self, FoxgloveError> {
        let text =
            crate::bag::schema::schema(type_name).map_err(|source| FoxgloveError::Schema {
                topic: topic.to_owned(),
                source,
            })?;
        Ok(Self {
            topic: topic.to_owned(),
            schema_name: msgdef::schema_name(type_name),
            schema_text: text.into_bytes(),
            schema_encoding: "ros2msg".into(),
            message_encoding: "cdr".into(),
            latched: false,
        })
    }

    /// The same, latched.
    pub fn latched(mut self, latched: bool) -> Self {
        self.latched = latched;
        self
    }
}

/// A latched channel's last message and its log time.
type Kept = (Vec<u8>, u64);

/// A live channel: publish CDR on it; see whether anyone listens.
#[derive(Debug)]
pub struct Channel {
    raw: Arc<RawChannel>,
    /// Messages handed to at least one subscriber.
    sent: AtomicU64,
    /// Messages not encoded because nobody subscribed.
    skipped: AtomicU64,
    /// For a latched channel: the last message and its log time. Held while it is sent, so a
    /// new subscriber never gets an older message after a newer one.
    last: Option<Mutex<Option<Kept>>>,
}

impl Channel {
    pub(super) fn open(ctx: &Arc<Context>, spec: &ChannelSpec) -> Result<Self, FoxgloveError> {
        let raw = ChannelBuilder::new(&spec.topic)
            .message_encoding(spec.message_encoding.clone())
            .schema(Schema::new(
                spec.schema_name.clone(),
                spec.schema_encoding.clone(),
                spec.schema_text.clone(),
            ))
            .context(ctx)
            .build_raw()
            .map_err(|e| FoxgloveError::Channel {
                topic: spec.topic.clone(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            raw,
            sent: AtomicU64::new(0),
            skipped: AtomicU64::new(0),
            last: spec.latched.then(|| Mutex::new(None)),
        })
    }

    pub fn id(&self) -> u64 {
        u64::from(self.raw.id())
    }

    pub fn latched(&self) -> bool {
        self.last.is_some()
    }

    /// True if a message given now would be used: someone subscribes, or it is latched.
    pub fn wanted(&self) -> bool {
        self.latched() || self.subscribed()
    }

    /// Sends the last message of a latched channel to one new subscriber.
    pub(super) fn send_last(&self, sink: Option<foxglove::SinkId>) {
        let Some(last) = &self.last else { return };
        let guard = last.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((data, log_time)) = guard.as_ref() {
            self.raw.log_with_meta_to_sink(
                data,
                PartialMetadata {
                    log_time: Some(*log_time),
                },
                sink,
            );
        }
    }

    pub fn topic(&self) -> &str {
        self.raw.topic()
    }

    /// True while at least one client subscribes.
    pub fn subscribed(&self) -> bool {
        self.raw.has_sinks()
    }

    /// Sends CDR bytes (with their encapsulation header) logged at `log_time_ns` (and keeps
    /// them, if latched).
    pub fn publish_cdr(&self, data: &[u8], log_time_ns: u64) {
        let _held = self.last.as_ref().map(|last| {
            let mut g = last.lock().unwrap_or_else(|p| p.into_inner());
            *g = Some((data.to_vec(), log_time_ns));
            g
        });
        if self.subscribed() {
            self.raw.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(log_time_ns),
                },
            );
            self.sent.fetch_add(1, Ordering::Relaxed);
        } else {
            self.skipped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Encodes `msg` and sends it, only if someone subscribes; true if it was sent.
    pub fn publish<M: serde::Serialize>(&self, msg: &M, log_time_ns: u64) -> bool {
        self.publish_with(log_time_ns, || cdr_bytes(msg).ok())
    }

    /// Calls `encode` and sends its bytes only if someone subscribes or the channel is latched
    /// (nothing is built otherwise); true if it was used.
    pub fn publish_with(&self, log_time_ns: u64, encode: impl FnOnce() -> Option<Vec<u8>>) -> bool {
        if !self.wanted() {
            self.skipped.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        match encode() {
            Some(data) => {
                self.publish_cdr(&data, log_time_ns);
                true
            }
            None => false,
        }
    }

    /// (messages sent to subscribers, messages skipped for want of one).
    pub fn counts(&self) -> (u64, u64) {
        (
            self.sent.load(Ordering::Relaxed),
            self.skipped.load(Ordering::Relaxed),
        )
    }
}
