//! Consistent Overhead Byte Stuffing (Cheshire and Baker, IEEE/ACM Trans. Networking 7, 1999)
//! with a zero delimiter: how the frames travel over a serial line. A frame of n bytes becomes
//! at most n + 1 + n/254 bytes without zeros, then one 0. Sans-io, allocation-free.

use thiserror::Error;

/// The largest encoded frame this decoder keeps (an 80-byte sensor frame needs 81).
pub const MAX_ENCODED: usize = 128;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum CobsError {
    #[error("COBS packet ends inside a block")]
    Truncated,
    #[error("COBS packet holds a zero byte")]
    Zero,
    #[error("COBS packet longer than {MAX_ENCODED} bytes")]
    Overlong,
    #[error("empty COBS packet")]
    Empty,
    #[error("decoded COBS packet longer than its buffer of {room} bytes")]
    NoRoom { room: usize },
}

/// Encodes `data` into `out` followed by the 0 delimiter; returns the bytes written.
/// `out` must hold `data.len() + data.len() / 254 + 2` bytes.
pub fn encode(data: &[u8], out: &mut [u8]) -> usize {
    let mut code_at = 0;
    let mut n = 1;
    let mut code = 1u8;
    for &byte in data {
        if byte == 0 {
            out[code_at] = code;
            code_at = n;
            n += 1;
            code = 1;
        } else {
            out[n] = byte;
            n += 1;
            code += 1;
            if code == 0xFF {
                out[code_at] = code;
                code_at = n;
                n += 1;
                code = 1;
            }
        }
    }
    out[code_at] = code;
    out[n] = 0;
    n + 1
}

/// Decodes one packet (without its 0 delimiter) into `out`; returns the bytes written, or
/// [`CobsError::NoRoom`] if they do not fit in `out` (at most `packet.len() - 1` are written).
pub fn decode(packet: &[u8], out: &mut [u8]) -> Result<usize, CobsError> {
    if packet.is_empty() {
        return Err(CobsError::Empty);
    }
    let (mut i, mut n) = (0, 0);
    while i < packet.len() {
        let code = packet[i] as usize;
        if code == 0 {
            return Err(CobsError::Zero);
        }
        if i + code > packet.len() {
            return Err(CobsError::Truncated);
        }
        let room = CobsError::NoRoom { room: out.len() };
        for &b in &packet[i + 1..i + code] {
            if b == 0 {
                return Err(CobsError::Zero);
            }
            *out.get_mut(n).ok_or(room)? = b;
            n += 1;
        }
        i += code;
        if code < 0xFF && i < packet.len() {
            *out.get_mut(n).ok_or(room)? = 0;
            n += 1;
        }
    }
    Ok(n)
}

/// Splits a byte stream at its zeros and decodes each packet. A packet longer than
/// [`MAX_ENCODED`] is dropped whole (reported once, at its delimiter).
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: [u8; MAX_ENCODED],
    len: usize,
    overlong: bool,
    out: [u8; MAX_ENCODED],
}

impl Default for Decoder {
    fn default() -> Self {
        Self {
            buf: [0; MAX_ENCODED],
            len: 0,
            overlong: false,
            out: [0; MAX_ENCODED],
        }
    }
}

impl Decoder {
    /// Takes one byte; at a delimiter, returns the decoded packet (or why it is not one).
    /// Empty packets (two zeros in a row, or a leading zero that resynchronises) are skipped.
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], CobsError>> {
        if byte != 0 {
            if self.len < MAX_ENCODED {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overlong = true;
            }
            return None;
        }
        let (len, overlong) = (self.len, self.overlong);
        self.len = 0;
        self.overlong = false;
        if overlong {
            return Some(Err(CobsError::Overlong));
        }
        if len == 0 {
            return None;
        }
        Some(decode(&self.buf[..len], &mut self.out).map(|n| &self.out[..n]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packet_that_does_not_fit_its_buffer_is_refused() {
        let mut enc = [0u8; 300];
        let n = encode(&[7u8; 200], &mut enc);
        let mut small = [0u8; MAX_ENCODED];
        assert_eq!(
            decode(&enc[..n - 1], &mut small),
            Err(CobsError::NoRoom { room: MAX_ENCODED })
        );
        let mut none: [u8; 0] = [];
        assert_eq!(
            decode(&[2, 1, 1, 1], &mut none),
            Err(CobsError::NoRoom { room: 0 })
        );
        let mut big = [0u8; 300];
        assert_eq!(decode(&enc[..n - 1], &mut big), Ok(200));
    }

    fn round_trip(data: &[u8]) {
        let mut enc = [0u8; 600];
        let n = encode(data, &mut enc);
        assert_eq!(enc[n - 1], 0);
        assert!(!enc[..n - 1].contains(&0), "{data:?}");
        assert!(n <= data.len() + data.len() / 254 + 2);
        let mut dec = [0u8; 600];
        let m = decode(&enc[..n - 1], &mut dec).unwrap();
        assert_eq!(&dec[..m], data);
    }

    #[test]
    fn known_vectors() {
        // From the COBS paper and Wikipedia's table.
        let mut out = [0u8; 16];
        let n = encode(&[0x00], &mut out);
        assert_eq!(&out[..n], &[0x01, 0x01, 0x00]);
        let n = encode(&[0x11, 0x22, 0x00, 0x33], &mut out);
        assert_eq!(&out[..n], &[0x03, 0x11, 0x22, 0x02, 0x33, 0x00]);
        let n = encode(&[0x11, 0x00, 0x00, 0x00], &mut out);
        assert_eq!(&out[..n], &[0x02, 0x11, 0x01, 0x01, 0x01, 0x00]);
    }

    #[test]
    fn round_trips() {
        round_trip(&[]);
        round_trip(&[0; 40]);
        round_trip(&[1; 40]);
        let ramp: Vec<u8> = (0..=255u8).cycle().take(520).collect();
        round_trip(&ramp);
        let no_zero: Vec<u8> = (1..=255u8).cycle().take(510).collect();
        round_trip(&no_zero);
    }

    #[test]
    fn the_stream_decoder_splits_resyncs_and_refuses() {
        let mut d = Decoder::default();
        let mut stream = vec![0u8, 0];
        let mut enc = [0u8; 64];
        for frame in [[1u8, 0, 2].as_slice(), &[0, 0], &[7; 5]] {
            let n = encode(frame, &mut enc);
            stream.extend_from_slice(&enc[..n]);
        }
        let mut got = Vec::new();
        for b in stream {
            if let Some(p) = d.push(b) {
                got.push(p.unwrap().to_vec());
            }
        }
        assert_eq!(got, vec![vec![1, 0, 2], vec![0, 0], vec![7; 5]]);
        // Overlong, then a good packet: the first is reported, the second decodes.
        for _ in 0..200 {
            assert!(d.push(5).is_none());
        }
        assert_eq!(d.push(0).unwrap(), Err(CobsError::Overlong));
        for b in [0x03, 9, 9, 0] {
            if let Some(p) = d.push(b) {
                assert_eq!(p.unwrap(), &[9, 9]);
            }
        }
        // A block that runs past the packet's end.
        for b in [0x05, 1, 0] {
            if let Some(p) = d.push(b) {
                assert_eq!(p, Err(CobsError::Truncated));
            }
        }
    }
}
