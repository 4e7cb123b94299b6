//! The CRCs of an MCAP file and what a failing one means, without I/O: the section CRCs of the
//! data end and footer records, an attachment's CRC, and the description of a damaged chunk
//! that every read path reports ([`DamagedChunk`]). The chunks' own CRCs are checked where they
//! are unpacked ([`super::chunk`]).
//!
//! What each CRC covers (MCAP specification): a chunk's, its uncompressed records; the data
//! section's (in the data end record), every byte from the file's start to the data end record;
//! the summary's (in the footer), every byte from the summary's start to the footer's CRC field.
//! Message index records, chunk headers, metadata records and the file header are covered by the
//! data section's CRC only.

use super::inspect::utc_iso8601;
use serde::Serialize;

/// A section's or a record's CRC, compared with the bytes it covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(tag = "crc", rename_all = "snake_case")]
pub enum CrcCheck {
    /// The bytes give the recorded CRC.
    Valid,
    /// They do not: the bytes are damaged.
    Invalid { recorded: u32, computed: u32 },
    /// The writer recorded none (0), or the file has no such section (a crashed file has no data
    /// end record).
    #[default]
    NotRecorded,
    /// The record that holds it is damaged (a finished file's data end record).
    Unreadable,
    /// Not computed (a finished file's data section is read only when asked).
    Unchecked,
}

impl CrcCheck {
    /// `recorded` (0 = none) against the CRC-32 of `bytes`.
    pub fn of(recorded: u32, bytes: &[u8]) -> Self {
        Self::against(recorded, crc32fast::hash(bytes))
    }

    /// `recorded` (0 = none) against a CRC computed elsewhere.
    pub fn against(recorded: u32, computed: u32) -> Self {
        match recorded {
            0 => CrcCheck::NotRecorded,
            r if r == computed => CrcCheck::Valid,
            r => CrcCheck::Invalid {
                recorded: r,
                computed,
            },
        }
    }

    /// True if the CRC shows damage (or its record is damaged).
    pub fn is_invalid(&self) -> bool {
        matches!(self, CrcCheck::Invalid { .. } | CrcCheck::Unreadable)
    }
}

impl std::fmt::Display for CrcCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CrcCheck::Valid => write!(f, "valid"),
            CrcCheck::Invalid { recorded, computed } => {
                write!(
                    f,
                    "FAILS (recorded {recorded:08x}, computed {computed:08x})"
                )
            }
            CrcCheck::NotRecorded => write!(f, "none recorded"),
            CrcCheck::Unreadable => write!(f, "UNREADABLE (its record is damaged)"),
            CrcCheck::Unchecked => write!(f, "not checked"),
        }
    }
}

/// An attachment record's CRC: the CRC-32 of everything in its body before the CRC field.
pub fn attachment_crc(body: &[u8]) -> CrcCheck {
    match body.len().checked_sub(4) {
        Some(n) => {
            let mut saved = [0u8; 4];
            saved.copy_from_slice(&body[n..]);
            CrcCheck::of(u32::from_le_bytes(saved), &body[..n])
        }
        None => CrcCheck::NotRecorded,
    }
}

/// Bytes of a footer record: opcode, length, summary start, summary offset start, CRC.
pub const FOOTER_RECORD: u64 = 1 + 8 + 8 + 8 + 4;
/// Bytes of a data end record: opcode, length, CRC.
pub const DATA_END_RECORD: u64 = 1 + 8 + 4;

/// The byte range the footer's summary CRC covers, in a file of `file_len` bytes whose summary
/// starts at `summary_start` (0: no summary): up to the footer's CRC field.
pub fn summary_crc_range(file_len: u64, summary_start: u64) -> Option<std::ops::Range<u64>> {
    let footer = file_len.checked_sub(mcap::MAGIC.len() as u64 + FOOTER_RECORD)?;
    let start = if summary_start == 0 {
        footer
    } else {
        summary_start
    };
    (start <= footer).then_some(start..footer + FOOTER_RECORD - 4)
}

/// What is wrong with one chunk. A chunk with any of these is never decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChunkFault {
    #[error("its CRC fails (recorded {recorded:08x}, computed {computed:08x})")]
    Crc { recorded: u32, computed: u32 },
    #[error("its `{compression}` data do not decompress ({reason})")]
    Decompress { compression: String, reason: String },
    #[error("{0}")]
    Sizes(String),
    /// The chunk record's own header (not covered by its CRC) is unreadable or disagrees with
    /// the summary's chunk index.
    #[error("its header {0}")]
    Header(String),
    #[error("its records are malformed ({0})")]
    Records(String),
    /// A message on a channel no readable record defines (its definition was in a lost chunk).
    #[error("its messages name channel {0}, which no readable record defines")]
    UnknownChannel(u16),
    #[error("it lies past the end of the file ({0} bytes)")]
    OutOfFile(u64),
}

/// A chunk that could not be used, described from what survives around it: the summary's chunk
/// index (CRC-checked) and its message index records, or, in a file read record by record, its
/// header and the message indexes after it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct DamagedChunk {
    /// Byte offset of the chunk record.
    pub offset: u64,
    /// Bytes of the whole chunk record.
    pub length: u64,
    /// Log times of its first and last message (None if its header is unreadable too).
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    /// The topics it held, from its message indexes (empty if none is readable).
    pub topics: Vec<String>,
    /// How many messages it held, from its message indexes (None if unknown).
    pub messages: Option<u64>,
    #[serde(serialize_with = "as_text")]
    pub fault: ChunkFault,
    /// The file it is in, when several files are read as one recording.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

fn as_text<S: serde::Serializer>(f: &ChunkFault, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(f)
}

impl std::fmt::Display for DamagedChunk {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "damaged chunk at byte {}", self.offset)?;
        if let Some(file) = &self.file {
            write!(f, " of {file}")?;
        }
        write!(f, " ({} bytes", self.length)?;
        match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) => write!(
                f,
                ", log time {} .. {} ({a} .. {b} ns)",
                utc_iso8601(a),
                utc_iso8601(b)
            )?,
            _ => write!(f, ", log times unknown")?,
        }
        let topics = if self.topics.is_empty() {
            "topics unknown".to_owned()
        } else {
            self.topics.join(", ")
        };
        match self.messages {
            Some(n) => write!(f, ", {n} messages on {topics}")?,
            None => write!(f, ", message count unknown, {topics}")?,
        }
        write!(f, "): {}", self.fault)
    }
}

/// One line on what a read left out: the damaged chunks skipped, and what they held.
pub fn skipped_summary(chunks: &[DamagedChunk]) -> String {
    let known: u64 = chunks.iter().filter_map(|c| c.messages).sum();
    let unknown = chunks.iter().filter(|c| c.messages.is_none()).count();
    format!(
        "{} damaged chunk(s) skipped, {known} messages{}",
        chunks.len(),
        if unknown > 0 {
            format!(" and those of {unknown} chunk(s) whose count is unknown")
        } else {
            String::new()
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_checks_tell_valid_invalid_and_absent() {
        let bytes = b"123456789";
        // The CRC-32 (IEEE) check value.
        assert_eq!(crc32fast::hash(bytes), 0xcbf4_3926);
        assert_eq!(CrcCheck::of(0xcbf4_3926, bytes), CrcCheck::Valid);
        assert_eq!(CrcCheck::of(0, bytes), CrcCheck::NotRecorded);
        assert_eq!(
            CrcCheck::of(1, bytes),
            CrcCheck::Invalid {
                recorded: 1,
                computed: 0xcbf4_3926
            }
        );
        let mut body = bytes.to_vec();
        body.extend_from_slice(&0xcbf4_3926u32.to_le_bytes());
        assert_eq!(attachment_crc(&body), CrcCheck::Valid);
        body[0] ^= 1;
        assert!(attachment_crc(&body).is_invalid());
        assert_eq!(attachment_crc(&[1, 2]), CrcCheck::NotRecorded);
    }

    #[test]
    fn the_summary_crc_ends_before_the_footer_crc_field() {
        // 8 magic + 29 footer record + 8 magic.
        assert_eq!(summary_crc_range(45, 0), Some(8..33));
        assert_eq!(summary_crc_range(100, 40), Some(40..88));
        assert_eq!(summary_crc_range(100, 80), None);
        assert_eq!(summary_crc_range(20, 0), None);
    }
}
