//! One chunk record, unpacked without I/O: its declared sizes checked before anything is
//! allocated from them, its data decompressed whole (zstd, lz4 or none) and its CRC checked
//! over the uncompressed records before any of them is given out, every record length bounded
//! by the chunk.
//!
//! The decompression is done here rather than through the mcap crate's linear reader: one call
//! into a buffer of the declared size is faster than the crate's piecewise path, and the CRC is
//! then one separate step, which is what lets its cost be measured (benches/bag_read.rs).

use super::integrity::ChunkFault;
use mcap::records::{self, op};
use std::io::Read;

/// A chunk larger than this once decompressed is treated as damage, not allocated.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Whether a chunk's declared sizes are believable: at most 1 GiB decompressed, and no more
/// than its compression can expand to (zstd about 32768:1, lz4 255:1, none 1:1). A corrupt size
/// must not allocate gigabytes.
pub fn plausible(compression: &str, compressed: u64, uncompressed: u64) -> Result<(), ChunkFault> {
    let max_ratio = match compression {
        "" => 1,
        "lz4" => 256,
        _ => 65_536,
    };
    if uncompressed > MAX_CHUNK_BYTES
        || uncompressed > compressed.saturating_mul(max_ratio).saturating_add(1 << 16)
    {
        return Err(ChunkFault::Sizes(format!(
            "it declares {uncompressed} bytes uncompressed from {compressed} bytes `{compression}`"
        )));
    }
    Ok(())
}

/// Decompresses chunks; one zstd context serves every chunk of a read.
#[derive(Default)]
pub struct Unpacker {
    zstd: Option<zstd::bulk::Decompressor<'static>>,
}

impl Unpacker {
    /// The uncompressed records of a chunk: exactly `header.uncompressed_size` bytes, or a
    /// fault.
    fn decompress(
        &mut self,
        header: &records::ChunkHeader,
        data: &[u8],
    ) -> Result<Vec<u8>, ChunkFault> {
        plausible(
            &header.compression,
            header.compressed_size,
            header.uncompressed_size,
        )?;
        let n = header.uncompressed_size as usize;
        let fault = |reason: String| ChunkFault::Decompress {
            compression: header.compression.clone(),
            reason,
        };
        let out = match header.compression.as_str() {
            "" => data.to_vec(),
            "zstd" => {
                let z = match &mut self.zstd {
                    Some(z) => z,
                    None => self
                        .zstd
                        .insert(zstd::bulk::Decompressor::new().map_err(|e| fault(e.to_string()))?),
                };
                let mut out = vec![0u8; n];
                let wrote = z
                    .decompress_to_buffer(data, &mut out[..])
                    .map_err(|e| fault(e.to_string()))?;
                out.truncate(wrote);
                out
            }
            "lz4" => lz4_frames(data, n).map_err(|e| fault(e.to_string()))?,
            other => return Err(fault(format!("compression `{other}` is not supported"))),
        };
        if out.len() != n {
            return Err(ChunkFault::Sizes(format!(
                "it declares {n} bytes uncompressed, its data give {}",
                out.len()
            )));
        }
        Ok(out)
    }

    /// Calls `f` on each record of one chunk (`body`: the chunk record after its opcode and
    /// length), after the chunk's CRC has been checked over all of its uncompressed
    /// records (unless `check_crc` is false: benchmarks only). A chunk whose writer recorded no
    /// CRC (0) cannot be checked and is read as it is.
    pub fn records(
        &mut self,
        body: &[u8],
        check_crc: bool,
        mut f: impl FnMut(records::Record<'_>) -> Result<(), ChunkFault>,
    ) -> Result<(), ChunkFault> {
        let (header, data) = unpack(body)?;
        let uncompressed = self.decompress(&header, data)?;
        if check_crc && header.uncompressed_crc != 0 {
            let computed = crc32fast::hash(&uncompressed);
            if computed != header.uncompressed_crc {
                return Err(ChunkFault::Crc {
                    recorded: header.uncompressed_crc,
                    computed,
                });
            }
        }
        let mut pos = 0usize;
        while pos < uncompressed.len() {
            let (opcode, body) = super::reader::frame(&uncompressed, pos)
                .map_err(|e| ChunkFault::Records(e.replace("the file", "the chunk")))?;
            if opcode == op::CHUNK {
                return Err(ChunkFault::Records("a chunk inside a chunk".into()));
            }
            let r = super::reader::parse(opcode, body).map_err(ChunkFault::Records)?;
            f(r)?;
            pos += 9 + body.len();
        }
        Ok(())
    }

    /// The message records of one chunk (`body` as for [`Unpacker::records`]), owned, in file
    /// order.
    pub fn messages(
        &mut self,
        body: &[u8],
        check_crc: bool,
    ) -> Result<Vec<(records::MessageHeader, Vec<u8>)>, ChunkFault> {
        let mut out = Vec::new();
        self.records(body, check_crc, |r| {
            if let records::Record::Message { header, data } = r {
                out.push((header, data.into_owned()));
            }
            Ok(())
        })?;
        Ok(out)
    }
}

/// Concatenated lz4 frames, at most `n` bytes of output (more is an error, not an allocation).
fn lz4_frames(mut src: &[u8], n: usize) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(n);
    while !src.is_empty() && out.len() <= n {
        let mut d = lz4::Decoder::new(src)?;
        let room = (n - out.len()) as u64 + 1;
        (&mut d).take(room).read_to_end(&mut out)?;
        let (rest, done) = d.finish();
        done?;
        if rest.len() == src.len() {
            break;
        }
        src = rest;
    }
    Ok(out)
}

/// Offset of the compression name's length in a chunk record's body.
const COMPRESSION_LEN_AT: usize = 8 + 8 + 8 + 4;

/// The header and the compressed data of a chunk record's body.
fn unpack(body: &[u8]) -> Result<(records::ChunkHeader, &[u8]), ChunkFault> {
    // The compression name's length is untrusted: check it against the body before the
    // parser allocates from it.
    let fits = body
        .get(COMPRESSION_LEN_AT..COMPRESSION_LEN_AT + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .is_some_and(|len| len <= body.len().saturating_sub(COMPRESSION_LEN_AT + 4 + 8));
    if !fits {
        return Err(ChunkFault::Header(
            "is unreadable (cut, or its compression name's length runs past the record)".into(),
        ));
    }
    match mcap::parse_record(op::CHUNK, body) {
        Ok(records::Record::Chunk { header, data }) => match data {
            std::borrow::Cow::Borrowed(d) => Ok((header, d)),
            std::borrow::Cow::Owned(_) => Err(ChunkFault::Header("is not a chunk record's".into())),
        },
        Ok(_) => Err(ChunkFault::Header("is not a chunk record's".into())),
        Err(e) => Err(ChunkFault::Header(format!("is unreadable ({e})"))),
    }
}

/// The header of a chunk record's body.
pub fn header(body: &[u8]) -> Result<records::ChunkHeader, ChunkFault> {
    unpack(body).map(|(h, _)| h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The body of the one chunk record of a small MCAP file.
    fn one_chunk(compression: Option<mcap::Compression>) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(compression)
            .create(&mut out)
            .expect("writer");
        let ch = w
            .add_channel(0, "/t", "raw", &Default::default())
            .expect("channel");
        for i in 0..100u32 {
            let header = records::MessageHeader {
                channel_id: ch,
                sequence: i,
                log_time: u64::from(i),
                publish_time: u64::from(i),
            };
            w.write_to_known_channel(&header, &i.to_le_bytes().repeat(50))
                .expect("write");
        }
        w.finish().expect("finish");
        drop(w);
        let bytes = out.into_inner();
        let summary = mcap::Summary::read(&bytes).expect("read").expect("summary");
        let c = &summary.chunk_indexes[0];
        let at = c.chunk_start_offset as usize + 9;
        bytes[at..at - 9 + c.chunk_length as usize].to_vec()
    }

    #[test]
    fn every_compression_unpacks_to_the_messages_and_a_flipped_bit_fails_the_crc() {
        for compression in [
            None,
            Some(mcap::Compression::Zstd),
            Some(mcap::Compression::Lz4),
        ] {
            let record = one_chunk(compression);
            let mut u = Unpacker::default();
            let msgs = u.messages(&record, true).expect("whole");
            assert_eq!(msgs.len(), 100, "{compression:?}");
            assert_eq!(msgs[7].1, 7u32.to_le_bytes().repeat(50));
            let h = header(&record).expect("header");
            // A bit flipped in the uncompressed CRC field: the data are whole, the CRC is not.
            let mut bad = record.clone();
            bad[24] ^= 1;
            match u.messages(&bad, true) {
                Err(ChunkFault::Crc { recorded, computed }) => {
                    assert_eq!(computed, h.uncompressed_crc);
                    assert_eq!(recorded, h.uncompressed_crc ^ 1);
                }
                other => panic!("{compression:?}: {other:?}"),
            }
            // Unchecked (the benchmark's switch), the same bytes read.
            assert_eq!(u.messages(&bad, false).expect("unchecked").len(), 100);
            // A corrupt uncompressed size is a fault, never an allocation of that size.
            let mut big = record.clone();
            big[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
            assert!(matches!(u.messages(&big, true), Err(ChunkFault::Sizes(_))));
        }
    }

    #[test]
    fn a_cut_or_overlong_header_is_a_fault() {
        let record = one_chunk(Some(mcap::Compression::Zstd));
        let mut u = Unpacker::default();
        for cut in [0, 5, 20, 30, 40] {
            assert!(u.messages(&record[..cut], true).is_err(), "cut at {cut}");
        }
        let mut long = record.clone();
        long[COMPRESSION_LEN_AT..COMPRESSION_LEN_AT + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            u.messages(&long, true),
            Err(ChunkFault::Header(_))
        ));
    }
}
