//! The HIL frames as the node's messages and back: `flapwing_msgs/DriveSample` (a frame
//! received, with when and at which step it arrived) and `flapwing_msgs/SensorFrame` (a frame
//! made), field for field, the numbers bit for bit.

use super::frame::{DriveFrame, SensorFrame};
use super::runtime::DriveRecord;
use crate::msgs::convert::header;
use crate::msgs::{self as m};

/// A drive frame received, as recorded (stamped with its arrival).
pub fn drive_sample(r: &DriveRecord) -> m::DriveSample {
    let f = &r.frame;
    m::DriveSample {
        header: header(r.arrival_ns, ""),
        seq: f.seq,
        tick: f.tick,
        u0: f.u0,
        u1: f.u1,
        flags: f.flags,
        arrival_step: r.step,
        malformed: r.malformed,
    }
}

/// What a recorded drive sample says arrived.
pub fn drive_record(s: &m::DriveSample) -> DriveRecord {
    let t = &s.header.stamp;
    DriveRecord {
        arrival_ns: i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec),
        step: s.arrival_step,
        frame: drive_frame(s),
        malformed: s.malformed,
    }
}

/// The drive frame a `~/drive` message carries (a micro-ROS board's).
pub fn drive_frame(s: &m::DriveSample) -> DriveFrame {
    DriveFrame {
        seq: s.seq,
        tick: s.tick,
        u0: s.u0,
        u1: s.u1,
        flags: s.flags,
    }
}

/// A sensor frame as the `~/sensors` message, in the wing's body frame `frame_id`.
pub fn sensor_msg(f: &SensorFrame, stamp_ns: i64, frame_id: &str) -> m::SensorFrame {
    m::SensorFrame {
        header: header(stamp_ns, frame_id),
        seq: f.seq,
        tick: f.tick,
        time: f.time,
        phi: f.phi,
        theta: f.theta,
        psi: f.psi,
        current: f.current,
        lift: f.lift,
        torque: f.torque,
        status: f.status,
    }
}

/// The sensor frame a `~/sensors` message carries.
pub fn sensor_frame(s: &m::SensorFrame) -> SensorFrame {
    SensorFrame {
        seq: s.seq,
        tick: s.tick,
        time: s.time,
        phi: s.phi,
        theta: s.theta,
        psi: s.psi,
        current: s.current,
        lift: s.lift,
        torque: s.torque,
        status: s.status,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_survive_the_messages_bit_for_bit() {
        let r = DriveRecord {
            arrival_ns: 1_765_000_000_123_456_789,
            step: 41,
            frame: DriveFrame {
                seq: 9,
                tick: 8,
                u0: f64::from_bits(0x7ff8_0000_0000_0001),
                u1: -0.0,
                flags: 3,
            },
            malformed: 0,
        };
        let back = drive_record(&drive_sample(&r));
        assert_eq!(back.frame.encode(), r.frame.encode());
        assert_eq!((back.arrival_ns, back.step), (r.arrival_ns, r.step));
        let s = SensorFrame {
            seq: 1,
            tick: 2,
            time: 3.0,
            phi: 0.1,
            theta: -0.2,
            psi: 0.3,
            current: 0.4,
            lift: 5e-3,
            torque: -6e-4,
            status: 17,
        };
        assert_eq!(sensor_frame(&sensor_msg(&s, 7, "x")).encode(), s.encode());
    }
}
