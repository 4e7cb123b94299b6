//! CDR with its encapsulation header, as DDS sends the project's messages and MCAP records them:
//! plain CDR, little endian (`00 01 00 00`), then the body. Encoded once per message and shared
//! by every sink ([`super::sink`]).

use thiserror::Error;

/// The encapsulation header of plain little-endian CDR with no options.
pub const HEADER: [u8; 4] = [0, 1, 0, 0];

/// What can go wrong encoding or decoding a message.
#[derive(Debug, Error)]
pub enum CdrError {
    #[error("CDR encoding")]
    Encode(#[source] cdr_encoding::Error),
    #[error("CDR decoding")]
    Decode(#[source] cdr_encoding::Error),
    #[error("CDR encapsulation {0:02x} {1:02x} is not little-endian plain CDR (00 01)")]
    Encapsulation(u8, u8),
    #[error("message shorter than its CDR header")]
    Short,
}

/// The header, then the body (the serializer counts alignment from the body's first byte).
pub fn encode<M: serde::Serialize>(msg: &M) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(&HEADER);
    cdr_encoding::to_writer::<M, byteorder::LittleEndian, _>(&mut out, msg)
        .map_err(CdrError::Encode)?;
    Ok(out)
}

/// The body of little-endian CDR data (what follows the header).
pub fn body(data: &[u8]) -> Result<&[u8], CdrError> {
    match data {
        [0, 1, _, _, rest @ ..] => Ok(rest),
        [a, b, _, _, ..] => Err(CdrError::Encapsulation(*a, *b)),
        _ => Err(CdrError::Short),
    }
}

/// The inverse of [`encode`] for a known type.
pub fn decode<M: serde::de::DeserializeOwned>(data: &[u8]) -> Result<M, CdrError> {
    cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body(data)?)
        .map(|(m, _)| m)
        .map_err(CdrError::Decode)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs as m;

    #[test]
    fn header_then_body_aligned_from_the_body() {
        let cmd = m::WingCommand {
            k_phi: 1.5,
            ..m::WingCommand::default()
        };
        let bytes = encode(&cmd).expect("encodes");
        let plain = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&cmd).expect("plain");
        assert_eq!(&bytes[..4], &HEADER);
        assert_eq!(&bytes[4..], &plain[..]);
        assert_eq!(decode::<m::WingCommand>(&bytes).expect("decodes"), cmd);
        assert!(matches!(
            decode::<m::WingCommand>(&[0, 0, 0, 0, 1]),
            Err(CdrError::Encapsulation(0, 0))
        ));
        assert!(matches!(
            decode::<m::WingCommand>(&[0, 1]),
            Err(CdrError::Short)
        ));
    }
}
