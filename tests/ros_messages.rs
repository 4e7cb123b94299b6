//! The Rust message structs of `flapwing::msgs` against the interface package: every
//! `.msg` file in msg/msg/ must list exactly the fields (names, ROS types, order) of its struct's
//! `FIELDS` table, and the CDR that ros2-client's serializer produces for a WingState must have
//! the layout rclpy produces (documented in tests/interop/test_msgs_roundtrip.py).

mod common;

use byteorder::LittleEndian;
use flapwing::msgs::{self as m, FLAPWING_MESSAGES, RosMessage};
use ros2_client::dds::rustdds::serialization::{from_bytes, to_vec};
use std::path::Path;

/// The fields of a .msg text: (name, type), comments and constants skipped.
fn msg_fields(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(ty), Some(name)) = (parts.next(), parts.next()) else {
            panic!("cannot parse .msg line `{line}`");
        };
        if name.contains('=') || parts.clone().next().is_some_and(|p| p.starts_with('=')) {
            continue; // a constant: TYPE NAME=VALUE
        }
        out.push((name.to_owned(), ty.to_owned()));
    }
    out
}

#[test]
fn msg_parser_skips_comments_and_constants() {
    let f =
        msg_fields("# c\nstring A=\"x # y\"\nstring B = \"z\"\nfloat64 a  # tail\nuint8[3] b\n");
    assert_eq!(
        f,
        vec![
            ("a".to_string(), "float64".to_string()),
            ("b".to_string(), "uint8[3]".to_string())
        ]
    );
}

#[test]
fn rust_messages_match_the_msg_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/msg");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("msg/msg")
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_suffix(".msg").map(str::to_owned)
        })
        .collect();
    files.sort();
    let mut ours: Vec<String> = FLAPWING_MESSAGES
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    ours.sort();
    assert_eq!(files, ours, "every .msg needs a Rust struct and vice versa");
    for (stem, fields) in FLAPWING_MESSAGES {
        let text = std::fs::read_to_string(dir.join(format!("{stem}.msg"))).expect("read .msg");
        let want = msg_fields(&text);
        let have: Vec<(String, String)> = fields
            .iter()
            .map(|(n, t)| (n.to_string(), t.to_string()))
            .collect();
        assert_eq!(
            have, want,
            "{stem}: Rust FIELDS differ from msg/msg/{stem}.msg"
        );
    }
}

/// Every stream's type name is its message's (the node derives its publishers from the list).
#[test]
fn streams_name_their_messages() {
    use flapwing::msgs::streams::Stream;
    fn name<M: RosMessage>() -> String {
        format!("{}/{}", M::PACKAGE, M::TYPE)
    }
    for (s, want) in [
        (Stream::State, name::<m::WingState>()),
        (Stream::Aero, name::<m::WingAero>()),
        (Stream::Power, name::<m::WingPower>()),
        (Stream::Wingbeat, name::<m::WingbeatSummary>()),
        (Stream::CommandStatus, name::<m::CommandStatus>()),
        (Stream::Tf, name::<m::TFMessage>()),
        (Stream::Marker, name::<m::Marker>()),
        (Stream::Diagnostics, name::<m::DiagnosticArray>()),
        (Stream::Command, name::<m::WingCommand>()),
        (Stream::ParameterEvents, name::<m::ParameterEvent>()),
    ] {
        assert_eq!(s.type_name(), want, "{s:?}");
    }
}

#[test]
fn type_names_are_the_dds_ones() {
    assert_eq!(
        flapwing::ros::types::type_name::<m::WingState>().dds_msg_type(),
        "flapwing_msgs::msg::dds_::WingState_"
    );
    assert_eq!(
        flapwing::ros::types::type_name::<m::TFMessage>().dds_msg_type(),
        "tf2_msgs::msg::dds_::TFMessage_"
    );
}

// The layout of tests/interop/test_msgs_roundtrip.py (LAYOUT_*).
const SEC: i32 = 1_234_567;
const NSEC: u32 = 890_123_456;
const FLOATS: [(&str, f64, usize); 10] = [
    ("stroke", 0.5, 28),
    ("deviation", -0.25, 36),
    ("rotation", 1.125, 44),
    ("stroke_rate", -100.0, 52),
    ("deviation_rate", 2.0e-3, 60),
    ("rotation_rate", 3.0e3, 68),
    ("angular_velocity.x", -1.0, 76),
    ("angular_velocity.y", 0.1, 84),
    ("angular_velocity.z", 7.0e-9, 92),
    ("stroke_cycle", 0.75, 100),
];
const WINGBEAT: u64 = 41;
const STEP: u64 = 0x0102030405060708;

fn layout_message() -> m::WingState {
    let v = |i: usize| FLOATS[i].1;
    m::WingState {
        header: m::Header {
            stamp: m::Time {
                sec: SEC,
                nanosec: NSEC,
            },
            frame_id: "right_wing".into(),
        },
        stroke: v(0),
        deviation: v(1),
        rotation: v(2),
        stroke_rate: v(3),
        deviation_rate: v(4),
        rotation_rate: v(5),
        angular_velocity: m::Vector3 {
            x: v(6),
            y: v(7),
            z: v(8),
        },
        stroke_cycle: v(9),
        wingbeat: WINGBEAT,
        step: STEP,
    }
}

/// What rclpy serialises, with the encapsulation header (CDR_LE, options 0) in front.
fn serialize<T: serde::Serialize>(msg: &T) -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend(to_vec::<T, LittleEndian>(msg).expect("CDR"));
    out
}

#[test]
fn wingstate_cdr_layout_matches_rclpy() {
    let data = serialize(&layout_message());
    assert_eq!(data.len(), 124);
    let u32_at = |o: usize| u32::from_le_bytes(data[o..o + 4].try_into().unwrap());
    assert_eq!(u32_at(4) as i32, SEC);
    assert_eq!(u32_at(8), NSEC);
    assert_eq!(u32_at(12), 11);
    assert_eq!(&data[16..27], b"right_wing\0");
    for (name, value, offset) in FLOATS {
        assert_eq!((offset - 4) % 8, 0, "{name}");
        let got = f64::from_le_bytes(data[offset..offset + 8].try_into().unwrap());
        assert_eq!(got.to_bits(), value.to_bits(), "{name} at {offset}");
    }
    let u64_at = |o: usize| u64::from_le_bytes(data[o..o + 8].try_into().unwrap());
    assert_eq!((u64_at(108), u64_at(116)), (WINGBEAT, STEP));
    // And back.
    let (back, _) = from_bytes::<m::WingState, LittleEndian>(&data[4..]).expect("decode");
    assert_eq!(back, layout_message());
}

#[test]
fn empty_service_request_is_one_byte() {
    let data = serialize(&m::TriggerRequest::default());
    assert_eq!(data.len(), 5);
}

#[test]
fn messages_round_trip_through_cdr() {
    let status = m::CommandStatus {
        header: m::Header::default(),
        accepted: false,
        source: "command".into(),
        field: "k_theta".into(),
        reason: "k_theta = -1 is negative".into(),
        applied_at_step: 1_000_001,
        coefficients: m::Coefficients {
            k_phi: 33.92,
            k_theta: 1410.0,
            k_psi: 8.0,
            m_max: 21.0,
        },
    };
    let data = serialize(&status);
    let (back, _) = from_bytes::<m::CommandStatus, LittleEndian>(&data[4..]).expect("decode");
    assert_eq!(back, status);
    let mk = m::Marker {
        points: vec![m::Point {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        }],
        ..Default::default()
    };
    let data = serialize(&mk);
    let (back, _) = from_bytes::<m::Marker, LittleEndian>(&data[4..]).expect("decode");
    assert_eq!(back, mk);
}

/// The standard types' field tables against the Kilted `.msg` texts the recordings embed
/// (data/ros2msg), parsed by the same parser as the schemas.
#[test]
fn standard_types_match_their_embedded_definitions() {
    use common::definitions::assert_matches_embedded_definition as check;
    use flapwing::bag::schema;
    check::<m::Time>();
    check::<m::Duration>();
    check::<m::Header>();
    check::<m::ColorRGBA>();
    check::<m::Vector3>();
    check::<m::Point>();
    check::<m::Quaternion>();
    check::<m::Pose>();
    check::<m::Transform>();
    check::<m::TransformStamped>();
    check::<m::TFMessage>();
    check::<m::CompressedImage>();
    check::<m::UVCoordinate>();
    check::<m::MeshFile>();
    check::<m::Marker>();
    check::<m::KeyValue>();
    check::<m::DiagnosticStatus>();
    check::<m::DiagnosticArray>();
    check::<m::ParameterValue>();
    check::<m::Parameter>();
    check::<m::ParameterEvent>();
    for (stem, _) in FLAPWING_MESSAGES {
        assert!(
            schema::definition(&format!("flapwing_msgs/{stem}")).is_some(),
            "{stem}"
        );
    }
}
