//! Whether every length inside a record's body fits in the body, before the mcap crate parses
//! it: the crate reserves a string's, a byte array's or a map's declared length before it reads
//! it, so a flipped bit in a length field of a damaged file would allocate up to 4 GiB (found by
//! tests/properties/mcap_files.rs). Layouts from the MCAP specification, record by record.

use mcap::records::op;

/// A walk over a body: each step takes a field, None when it does not fit.
struct Fields<'a> {
    rest: &'a [u8],
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: u64) -> Option<&'a [u8]> {
        let n = usize::try_from(n).ok()?;
        if n > self.rest.len() {
            return None;
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Some(head)
    }

    fn u32(&mut self) -> Option<u64> {
        let b = self.take(4)?;
        Some(u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
    }

    fn u64(&mut self) -> Option<u64> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Some(u64::from_le_bytes(a))
    }

    fn skip(&mut self, n: u64) -> Option<()> {
        self.take(n).map(|_| ())
    }

    /// A string or a byte array with a u32 length.
    fn bytes32(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()?;
        self.take(n)
    }

    /// A map or an array with a u32 length in bytes, its entries checked by `entry`.
    fn map(&mut self, entry: impl Fn(&mut Fields<'a>) -> Option<()>) -> Option<()> {
        let mut inner = Fields {
            rest: self.bytes32()?,
        };
        while !inner.rest.is_empty() {
            entry(&mut inner)?;
        }
        Some(())
    }
}

fn string_pair(f: &mut Fields) -> Option<()> {
    f.bytes32()?;
    f.bytes32().map(|_| ())
}

/// True if every length field of the record `opcode` with this body lies inside the body (a
/// record of an opcode without length fields, or unknown, is left to the parser).
pub(crate) fn lengths_fit(opcode: u8, body: &[u8]) -> bool {
    let mut f = Fields { rest: body };
    let walked = match opcode {
        op::HEADER => f.bytes32().and_then(|_| f.bytes32()).map(|_| ()),
        op::SCHEMA => f
            .skip(2)
            .and_then(|_| f.bytes32())
            .and_then(|_| f.bytes32())
            .and_then(|_| f.bytes32())
            .map(|_| ()),
        op::CHANNEL => f
            .skip(4)
            .and_then(|_| f.bytes32())
            .and_then(|_| f.bytes32())
            .and_then(|_| f.map(string_pair)),
        op::CHUNK => f
            .skip(8 + 8 + 8 + 4)
            .and_then(|_| f.bytes32())
            .and_then(|_| {
                let n = f.u64()?;
                f.skip(n)
            }),
        op::MESSAGE_INDEX => f.skip(2).and_then(|_| f.map(|e| e.skip(16))),
        op::CHUNK_INDEX => f
            .skip(8 * 4)
            .and_then(|_| f.map(|e| e.skip(2 + 8)))
            .and_then(|_| f.skip(8))
            .and_then(|_| f.bytes32())
            .and_then(|_| f.skip(16)),
        op::ATTACHMENT => f
            .skip(16)
            .and_then(|_| f.bytes32())
            .and_then(|_| f.bytes32())
            .and_then(|_| {
                let n = f.u64()?;
                f.skip(n)
            })
            .and_then(|_| f.skip(4)),
        op::ATTACHMENT_INDEX => f
            .skip(8 * 5)
            .and_then(|_| f.bytes32())
            .and_then(|_| f.bytes32())
            .map(|_| ()),
        op::STATISTICS => f
            .skip(8 + 2 + 4 * 4 + 8 + 8)
            .and_then(|_| f.map(|e| e.skip(2 + 8))),
        op::METADATA => f.bytes32().and_then(|_| f.map(string_pair)),
        op::METADATA_INDEX => f.skip(16).and_then(|_| f.bytes32()).map(|_| ()),
        _ => Some(()),
    };
    walked.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        let mut b = (s.len() as u32).to_le_bytes().to_vec();
        b.extend(s.as_bytes());
        b
    }

    fn metadata(name: &str, pairs: &[(&str, &str)]) -> Vec<u8> {
        let mut map = Vec::new();
        for (k, v) in pairs {
            map.extend(string(k));
            map.extend(string(v));
        }
        let mut b = string(name);
        b.extend((map.len() as u32).to_le_bytes());
        b.extend(map);
        b
    }

    #[test]
    fn a_well_formed_record_fits_and_the_crate_reads_it() {
        let b = metadata("flapwing", &[("a", "1"), ("bb", "22")]);
        assert!(lengths_fit(op::METADATA, &b));
        assert!(mcap::parse_record(op::METADATA, &b).is_ok());
    }

    #[test]
    fn a_length_past_the_body_does_not_fit() {
        let good = metadata("flapwing", &[("a", "1")]);
        // The name's length, the map's, and a key's inside the map, each made huge.
        for at in [0, 12, 16] {
            let mut b = good.clone();
            b[at + 3] = 0x80;
            assert!(!lengths_fit(op::METADATA, &b), "length at {at}");
        }
        let mut cut = good.clone();
        cut.pop();
        assert!(!lengths_fit(op::METADATA, &cut));
    }

    #[test]
    fn every_layout_takes_its_minimal_record() {
        let empty = string("");
        let cases: Vec<(u8, Vec<u8>)> = vec![
            (op::HEADER, [empty.clone(), empty.clone()].concat()),
            (
                op::SCHEMA,
                [vec![1, 0], empty.clone(), empty.clone(), empty.clone()].concat(),
            ),
            (
                op::CHANNEL,
                [
                    vec![1, 0, 1, 0],
                    empty.clone(),
                    empty.clone(),
                    empty.clone(),
                ]
                .concat(),
            ),
            (op::MESSAGE_INDEX, [vec![1, 0], empty.clone()].concat()),
            (
                op::CHUNK_INDEX,
                [
                    vec![0; 32],
                    empty.clone(),
                    vec![0; 8],
                    empty.clone(),
                    vec![0; 16],
                ]
                .concat(),
            ),
            (
                op::ATTACHMENT_INDEX,
                [vec![0; 40], empty.clone(), empty.clone()].concat(),
            ),
            (op::STATISTICS, [vec![0; 42], empty.clone()].concat()),
            (op::METADATA, [empty.clone(), empty.clone()].concat()),
            (op::METADATA_INDEX, [vec![0; 16], empty.clone()].concat()),
        ];
        for (opcode, body) in cases {
            assert!(lengths_fit(opcode, &body), "opcode {opcode:#04x}");
            assert!(
                mcap::parse_record(opcode, &body).is_ok(),
                "opcode {opcode:#04x}"
            );
            assert!(
                !lengths_fit(opcode, &body[..body.len() - 1]),
                "opcode {opcode:#04x} cut"
            );
        }
    }
}
