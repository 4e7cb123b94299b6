//! The two HIL frames on the wire (issue 12 §2), little-endian, fixed size, so that a
//! microcontroller can `memcpy` them: the 40-byte drive frame (board → wing) and the 80-byte
//! sensor frame (wing → board), each ending in the CRC-32 (IEEE 802.3, as zlib's `crc32`) of
//! the bytes before it. Sans-io: bytes in, values out. docs/hil.md has the tables and a C struct.

use thiserror::Error;

/// `FWD1`: a drive frame.
pub const DRIVE_MAGIC: [u8; 4] = *b"FWD1";
/// `FWS1`: a sensor frame.
pub const SENSOR_MAGIC: [u8; 4] = *b"FWS1";
pub const DRIVE_FRAME_LEN: usize = 40;
pub const SENSOR_FRAME_LEN: usize = 80;

/// Drive frame flag bit 0: the drive is on (0: drive off, the safe state).
pub const FLAG_ENABLE: u32 = 1 << 0;
/// Drive frame flag bit 1: back to rest, and this frame is tick 0 (a rebooted board resyncs).
pub const FLAG_RESTART: u32 = 1 << 1;

/// Sensor status bit 0: the watchdog has tripped (the drive is in its safe state).
pub const STATUS_WATCHDOG: u32 = 1 << 0;
/// Sensor status bit 1: a frame over a limit was refused (or the current limit cut the drive).
pub const STATUS_LIMIT: u32 = 1 << 1;
/// Sensor status bit 2: a malformed frame was seen since the last reply.
pub const STATUS_MALFORMED: u32 = 1 << 2;
/// Sensor status bit 3: the state diverged and was reset to rest.
pub const STATUS_DIVERGED: u32 = 1 << 3;
/// Sensor status bit 4: a frame for a wrong tick was refused.
pub const STATUS_WRONG_TICK: u32 = 1 << 4;

/// A frame that cannot be decoded. Each kind is counted apart by the session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum FrameError {
    #[error("frame of {len} bytes, shorter than {expected}")]
    Short { len: usize, expected: usize },
    #[error("frame of {len} bytes, longer than {expected}")]
    Long { len: usize, expected: usize },
    #[error("wrong magic {found:02x?} (expected {expected:?})")]
    Magic {
        found: [u8; 4],
        expected: &'static str,
    },
    #[error("CRC-32 {stored:#010x} in the frame, {computed:#010x} computed")]
    Crc { stored: u32, computed: u32 },
}

/// How a received frame failed to decode, as a recording keeps it (`DriveSample.malformed`):
/// 0 decoded, then short, long, bad magic, bad CRC, and bytes on a serial line that did not
/// make a COBS packet.
pub const DECODED: u8 = 0;
pub const MALFORMED_SHORT: u8 = 1;
pub const MALFORMED_LONG: u8 = 2;
pub const MALFORMED_MAGIC: u8 = 3;
pub const MALFORMED_CRC: u8 = 4;
pub const MALFORMED_FRAMING: u8 = 5;

impl FrameError {
    /// Its `MALFORMED_*` code.
    pub fn code(&self) -> u8 {
        match self {
            FrameError::Short { .. } => MALFORMED_SHORT,
            FrameError::Long { .. } => MALFORMED_LONG,
            FrameError::Magic { .. } => MALFORMED_MAGIC,
            FrameError::Crc { .. } => MALFORMED_CRC,
        }
    }
}

/// Board → wing, 40 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveFrame {
    /// The board's own counter (wrapping).
    pub seq: u32,
    /// In lockstep, the control tick this frame is for (0, 1, 2, ...); otherwise 0.
    pub tick: u64,
    /// Torque (N·m) or voltage (V), per the actuator.
    pub u0: f64,
    /// The second channel (the piezo's bias rail, V), else 0.
    pub u1: f64,
    /// [`FLAG_ENABLE`], [`FLAG_RESTART`]; the other bits are reserved (sent as 0, ignored).
    pub flags: u32,
}

impl DriveFrame {
    pub fn enabled(&self) -> bool {
        self.flags & FLAG_ENABLE != 0
    }
    pub fn restart(&self) -> bool {
        self.flags & FLAG_RESTART != 0
    }

    pub fn encode(&self) -> [u8; DRIVE_FRAME_LEN] {
        let mut b = [0u8; DRIVE_FRAME_LEN];
        b[0..4].copy_from_slice(&DRIVE_MAGIC);
        b[4..8].copy_from_slice(&self.seq.to_le_bytes());
        b[8..16].copy_from_slice(&self.tick.to_le_bytes());
        b[16..24].copy_from_slice(&self.u0.to_le_bytes());
        b[24..32].copy_from_slice(&self.u1.to_le_bytes());
        b[32..36].copy_from_slice(&self.flags.to_le_bytes());
        let crc = crc32(&b[..36]);
        b[36..40].copy_from_slice(&crc.to_le_bytes());
        b
    }

    pub fn decode(b: &[u8]) -> Result<Self, FrameError> {
        let b = checked(b, DRIVE_FRAME_LEN, DRIVE_MAGIC, "FWD1")?;
        Ok(Self {
            seq: u32_at(b, 4),
            tick: u64_at(b, 8),
            u0: f64_at(b, 16),
            u1: f64_at(b, 24),
            flags: u32_at(b, 32),
        })
    }
}

/// Wing → board, 80 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFrame {
    /// The seq of the last drive frame applied.
    pub seq: u32,
    /// The control tick just completed (2⁶⁴ − 1 before the first).
    pub tick: u64,
    /// Simulated time at the tick's end, s.
    pub time: f64,
    /// Stroke φ as the encoder reads it, rad.
    pub phi: f64,
    /// Deviation θ, rad.
    pub theta: f64,
    /// Rotation ψ, rad.
    pub psi: f64,
    /// The actuator's current, A (0 for `torque`).
    pub current: f64,
    /// The vertical aerodynamic force in the body frame, N.
    pub lift: f64,
    /// The torque applied on the stroke axis, N·m.
    pub torque: f64,
    /// `STATUS_*` bits.
    pub status: u32,
}

impl SensorFrame {
    pub fn encode(&self) -> [u8; SENSOR_FRAME_LEN] {
        let mut b = [0u8; SENSOR_FRAME_LEN];
        b[0..4].copy_from_slice(&SENSOR_MAGIC);
        b[4..8].copy_from_slice(&self.seq.to_le_bytes());
        b[8..16].copy_from_slice(&self.tick.to_le_bytes());
        let values = [
            self.time,
            self.phi,
            self.theta,
            self.psi,
            self.current,
            self.lift,
            self.torque,
        ];
        for (k, v) in values.iter().enumerate() {
            b[16 + 8 * k..24 + 8 * k].copy_from_slice(&v.to_le_bytes());
        }
        b[72..76].copy_from_slice(&self.status.to_le_bytes());
        let crc = crc32(&b[..76]);
        b[76..80].copy_from_slice(&crc.to_le_bytes());
        b
    }

    pub fn decode(b: &[u8]) -> Result<Self, FrameError> {
        let b = checked(b, SENSOR_FRAME_LEN, SENSOR_MAGIC, "FWS1")?;
        Ok(Self {
            seq: u32_at(b, 4),
            tick: u64_at(b, 8),
            time: f64_at(b, 16),
            phi: f64_at(b, 24),
            theta: f64_at(b, 32),
            psi: f64_at(b, 40),
            current: f64_at(b, 48),
            lift: f64_at(b, 56),
            torque: f64_at(b, 64),
            status: u32_at(b, 72),
        })
    }
}

/// CRC-32, IEEE 802.3 polynomial, reflected, as zlib's `crc32(0, ...)`.
pub fn crc32(b: &[u8]) -> u32 {
    crc32fast::hash(b)
}

/// Length, magic, then CRC (in that order, so each error names the first thing wrong).
fn checked<'a>(
    b: &'a [u8],
    len: usize,
    magic: [u8; 4],
    name: &'static str,
) -> Result<&'a [u8], FrameError> {
    if b.len() < len {
        return Err(FrameError::Short {
            len: b.len(),
            expected: len,
        });
    }
    if b.len() > len {
        return Err(FrameError::Long {
            len: b.len(),
            expected: len,
        });
    }
    if b[0..4] != magic {
        return Err(FrameError::Magic {
            found: [b[0], b[1], b[2], b[3]],
            expected: name,
        });
    }
    let stored = u32_at(b, len - 4);
    let computed = crc32(&b[..len - 4]);
    if stored != computed {
        return Err(FrameError::Crc { stored, computed });
    }
    Ok(b)
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_bits(u64_at(b, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_zlibs() {
        // zlib.crc32(b"123456789") == 0xCBF43926 (the CRC-32/ISO-HDLC check value).
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn frames_round_trip_and_lay_out_as_documented() {
        let d = DriveFrame {
            seq: 0xDEAD_BEEF,
            tick: 0x0102_0304_0506_0708,
            u0: -3.25,
            u1: 150.0,
            flags: FLAG_ENABLE | FLAG_RESTART,
        };
        let b = d.encode();
        assert_eq!(&b[0..4], b"FWD1");
        assert_eq!(&b[4..8], &[0xEF, 0xBE, 0xAD, 0xDE]);
        assert_eq!(b[8], 0x08);
        assert_eq!(&b[16..24], &(-3.25f64).to_le_bytes());
        assert_eq!(&b[32..36], &[3, 0, 0, 0]);
        assert_eq!(DriveFrame::decode(&b), Ok(d));
        let s = SensorFrame {
            seq: 7,
            tick: 42,
            time: 0.043,
            phi: 1.0,
            theta: -0.1,
            psi: 0.5,
            current: 0.25,
            lift: 1e-3,
            torque: -2e-3,
            status: STATUS_WRONG_TICK | STATUS_WATCHDOG,
        };
        let b = s.encode();
        assert_eq!(&b[0..4], b"FWS1");
        assert_eq!(&b[64..72], &(-2e-3f64).to_le_bytes());
        assert_eq!(&b[72..76], &[17, 0, 0, 0]);
        assert_eq!(SensorFrame::decode(&b), Ok(s));
    }

    #[test]
    fn every_malformed_kind_is_its_own_error() {
        let good = DriveFrame::default().encode();
        assert!(matches!(
            DriveFrame::decode(&good[..39]),
            Err(FrameError::Short { len: 39, .. })
        ));
        assert!(matches!(
            DriveFrame::decode(&[]),
            Err(FrameError::Short { len: 0, .. })
        ));
        let mut long = good.to_vec();
        long.push(0);
        assert!(matches!(
            DriveFrame::decode(&long),
            Err(FrameError::Long { len: 41, .. })
        ));
        let mut magic = good;
        magic[3] = b'2';
        assert!(matches!(
            DriveFrame::decode(&magic),
            Err(FrameError::Magic { .. })
        ));
        // A sensor frame is not a drive frame, whatever its length.
        assert!(DriveFrame::decode(&SensorFrame::default().encode()).is_err());
        for byte in 4..40 {
            let mut bad = good;
            bad[byte] ^= 0x10;
            assert!(
                matches!(DriveFrame::decode(&bad), Err(FrameError::Crc { .. })),
                "byte {byte}"
            );
        }
        // NaN and infinity decode: they are values, refused by the session, not by the codec.
        let nan = DriveFrame {
            u0: f64::NAN,
            ..Default::default()
        };
        assert!(DriveFrame::decode(&nan.encode()).unwrap().u0.is_nan());
    }
}
