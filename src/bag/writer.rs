//! A rosbag2-compatible MCAP writer (ROS 2 MCAP profile, mcap-conventions.md): profile `ros2`,
//! `ros2msg` schemas with the full definition text, `cdr` messages, `offered_qos_profiles` and
//! `topic_type_hash` per channel, compressed chunks, and a metadata record of our own.
//!
//! Topics are declared up front ([`BagWriter::add_topic`]) but their schema and channel records
//! are written just before the topic's first message, so the first chunk always holds messages
//! (rosbag2's C++ reader refuses time-ordered reading when chunk 0 has no message index).
//! Generic over `Write + Seek`: tests write into memory.

use super::BagError;
use super::qos::OfferedQos;
use super::schema;
use mcap::records::{MessageHeader, Metadata};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// CDR with its encapsulation header ([`crate::msgs::cdr::encode`], as a bag error).
pub fn cdr_bytes<M: serde::Serialize>(msg: &M) -> Result<Vec<u8>, BagError> {
    Ok(crate::msgs::cdr::encode(msg)?)
}

/// The inverse of [`cdr_bytes`] for a known type.
pub fn from_cdr<M: serde::de::DeserializeOwned>(data: &[u8]) -> Result<M, BagError> {
    Ok(crate::msgs::cdr::decode(data)?)
}

/// Chunking and compression of a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BagOptions {
    pub compression: Compression,
    /// A chunk is closed when its uncompressed size reaches this (bytes); the recorder also
    /// closes it on its flush timer.
    pub chunk_size: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    None,
    Zstd,
    Lz4,
}

impl Default for BagOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            chunk_size: 4 << 20,
        }
    }
}

/// A declared topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TopicId(pub usize);

struct Topic {
    name: String,
    type_name: String,
    qos: OfferedQos,
    /// Set when the channel record has been written.
    channel: Option<u16>,
    sequence: u32,
    count: u64,
}

/// What a topic holds so far.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    pub topic: String,
    pub type_name: String,
    pub messages: u64,
}

pub struct BagWriter<W: Write + Seek> {
    inner: mcap::Writer<W>,
    topics: Vec<Topic>,
    /// Messages written since the last flush.
    unflushed: u64,
}

impl<W: Write + Seek> BagWriter<W> {
    pub fn new(w: W, options: BagOptions) -> Result<Self, BagError> {
        let compression = match options.compression {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let inner = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!(
                "flapwing ",
                env!("CARGO_PKG_VERSION"),
                " (mcap crate)"
            ))
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            .create(w)?;
        Ok(Self {
            inner,
            topics: Vec::new(),
            unflushed: 0,
        })
    }

    /// Declares a topic of type `pkg/Type`; its records are written with its first message.
    pub fn add_topic(
        &mut self,
        name: &str,
        type_name: &str,
        qos: OfferedQos,
    ) -> Result<TopicId, BagError> {
        if schema::definition(type_name).is_none() {
            return Err(BagError::UnknownType(type_name.to_owned()));
        }
        if let Some(i) = self.topics.iter().position(|t| t.name == name) {
            if self.topics[i].type_name != type_name {
                return Err(BagError::TopicType {
                    topic: name.to_owned(),
                    declared: self.topics[i].type_name.clone(),
                    requested: type_name.to_owned(),
                });
            }
            return Ok(TopicId(i));
        }
        self.topics.push(Topic {
            name: name.to_owned(),
            type_name: type_name.to_owned(),
            qos,
            channel: None,
            sequence: 0,
            count: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// A metadata record (written outside chunks; write it before the first message or at
    /// the end, since it closes the open chunk).
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), BagError> {
        self.inner.write_metadata(&Metadata {
            name: name.to_owned(),
            metadata: entries,
        })?;
        Ok(())
    }

    fn channel(&mut self, topic: TopicId) -> Result<u16, BagError> {
        let t = self
            .topics
            .get(topic.0)
            .ok_or(BagError::UnknownTopic(topic.0))?;
        if let Some(c) = t.channel {
            return Ok(c);
        }
        let text = schema::schema(&t.type_name)?;
        let schema_id = self.inner.add_schema(
            &super::msgdef::schema_name(&t.type_name),
            "ros2msg",
            text.as_bytes(),
        )?;
        let mut metadata = BTreeMap::new();
        metadata.insert("offered_qos_profiles".to_owned(), t.qos.to_yaml());
        metadata.insert("topic_type_hash".to_owned(), String::new());
        let id = self
            .inner
            .add_channel(schema_id, &t.name, "cdr", &metadata)?;
        self.topics[topic.0].channel = Some(id);
        Ok(id)
    }

    /// Writes one message (`data` = CDR with its encapsulation header). Times in ns since the
    /// Unix epoch: `log_ns` = when it was received/recorded, `publish_ns` = when it was sent.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_ns: u64,
        publish_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let channel_id = self.channel(topic)?;
        let t = &mut self.topics[topic.0];
        let header = MessageHeader {
            channel_id,
            sequence: t.sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.inner.write_to_known_channel(&header, data)?;
        t.sequence = t.sequence.wrapping_add(1);
        t.count += 1;
        self.unflushed += 1;
        Ok(())
    }

    /// Closes the open chunk and flushes it to the file, if anything was written since the last
    /// flush (no empty chunks). After it returns, a crash loses nothing written before.
    pub fn flush(&mut self) -> Result<(), BagError> {
        if self.unflushed > 0 {
            self.inner.flush()?;
            self.unflushed = 0;
        }
        Ok(())
    }

    /// Numbers each topic's messages on from where `previous` left off (a split recording's
    /// next part: a topic's sequence numbers run through the parts as through one file).
    pub fn continue_sequences<V: Write + Seek>(&mut self, previous: &BagWriter<V>) {
        for t in &mut self.topics {
            if let Some(p) = previous.topics.iter().find(|p| p.name == t.name) {
                t.sequence = p.sequence;
            }
        }
    }

    /// Messages per declared topic so far.
    pub fn counts(&self) -> Vec<TopicCount> {
        self.topics
            .iter()
            .map(|t| TopicCount {
                topic: t.name.clone(),
                type_name: t.type_name.clone(),
                messages: t.count,
            })
            .collect()
    }

    /// Writes the summary section and the footer; returns the counts and the inner writer.
    pub fn finish(mut self) -> Result<(Vec<TopicCount>, W), BagError> {
        self.inner.finish()?;
        let counts = self.counts();
        Ok((counts, self.inner.into_inner()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs as m;
    use std::io::Cursor;

    fn qos() -> OfferedQos {
        OfferedQos {
            reliable: true,
            depth: 10,
            transient_local: false,
        }
    }

    #[test]
    fn writes_a_ros2_profile_file_with_lazy_channels() {
        let mut w = BagWriter::new(Cursor::new(Vec::new()), BagOptions::default()).expect("new");
        let a = w
            .add_topic("/a", "flapwing_msgs/WingCommand", qos())
            .expect("topic");
        let _unused = w.add_topic("/b", "std_msgs/Header", qos()).expect("topic");
        assert_eq!(
            w.add_topic("/a", "flapwing_msgs/WingCommand", qos())
                .expect("same"),
            a
        );
        assert!(matches!(
            w.add_topic("/a", "std_msgs/Header", qos()),
            Err(BagError::TopicType { .. })
        ));
        assert!(matches!(
            w.add_topic("/c", "nope/Nope", qos()),
            Err(BagError::UnknownType(_))
        ));
        w.write_metadata("flapwing", BTreeMap::from([("k".into(), "v".into())]))
            .expect("metadata");
        let cmd = m::WingCommand::default();
        let bytes = cdr_bytes(&cmd).expect("cdr");
        w.write(a, 20, 10, &bytes).expect("write");
        w.flush().expect("flush");
        w.write(a, 30, 25, &bytes).expect("write");
        let (counts, cursor) = w.finish().expect("finish");
        assert_eq!(counts[0].messages, 2);
        assert_eq!(counts[1].messages, 0);
        let file = cursor.into_inner();

        let summary = mcap::Summary::read(&file).expect("read").expect("summary");
        // Only the topic that has messages gets a channel.
        assert_eq!(summary.channels.len(), 1);
        let ch = summary.channels.values().next().expect("channel");
        assert_eq!(ch.topic, "/a");
        assert_eq!(ch.message_encoding, "cdr");
        assert_eq!(ch.metadata["offered_qos_profiles"], qos().to_yaml());
        let schema = ch.schema.as_ref().expect("schema");
        assert_eq!(schema.name, "flapwing_msgs/msg/WingCommand");
        assert_eq!(schema.encoding, "ros2msg");
        assert!(
            std::str::from_utf8(&schema.data)
                .expect("utf8")
                .contains("MSG: std_msgs/Header")
        );
        let msgs: Vec<_> = mcap::MessageStream::new(&file)
            .expect("stream")
            .collect::<Result<_, _>>()
            .expect("messages");
        assert_eq!(msgs.len(), 2);
        assert_eq!(
            (msgs[0].log_time, msgs[0].publish_time, msgs[0].sequence),
            (20, 10, 0)
        );
        assert_eq!(msgs[1].sequence, 1);
        let back: m::WingCommand = from_cdr(&msgs[0].data).expect("decode");
        assert_eq!(back, cmd);
        assert!(from_cdr::<m::WingCommand>(&[1, 0, 0, 0]).is_err());
        assert!(from_cdr::<m::WingCommand>(&[0]).is_err());
    }
}
