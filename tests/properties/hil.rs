//! The HIL link's codec (`hil::frame`, `hil::cobs`): every drive and sensor frame comes back
//! from its bytes unchanged (floats by their bits, NaNs included), through COBS too; bytes of
//! any shape give an error or a frame, never a panic; and a single flipped bit is always caught
//! (by the magic or the CRC-32).

use flapwing::hil::cobs::{self, CobsError, Decoder, MAX_ENCODED};
use flapwing::hil::frame::{
    DRIVE_FRAME_LEN, DriveFrame, FrameError, SENSOR_FRAME_LEN, SensorFrame,
};
use proptest::collection::vec;
use proptest::prelude::*;

/// Any f64, by its bits: NaNs with payloads, infinities, subnormals, -0.
fn any_f64() -> impl Strategy<Value = f64> {
    any::<u64>().prop_map(f64::from_bits)
}

fn drive() -> impl Strategy<Value = DriveFrame> {
    (
        any::<u32>(),
        any::<u64>(),
        any_f64(),
        any_f64(),
        any::<u32>(),
    )
        .prop_map(|(seq, tick, u0, u1, flags)| DriveFrame {
            seq,
            tick,
            u0,
            u1,
            flags,
        })
}

fn sensor() -> impl Strategy<Value = SensorFrame> {
    (
        any::<u32>(),
        any::<u64>(),
        [any_f64(), any_f64(), any_f64(), any_f64()],
        [any_f64(), any_f64(), any_f64()],
        any::<u32>(),
    )
        .prop_map(|(seq, tick, a, b, status)| SensorFrame {
            seq,
            tick,
            time: a[0],
            phi: a[1],
            theta: a[2],
            psi: a[3],
            current: b[0],
            lift: b[1],
            torque: b[2],
            status,
        })
}

/// The frame's bytes again, so that NaNs compare by their bits.
fn same_drive(a: &DriveFrame, b: &DriveFrame) -> bool {
    a.encode() == b.encode()
}

fn same_sensor(a: &SensorFrame, b: &SensorFrame) -> bool {
    a.encode() == b.encode()
}

/// The frame through COBS and the stream decoder, with noise before it (a line joined mid-packet).
fn through_serial(noise: &[u8], frame: &[u8]) -> Vec<Result<Vec<u8>, CobsError>> {
    let mut enc = [0u8; MAX_ENCODED + 2];
    let n = cobs::encode(frame, &mut enc);
    let mut d = Decoder::default();
    let mut out = Vec::new();
    for &b in noise.iter().chain([0u8].iter()).chain(enc[..n].iter()) {
        if let Some(r) = d.push(b) {
            out.push(r.map(<[u8]>::to_vec));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn drive_frames_round_trip(f in drive()) {
        let b = f.encode();
        let back = DriveFrame::decode(&b).expect("a frame just encoded decodes");
        prop_assert!(same_drive(&f, &back), "{f:?} came back as {back:?}");
        prop_assert_eq!(f.u0.to_bits(), back.u0.to_bits());
    }

    #[test]
    fn sensor_frames_round_trip(f in sensor()) {
        let b = f.encode();
        let back = SensorFrame::decode(&b).expect("a frame just encoded decodes");
        prop_assert!(same_sensor(&f, &back), "{f:?} came back as {back:?}");
        prop_assert_eq!(f.lift.to_bits(), back.lift.to_bits());
    }

    #[test]
    fn frames_round_trip_through_cobs(f in drive(), s in sensor(), noise in vec(any::<u8>(), 0..200)) {
        let got = through_serial(&noise, &f.encode());
        let last = got.last().expect("the frame's delimiter ends a packet").clone();
        let back = DriveFrame::decode(&last.expect("the frame's packet decodes")).expect("and is a frame");
        prop_assert!(same_drive(&f, &back));
        let got = through_serial(&noise, &s.encode());
        let last = got.last().expect("the frame's delimiter ends a packet").clone();
        let back = SensorFrame::decode(&last.expect("the frame's packet decodes")).expect("and is a frame");
        prop_assert!(same_sensor(&s, &back));
    }

    #[test]
    fn cobs_round_trips_any_bytes(data in vec(any::<u8>(), 0..=SENSOR_FRAME_LEN + 40)) {
        let mut enc = [0u8; MAX_ENCODED + 2];
        let n = cobs::encode(&data, &mut enc);
        prop_assert!(n <= data.len() + data.len() / 254 + 2);
        prop_assert!(!enc[..n - 1].contains(&0));
        prop_assert_eq!(enc[n - 1], 0);
        let mut dec = [0u8; MAX_ENCODED];
        let m = cobs::decode(&enc[..n - 1], &mut dec).expect("an encoded packet decodes");
        prop_assert_eq!(&dec[..m], &data[..]);
    }

    /// Any packet, into a buffer of any size: decoded bytes or an error, never a write past it.
    #[test]
    fn cobs_decodes_any_bytes_or_refuses(packet in vec(any::<u8>(), 0..400), room in 0usize..300) {
        let mut out = vec![0u8; room];
        if let Ok(n) = cobs::decode(&packet, &mut out) {
            prop_assert!(n <= room && n <= packet.len());
        }
    }

    #[test]
    fn the_stream_decoder_takes_any_bytes(stream in vec(any::<u8>(), 0..1000)) {
        let mut d = Decoder::default();
        let mut packets = 0;
        for &b in &stream {
            if let Some(r) = d.push(b) {
                packets += 1;
                if let Ok(p) = r {
                    prop_assert!(p.len() <= MAX_ENCODED);
                    // Whatever a packet holds, the frame decoders answer (a frame or why not).
                    let _ = DriveFrame::decode(p);
                    let _ = SensorFrame::decode(p);
                }
            }
        }
        prop_assert!(packets <= stream.iter().filter(|&&b| b == 0).count());
    }

    #[test]
    fn any_bytes_give_a_frame_or_an_error(b in vec(any::<u8>(), 0..200)) {
        match DriveFrame::decode(&b) {
            Ok(f) => prop_assert_eq!(&f.encode()[..], &b[..]),
            Err(FrameError::Short { len, .. }) => prop_assert!(len < DRIVE_FRAME_LEN),
            Err(FrameError::Long { len, .. }) => prop_assert!(len > DRIVE_FRAME_LEN),
            Err(_) => prop_assert_eq!(b.len(), DRIVE_FRAME_LEN),
        }
        match SensorFrame::decode(&b) {
            Ok(f) => prop_assert_eq!(&f.encode()[..], &b[..]),
            Err(FrameError::Short { len, .. }) => prop_assert!(len < SENSOR_FRAME_LEN),
            Err(FrameError::Long { len, .. }) => prop_assert!(len > SENSOR_FRAME_LEN),
            Err(_) => prop_assert_eq!(b.len(), SENSOR_FRAME_LEN),
        }
    }

    #[test]
    fn one_flipped_bit_is_always_caught(f in drive(), s in sensor(), bit in 0usize..(SENSOR_FRAME_LEN * 8)) {
        let mut b = f.encode();
        let k = bit % (DRIVE_FRAME_LEN * 8);
        b[k / 8] ^= 1 << (k % 8);
        prop_assert!(DriveFrame::decode(&b).is_err(), "bit {k} flipped, still a frame");
        let mut b = s.encode();
        b[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(SensorFrame::decode(&b).is_err(), "bit {bit} flipped, still a frame");
    }
}
