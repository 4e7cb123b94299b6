//! What `flapwing inspect` reports about a recording (the content of `ros2 bag info`, plus the
//! state of the file and its metadata records), as data: the CLI prints it, `--json` serializes
//! it. Built from [`Bag`]'s summary-level figures only, so it is fast on large finished files;
//! [`verify`] reads every chunk and checks every CRC (`inspect --verify`, like `mcap doctor`).

use super::BagError;
use super::folder::{BagSet, LeftOut};
use super::integrity::{CrcCheck, DamagedChunk};
use super::messages::ReadOptions;
use super::parts::Recording;
use super::qos::QosInfo;
use super::reader::{Bag, ChannelInfo, Damage, FileHeader, MetadataRecord};
use serde::Serialize;
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BagInfo {
    pub file: String,
    pub size_bytes: u64,
    #[serde(flatten)]
    pub header: FileHeader,
    /// The writer finished the file (footer and summary present).
    pub finished: bool,
    /// Messages that can be read (all of them for an undamaged file).
    pub readable_messages: u64,
    /// Where reading stopped, for a crashed or damaged file.
    pub damage: Option<Damage>,
    /// Why a footer's summary could not be read, if so.
    pub summary_error: Option<String>,
    /// The footer's CRC of the summary.
    pub summary_crc: CrcCheck,
    /// Chunks found damaged while opening (a file read record by record; a finished file's
    /// chunks are read only by [`verify`]).
    pub damaged_chunks: Vec<DamagedChunk>,
    /// Chunk compressions ("none" for uncompressed chunks).
    pub compression: Vec<String>,
    pub chunks: u64,
    pub messages: u64,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub start_utc: Option<String>,
    pub end_utc: Option<String>,
    pub duration_ns: u64,
    pub topics: Vec<TopicInfo>,
    pub metadata: Vec<MetadataRecord>,
    pub attachments: usize,
    /// Every chunk read and every CRC checked (`inspect --verify`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verification: Option<Verification>,
}

/// What reading the whole file found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Verification {
    /// Chunks read whole, CRC checked.
    pub chunks_whole: u64,
    /// Of those, chunks whose writer recorded no CRC (readable, but not checkable).
    pub chunks_without_crc: u64,
    /// Messages in the whole chunks (and outside chunks).
    pub messages: u64,
    pub damaged_chunks: Vec<DamagedChunk>,
    pub damaged_attachments: Vec<String>,
    /// Where reading had to stop before the end of the data section (a crash, or damage).
    pub unreadable: Option<Damage>,
    /// An error that ended the read of messages outside chunks, if one did.
    pub read_error: Option<String>,
    pub summary_crc: CrcCheck,
    pub data_section_crc: CrcCheck,
    /// Why the summary could not be used, if it could not.
    pub summary_error: Option<String>,
}

impl Verification {
    /// True if every byte of the file was read and every CRC it records holds.
    pub fn whole(&self) -> bool {
        self.damaged_chunks.is_empty()
            && self.damaged_attachments.is_empty()
            && self.unreadable.is_none()
            && self.read_error.is_none()
            && self.summary_error.is_none()
            && !self.summary_crc.is_invalid()
            && !self.data_section_crc.is_invalid()
    }
}

/// Reads every chunk of `bag`, checking its CRC, and the data section's and summary's CRCs.
pub fn verify(bag: &Bag) -> Verification {
    let mut read = bag.read(ReadOptions::skipping(true));
    let mut messages = 0u64;
    let mut read_error = None;
    for m in &mut read {
        match m {
            Ok(_) => messages += 1,
            Err(e) => {
                read_error = Some(e.to_string());
                break;
            }
        }
    }
    Verification {
        chunks_whole: read.chunks_read(),
        chunks_without_crc: read.chunks_without_crc(),
        messages,
        damaged_chunks: read.skipped().to_vec(),
        damaged_attachments: bag.damaged_attachments().to_vec(),
        unreadable: read.lost().or(bag.damage()).cloned(),
        read_error,
        summary_crc: bag.summary_crc(),
        data_section_crc: bag.data_section_crc(),
        summary_error: bag.summary_error().map(str::to_owned),
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicInfo {
    pub name: String,
    /// The schema name as written (`pkg/msg/Type`).
    #[serde(rename = "type")]
    pub type_name: String,
    pub messages: u64,
    /// Mean rate: (messages - 1) over the topic's own span, or messages over the recording's
    /// duration when the topic's span is unknown. None below two messages.
    pub rate_hz: Option<f64>,
    pub serialization_format: String,
    pub qos: Option<QosInfo>,
}

impl TopicInfo {
    /// The QoS summary, or `-` when the channel records none.
    pub fn qos_summary(&self) -> String {
        self.qos
            .as_ref()
            .map_or_else(|| "-".to_owned(), QosInfo::summary)
    }
}

/// UTC ISO 8601 with nanoseconds: `2024-05-01T12:00:00.000000001Z`.
pub fn utc_iso8601(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let frac = ns % 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{frac:09}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

fn rate(messages: u64, span: Option<(u64, u64)>, bag_span: Option<(u64, u64)>) -> Option<f64> {
    if messages < 2 {
        return None;
    }
    if let Some((a, b)) = span
        && b > a
    {
        return Some((messages - 1) as f64 / ((b - a) as f64 * 1e-9));
    }
    match bag_span {
        Some((a, b)) if b > a => Some(messages as f64 / ((b - a) as f64 * 1e-9)),
        _ => None,
    }
}

/// The topics of `channels`, sorted by name, their rates over their own spans (or `span`).
fn topics<'a>(
    channels: impl Iterator<Item = &'a ChannelInfo>,
    span: Option<(u64, u64)>,
) -> Vec<TopicInfo> {
    let mut topics: Vec<TopicInfo> = channels
        .map(|c| TopicInfo {
            name: c.topic.clone(),
            type_name: c.schema_name().to_owned(),
            messages: c.message_count,
            rate_hz: rate(c.message_count, c.first_log_time.zip(c.last_log_time), span),
            serialization_format: c.message_encoding.clone(),
            qos: c
                .metadata
                .get("offered_qos_profiles")
                .and_then(|y| QosInfo::from_yaml(y)),
        })
        .collect();
    topics.sort_by(|a, b| a.name.cmp(&b.name).then(a.type_name.cmp(&b.type_name)));
    topics
}

/// The report of an opened recording.
pub fn info(bag: &Bag) -> BagInfo {
    let span = bag.time_span();
    let topics = topics(bag.channels(), span);
    BagInfo {
        file: bag.path().display().to_string(),
        size_bytes: bag.size(),
        header: bag.header().clone(),
        finished: bag.is_finished(),
        readable_messages: bag.message_count(),
        damage: bag.damage().cloned(),
        summary_error: bag.summary_error().map(str::to_owned),
        summary_crc: bag.summary_crc(),
        damaged_chunks: bag.damaged_chunks().to_vec(),
        compression: bag
            .compressions()
            .iter()
            .map(|c| {
                if c.is_empty() {
                    "none".into()
                } else {
                    c.clone()
                }
            })
            .collect(),
        chunks: bag.chunk_count(),
        messages: bag.message_count(),
        start_ns: span.map(|s| s.0),
        end_ns: span.map(|s| s.1),
        start_utc: span.map(|s| utc_iso8601(s.0)),
        end_utc: span.map(|s| utc_iso8601(s.1)),
        duration_ns: span.map_or(0, |(a, b)| b.saturating_sub(a)),
        topics,
        metadata: bag.metadata().to_vec(),
        attachments: bag.attachments().len(),
        verification: None,
    }
}

/// Opens `path` and reports on it; `verify`: reading every chunk too.
pub fn inspect(path: &Path, verify: bool) -> Result<BagInfo, BagError> {
    let bag = Bag::open(path)?;
    let mut report = info(&bag);
    if verify {
        report.verification = Some(self::verify(&bag));
    }
    Ok(report)
}

/// What `inspect` reports about a bag folder: its files as one recording (topics summed over
/// them), and each file as `inspect` reports one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FolderInfo {
    pub folder: String,
    /// How the files were found: `metadata.yaml` or `file names`.
    pub order: &'static str,
    /// Files beside the listed ones, a crashed recording's open part.
    pub notes: Vec<String>,
    /// Files that would not open (only when asked to skip damage).
    pub left_out: Vec<LeftOut>,
    pub size_bytes: u64,
    pub messages: u64,
    /// The message count `metadata.yaml` gives, if it gives one.
    pub metadata_yaml_messages: Option<u64>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub start_utc: Option<String>,
    pub end_utc: Option<String>,
    pub duration_ns: u64,
    pub topics: Vec<TopicInfo>,
    pub files: Vec<BagInfo>,
}

impl FolderInfo {
    /// With `--verify`: every file whole and none left out (None without `--verify`).
    pub fn whole(&self) -> Option<bool> {
        let checks: Vec<bool> = self
            .files
            .iter()
            .filter_map(|f| f.verification.as_ref().map(Verification::whole))
            .collect();
        (!checks.is_empty()).then(|| checks.iter().all(|&w| w) && self.left_out.is_empty())
    }
}

/// The report of a bag folder; `verify`: every chunk of every file read too.
pub fn folder_info(set: &BagSet, verify: bool) -> FolderInfo {
    let parts = set.parts();
    let span = parts.time_span();
    let listing = set.listing();
    let metadata_yaml_messages = listing
        .filter(|l| l.from_metadata_yaml)
        .and_then(|_| std::fs::read_to_string(set.path().join("metadata.yaml")).ok())
        .and_then(|y| super::rosbag2::message_count(&y));
    FolderInfo {
        folder: set.path().display().to_string(),
        order: match listing {
            Some(l) if l.from_metadata_yaml => "metadata.yaml",
            _ => "file names",
        },
        notes: listing.map(|l| l.notes.clone()).unwrap_or_default(),
        left_out: set.left_out().to_vec(),
        size_bytes: set.bags().iter().map(Bag::size).sum(),
        messages: parts.message_count(),
        metadata_yaml_messages,
        start_ns: span.map(|s| s.0),
        end_ns: span.map(|s| s.1),
        start_utc: span.map(|s| utc_iso8601(s.0)),
        end_utc: span.map(|s| utc_iso8601(s.1)),
        duration_ns: span.map_or(0, |(a, b)| b.saturating_sub(a)),
        topics: topics(parts.channels(), span),
        files: set
            .bags()
            .iter()
            .map(|b| {
                let mut report = info(b);
                if verify {
                    report.verification = Some(self::verify(b));
                }
                report
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates_match_known_instants() {
        assert_eq!(utc_iso8601(0), "1970-01-01T00:00:00.000000000Z");
        assert_eq!(
            utc_iso8601(951_782_400_000_000_001),
            "2000-02-29T00:00:00.000000001Z"
        );
        assert_eq!(
            utc_iso8601(1_700_000_000_123_456_789),
            "2023-11-14T22:13:20.123456789Z"
        );
        assert_eq!(
            utc_iso8601(4_102_444_799_999_999_999),
            "2099-12-31T23:59:59.999999999Z"
        );
    }

    #[test]
    fn qos_words_from_integers_and_names() {
        let ours = crate::bag::qos::OfferedQos {
            reliable: false,
            depth: 10,
            transient_local: false,
        };
        let q = QosInfo::from_yaml(&ours.to_yaml()).expect("ours");
        assert_eq!(q.summary(), "best effort, keep last 10, volatile");
        let rosbag2 = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1";
        let q = QosInfo::from_yaml(rosbag2).expect("rosbag2");
        assert_eq!(
            q.summary(),
            "reliable, history unknown, transient local (2 publishers)"
        );
        let jazzy =
            "- history: keep_all\n  depth: 5\n  reliability: reliable\n  durability: volatile\n";
        assert_eq!(
            QosInfo::from_yaml(jazzy).expect("jazzy").summary(),
            "reliable, keep all, volatile"
        );
        assert_eq!(QosInfo::from_yaml(""), None);
    }

    #[test]
    fn rates_use_the_topic_span_then_the_bag_span() {
        assert_eq!(rate(11, Some((0, 1_000_000_000)), None), Some(10.0));
        assert_eq!(rate(10, None, Some((0, 2_000_000_000))), Some(5.0));
        assert_eq!(rate(1, Some((0, 5)), Some((0, 5))), None);
        assert_eq!(rate(3, Some((7, 7)), None), None);
    }
}
