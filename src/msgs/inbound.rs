//! What a message from the network must be before the node takes it: a body no larger than its
//! type allows, in plain CDR (either byte order), that decodes completely, with nothing after
//! the message but the zero padding that ends a CDR stream on a 4-byte boundary. The decoder
//! (cdr_encoding) stops at the message's last field and ignores the rest, so a huge sample with
//! a valid prefix would otherwise be taken.

use super::WingCommand;
use serde::de::DeserializeOwned;
use thiserror::Error;

/// The representation identifiers of plain CDR (RTPS 2.5 §10.5, table 10.3).
pub const CDR_BE: [u8; 2] = [0, 0];
pub const CDR_LE: [u8; 2] = [0, 1];

/// The largest WingCommand body taken (after the 4-byte encapsulation header): the fixed
/// fields take 45 bytes (stamp 8, frame_id's length 4 and NUL 1, the four float64s 32), which
/// leaves 979 for `header.frame_id`, far more than any TF frame name needs.
pub const MAX_COMMAND_BODY: usize = 1024;

/// Why a sample was refused, one kind per counter on /diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefusalKind {
    /// Bytes that are not the message (a string that is not UTF-8, a bad value).
    Undecodable,
    /// The message ends before its last field.
    Truncated,
    /// Larger than the type's largest message.
    Oversized,
    /// Bytes after the message that are not its padding.
    Trailing,
    /// Not plain CDR (another representation identifier).
    Encapsulation,
    /// From a writer of another type on the same topic name.
    WrongType,
}

impl RefusalKind {
    pub const ALL: [RefusalKind; 6] = [
        RefusalKind::Undecodable,
        RefusalKind::Truncated,
        RefusalKind::Oversized,
        RefusalKind::Trailing,
        RefusalKind::Encapsulation,
        RefusalKind::WrongType,
    ];

    /// The key of its counter on /diagnostics.
    pub fn name(self) -> &'static str {
        match self {
            RefusalKind::Undecodable => "undecodable",
            RefusalKind::Truncated => "truncated",
            RefusalKind::Oversized => "oversized",
            RefusalKind::Trailing => "trailing_bytes",
            RefusalKind::Encapsulation => "bad_encapsulation",
            RefusalKind::WrongType => "wrong_type",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// A refused sample, with what was wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Refusal {
    #[error("undecodable: {0}")]
    Undecodable(String),
    #[error("truncated: the message ends after {0} bytes")]
    Truncated(usize),
    #[error("oversized: {len} bytes, at most {max} taken")]
    Oversized { len: usize, max: usize },
    #[error("{extra} trailing bytes after a {used}-byte message")]
    Trailing { used: usize, extra: usize },
    #[error("representation {0:02x?} is not plain CDR (00 00 or 00 01)")]
    Encapsulation([u8; 2]),
    #[error("from a writer of type {0:?}")]
    WrongType(String),
}

impl Refusal {
    pub fn kind(&self) -> RefusalKind {
        match self {
            Refusal::Undecodable(_) => RefusalKind::Undecodable,
            Refusal::Truncated(_) => RefusalKind::Truncated,
            Refusal::Oversized { .. } => RefusalKind::Oversized,
            Refusal::Trailing { .. } => RefusalKind::Trailing,
            Refusal::Encapsulation(_) => RefusalKind::Encapsulation,
            Refusal::WrongType(_) => RefusalKind::WrongType,
        }
    }
}

/// `body` (what follows the encapsulation header `encoding`) as exactly one `M` of at most
/// `max` bytes.
pub fn decode_exact<M: DeserializeOwned>(
    body: &[u8],
    encoding: [u8; 2],
    max: usize,
) -> Result<M, Refusal> {
    if encoding != CDR_LE && encoding != CDR_BE {
        return Err(Refusal::Encapsulation(encoding));
    }
    if body.len() > max {
        return Err(Refusal::Oversized {
            len: body.len(),
            max,
        });
    }
    let decoded = if encoding == CDR_LE {
        cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body)
    } else {
        cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body)
    };
    let (msg, used) = decoded.map_err(|e| match e {
        cdr_encoding::Error::Eof => Refusal::Truncated(body.len()),
        e => Refusal::Undecodable(e.to_string()),
    })?;
    let rest = &body[used.min(body.len())..];
    if !is_padding(used, rest) {
        return Err(Refusal::Trailing {
            used,
            extra: rest.len(),
        });
    }
    Ok(msg)
}

/// A WingCommand's body as [`decode_exact`] takes it.
pub fn command(body: &[u8], encoding: [u8; 2]) -> Result<WingCommand, Refusal> {
    decode_exact(body, encoding, MAX_COMMAND_BODY)
}

/// `rest`, after `used` bytes, is zeros that end the body on a 4-byte boundary (RTPS 2.5
/// §10.5: a serialized payload is padded to a multiple of 4).
fn is_padding(used: usize, rest: &[u8]) -> bool {
    (used + rest.len()).is_multiple_of(4) && rest.len() < 4 && rest.iter().all(|b| *b == 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::cdr;

    fn r3() -> WingCommand {
        WingCommand {
            k_phi: 33.92,
            k_theta: 1410.0,
            k_psi: 8.0,
            m_max: 21.0,
            ..WingCommand::default()
        }
    }

    fn body_le(c: &WingCommand) -> Vec<u8> {
        cdr::body(&cdr::encode(c).expect("encodes"))
            .expect("body")
            .to_vec()
    }

    #[test]
    fn a_well_formed_command_in_either_byte_order_is_taken() {
        let c = r3();
        assert_eq!(command(&body_le(&c), CDR_LE), Ok(c.clone()));
        let be = cdr_encoding::to_vec::<_, byteorder::BigEndian>(&c).expect("encodes");
        assert_eq!(command(&be, CDR_BE), Ok(c));
    }

    #[test]
    fn each_kind_of_bad_body_is_refused_as_that_kind() {
        let good = body_le(&r3());
        let kind = |b: &[u8], e| command(b, e).map(|_| ()).map_err(|r| r.kind());
        assert_eq!(
            kind(&good[..good.len() - 1], CDR_LE),
            Err(RefusalKind::Truncated)
        );
        assert_eq!(kind(&[], CDR_LE), Err(RefusalKind::Truncated));
        // frame_id of 4 bytes that are not UTF-8.
        let mut bad_utf8 = vec![0u8; 8];
        bad_utf8.extend_from_slice(&4u32.to_le_bytes());
        bad_utf8.extend_from_slice(&[0xff, 0xfe, 0xfd, 0]);
        bad_utf8.extend_from_slice(&[0u8; 32]);
        assert_eq!(kind(&bad_utf8, CDR_LE), Err(RefusalKind::Undecodable));
        let mut huge = good.clone();
        huge.resize(1 << 20, 0x55);
        assert_eq!(kind(&huge, CDR_LE), Err(RefusalKind::Oversized));
        let mut trailing = good.clone();
        trailing.extend_from_slice(&[0, 0, 0, 0]);
        assert_eq!(kind(&trailing, CDR_LE), Err(RefusalKind::Trailing));
        for rep in [[0, 2], [0, 3], [0, 6], [0, 7], [0xab, 0xcd]] {
            assert_eq!(kind(&good, rep), Err(RefusalKind::Encapsulation), "{rep:?}");
        }
    }

    #[test]
    fn zero_padding_to_four_bytes_is_not_trailing() {
        // A stream that ends at 46 bytes may take 2 zeros; one that ends at 48 takes none.
        assert!(is_padding(46, &[0, 0]));
        assert!(!is_padding(46, &[0, 1]));
        assert!(!is_padding(48, &[0, 0, 0, 0]));
        assert!(is_padding(48, &[]));
    }

    #[test]
    fn the_bound_takes_a_long_frame_id_and_refuses_one_byte_more() {
        assert_eq!(body_le(&r3()).len(), 48); // 8 + 4 + 1 (NUL) + 3 (padding) + 32
        // With 979 characters the float64s start at 992 unpadded; one more pads them to 1000.
        let mut c = r3();
        c.header.frame_id = "x".repeat(979);
        assert_eq!(body_le(&c).len(), MAX_COMMAND_BODY);
        assert_eq!(command(&body_le(&c), CDR_LE), Ok(c.clone()));
        c.header.frame_id.push('x');
        let b = body_le(&c);
        assert!(b.len() > MAX_COMMAND_BODY);
        assert_eq!(
            command(&b, CDR_LE).map_err(|r| r.kind()),
            Err(RefusalKind::Oversized)
        );
    }

    #[test]
    fn arbitrary_prefixes_of_a_command_never_panic_and_never_pass_short() {
        let good = body_le(&r3());
        for n in 0..good.len() {
            assert!(
                command(&good[..n], CDR_LE).is_err(),
                "prefix of {n} bytes taken"
            );
        }
    }
}
