//! Where a recording's bytes come from: a file, read piece by piece at offsets (positioned
//! reads, no shared cursor), or bytes already in memory. Nothing reads a whole file: a record,
//! a chunk or a block at a time, so the memory a read takes is bounded by the largest chunk,
//! not by the file (a one-hour recording is gigabytes).
//!
//! [`Window`] reads records in file order through one buffer (the scan of a crashed file);
//! [`Source::crc32`] hashes a range block by block.

use std::fs::File;
use std::io;
use std::os::unix::fs::FileExt;

/// A block of a sequential read or hash.
const BLOCK: usize = 1 << 20;

/// A record longer than this is treated as damage rather than allocated.
pub const MAX_RECORD_BYTES: u64 = super::chunk::MAX_CHUNK_BYTES + (1 << 20);

/// The bytes of a recording.
pub enum Source {
    File { file: File, len: u64 },
    Memory(Vec<u8>),
}

impl Source {
    pub fn file(file: File) -> io::Result<Self> {
        let len = file.metadata()?.len();
        Ok(Source::File { file, len })
    }

    pub fn len(&self) -> u64 {
        match self {
            Source::File { len, .. } => *len,
            Source::Memory(b) => b.len() as u64,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Fills `buf` from offset `at` (an error if the file ends first).
    pub fn read_into(&self, at: u64, buf: &mut [u8]) -> io::Result<()> {
        match self {
            Source::File { file, .. } => file.read_exact_at(buf, at),
            Source::Memory(b) => {
                let piece = usize::try_from(at)
                    .ok()
                    .and_then(|a| b.get(a..a.checked_add(buf.len())?))
                    .ok_or_else(|| io::Error::from(io::ErrorKind::UnexpectedEof))?;
                buf.copy_from_slice(piece);
                Ok(())
            }
        }
    }

    /// `len` bytes from offset `at`; the range is checked against the file before allocating.
    pub fn read(&self, at: u64, len: u64) -> io::Result<Vec<u8>> {
        let fits = at.checked_add(len).is_some_and(|end| end <= self.len());
        if !fits {
            return Err(io::Error::from(io::ErrorKind::UnexpectedEof));
        }
        let len = usize::try_from(len).map_err(|_| io::Error::from(io::ErrorKind::OutOfMemory))?;
        let mut buf = vec![0u8; len];
        self.read_into(at, &mut buf)?;
        Ok(buf)
    }

    /// Feeds the bytes `start..end` to `hasher`, a block at a time.
    pub fn hash_into(
        &self,
        start: u64,
        end: u64,
        hasher: &mut crc32fast::Hasher,
    ) -> io::Result<()> {
        if let Source::Memory(b) = self {
            let piece = usize::try_from(start)
                .ok()
                .zip(usize::try_from(end).ok())
                .and_then(|(a, z)| b.get(a..z))
                .ok_or_else(|| io::Error::from(io::ErrorKind::UnexpectedEof))?;
            hasher.update(piece);
            return Ok(());
        }
        let mut buf = vec![0u8; BLOCK.min(end.saturating_sub(start) as usize)];
        let mut at = start;
        while at < end {
            let n = BLOCK.min((end - at) as usize);
            self.read_into(at, &mut buf[..n])?;
            hasher.update(&buf[..n]);
            at += n as u64;
        }
        Ok(())
    }

    /// The CRC-32 of the bytes `start..end`.
    pub fn crc32(&self, start: u64, end: u64) -> io::Result<u32> {
        let mut h = crc32fast::Hasher::new();
        self.hash_into(start, end, &mut h)?;
        Ok(h.finalize())
    }
}

/// Why a record could not be framed: a sentence, as [`super::reader::frame`] words it.
pub type FrameError = String;

/// Records read in file order through one buffer, refilled a block at a time (or to the size
/// of a record longer than a block).
pub struct Window<'a> {
    source: &'a Source,
    buf: Vec<u8>,
    /// File offset of `buf[0]`.
    start: u64,
}

impl<'a> Window<'a> {
    pub fn new(source: &'a Source) -> Self {
        Self {
            source,
            buf: Vec::new(),
            start: 0,
        }
    }

    /// The bytes `at..at + len`, refilling the buffer if they are not all in it.
    fn bytes(&mut self, at: u64, len: usize) -> io::Result<&[u8]> {
        let inside = at >= self.start
            && at
                .checked_add(len as u64)
                .is_some_and(|end| end <= self.start + self.buf.len() as u64);
        if !inside {
            let want = (len.max(BLOCK) as u64).min(self.source.len().saturating_sub(at));
            if want < len as u64 {
                return Err(io::Error::from(io::ErrorKind::UnexpectedEof));
            }
            self.buf.resize(want as usize, 0);
            self.source.read_into(at, &mut self.buf)?;
            self.start = at;
            // A buffer grown for one long record goes back to a block afterwards.
            if self.buf.capacity() > 4 * BLOCK && len <= BLOCK {
                self.buf.shrink_to(BLOCK);
            }
        }
        let from = (at - self.start) as usize;
        Ok(&self.buf[from..from + len])
    }

    /// The record at `pos`: its opcode and body (the whole record is `9 + body.len()` bytes),
    /// or why it cannot be framed (cut by the end of the file, or longer than
    /// [`MAX_RECORD_BYTES`]).
    pub fn record(&mut self, pos: u64) -> Result<(u8, &[u8]), FrameError> {
        let file_len = self.source.len();
        let left = file_len.saturating_sub(pos);
        let io = |e: io::Error| format!("the file cannot be read at byte {pos}: {e}");
        if left < 9 {
            let what = match self.bytes(pos, left as usize).ok().and_then(|b| b.first()) {
                Some(&opcode) => format!("a {} record", super::reader::op_name(opcode)),
                None => "a record".to_owned(),
            };
            return Err(format!(
                "the file ends inside the opcode and length of {what} ({left} of 9 bytes)"
            ));
        }
        let head = self.bytes(pos, 9).map_err(io)?;
        let opcode = head[0];
        let mut n = [0u8; 8];
        n.copy_from_slice(&head[1..9]);
        let len = u64::from_le_bytes(n);
        let avail = left - 9;
        if len > avail {
            return Err(if opcode == mcap::records::op::CHUNK && len == u64::MAX {
                "the file ends inside a chunk that was never closed (the writer stopped while it was open)"
                    .to_owned()
            } else {
                format!(
                    "the file ends inside a {} record ({avail} of {len} bytes present)",
                    super::reader::op_name(opcode)
                )
            });
        }
        if len > MAX_RECORD_BYTES {
            return Err(format!(
                "a {} record declares {len} bytes, more than any record this reader accepts",
                super::reader::op_name(opcode)
            ));
        }
        let body = self.bytes(pos + 9, len as usize).map_err(io)?;
        Ok((opcode, body))
    }

    /// The 9-byte opcode and length of the record at `pos`, and the record's whole length, without
    /// reading its body.
    pub fn record_length(&mut self, pos: u64) -> Result<(u8, u64), FrameError> {
        let left = self.source.len().saturating_sub(pos);
        if left < 9 {
            return Err(format!(
                "the file ends inside the opcode and length of a record ({left} of 9 bytes)"
            ));
        }
        let head = self
            .bytes(pos, 9)
            .map_err(|e| format!("the file cannot be read at byte {pos}: {e}"))?;
        let mut n = [0u8; 8];
        n.copy_from_slice(&head[1..9]);
        let len = u64::from_le_bytes(n);
        if len > left - 9 {
            return Err(format!(
                "the file ends inside a {} record",
                super::reader::op_name(head[0])
            ));
        }
        Ok((head[0], 9 + len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    #[test]
    fn a_file_and_memory_read_alike_and_ranges_past_the_end_are_errors() {
        let mut bytes = Vec::new();
        for i in 0..3000u32 {
            bytes.extend(record(0x05, &i.to_le_bytes().repeat(200)));
        }
        let path = std::env::temp_dir().join(format!("flapwing-source-{}", std::process::id()));
        std::fs::write(&path, &bytes).expect("write");
        let file = Source::file(File::open(&path).expect("open")).expect("source");
        let memory = Source::Memory(bytes.clone());
        for s in [&file, &memory] {
            assert_eq!(s.len(), bytes.len() as u64);
            assert_eq!(s.read(9, 4).expect("read"), 0u32.to_le_bytes());
            assert!(s.read(s.len() - 2, 3).is_err());
            assert!(s.read(u64::MAX, 1).is_err());
            assert_eq!(
                s.crc32(3, s.len() - 5).expect("crc"),
                crc32fast::hash(&bytes[3..bytes.len() - 5])
            );
            let mut w = Window::new(s);
            let mut pos = 0u64;
            let mut i = 0u32;
            while pos < s.len() {
                let (opcode, body) = w.record(pos).expect("record");
                assert_eq!((opcode, &body[..4]), (0x05, &i.to_le_bytes()[..]));
                pos += 9 + body.len() as u64;
                i += 1;
            }
            assert_eq!(i, 3000);
            assert!(w.record(pos).unwrap_err().contains("0 of 9 bytes"));
        }
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_cut_or_huge_record_is_not_framed() {
        let mut bytes = record(0x06, &[0; 100]);
        bytes.truncate(50);
        let s = Source::Memory(bytes);
        let e = Window::new(&s).record(0).unwrap_err();
        assert!(e.contains("41 of 100 bytes present"), "{e}");
        let mut huge = vec![0x06];
        huge.extend_from_slice(&u64::MAX.to_le_bytes());
        let e = Window::new(&Source::Memory(huge)).record(0).unwrap_err();
        assert!(e.contains("ends inside"), "{e}");
    }
}
