//! Recordings for the MCAP reading tests, built with the project's own writer and typed
//! messages, with everything written kept for comparison.
#![allow(dead_code)]

pub mod hil_like;
pub mod node_like;

use flapwing::bag::qos::OfferedQos;
use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::msgs as m;
use std::collections::BTreeMap;
use std::io::Cursor;

/// 2023-11-14T22:13:20Z.
pub const T0: u64 = 1_700_000_000_000_000_000;
/// Messages on /flapwing/state (240 Hz over one second).
pub const STATES: usize = 241;
pub const DIAGNOSTICS: usize = 10;
pub const COMMANDS: usize = 3;

/// One written message.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    pub topic: &'static str,
    pub type_name: &'static str,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

pub struct Fixture {
    pub bytes: Vec<u8>,
    /// In the order written (= log-time order).
    pub written: Vec<Written>,
    pub states: Vec<m::WingState>,
    pub diagnostics: Vec<m::DiagnosticArray>,
    pub commands: Vec<m::WingCommand>,
    pub marker: m::Marker,
    pub metadata: BTreeMap<String, String>,
}

fn header(ns: u64, frame: &str) -> m::Header {
    m::Header {
        stamp: m::Time::from_nanos(ns as i64),
        frame_id: frame.into(),
    }
}

pub fn state(i: usize) -> m::WingState {
    let x = i as f64;
    m::WingState {
        header: header(T0 + i as u64, "flapwing/wing"),
        stroke: (x * 0.1).sin(),
        deviation: -x / 3.0,
        rotation: if i.is_multiple_of(7) {
            -0.0
        } else {
            1e-300 * x
        },
        stroke_rate: 1e300 / (x + 1.0),
        deviation_rate: f64::MIN_POSITIVE / 3.0,
        rotation_rate: 0.1 + x,
        angular_velocity: m::Vector3 {
            x: x * 1e-9,
            y: -x,
            z: std::f64::consts::PI,
        },
        stroke_cycle: (x / 240.0).fract(),
        wingbeat: i as u64 / 4,
        step: u64::MAX - i as u64,
    }
}

pub fn diagnostic(i: usize) -> m::DiagnosticArray {
    m::DiagnosticArray {
        header: header(T0 + i as u64, ""),
        status: (0..i % 3)
            .map(|k| m::DiagnosticStatus {
                level: k as u8,
                name: format!("flapwing: part {k}"),
                message: if k == 1 {
                    "a, \"quoted\"\nline".into()
                } else {
                    "ok".into()
                },
                hardware_id: "cpu".into(),
                values: (0..(i + k) % 4)
                    .map(|j| m::KeyValue {
                        key: format!("k{j}"),
                        value: format!("{}", i * 10 + j),
                    })
                    .collect(),
            })
            .collect(),
    }
}

pub fn marker() -> m::Marker {
    m::Marker {
        header: header(T0, "flapwing/body"),
        ns: "wing".into(),
        id: 1,
        marker_type: m::Marker::TRIANGLE_LIST,
        points: (0..4)
            .map(|k| m::Point {
                x: k as f64 * 0.001,
                y: 0.5,
                z: -(k as f64),
            })
            .collect(),
        color: m::ColorRGBA {
            r: 0.1,
            g: 0.7,
            b: 1.0 / 3.0,
            a: 1.0,
        },
        scale: m::Vector3 {
            x: 1.0,
            y: 1.0,
            z: 1.0,
        },
        ..Default::default()
    }
}

fn qos(reliable: bool, depth: u32, transient_local: bool) -> OfferedQos {
    OfferedQos {
        reliable,
        depth,
        transient_local,
    }
}

/// A recording of five topics over one second, a chunk closed every `flush_every` messages.
pub fn fixture(flush_every: usize) -> Fixture {
    let options = BagOptions {
        compression: Compression::Zstd,
        chunk_size: 64 << 20,
    };
    let mut w = BagWriter::new(Cursor::new(Vec::new()), options).expect("writer");
    let mut metadata = BTreeMap::new();
    metadata.insert("version".to_owned(), "0.1.0".to_owned());
    metadata.insert(
        "parameters".to_owned(),
        "flapwing:\n  ros__parameters:\n    k_phi: 33.92\n    k_theta: 1410.0\n".to_owned(),
    );
    w.write_metadata("flapwing", metadata.clone())
        .expect("metadata");
    let t_state = w
        .add_topic(
            "/flapwing/state",
            "flapwing_msgs/WingState",
            qos(false, 10, false),
        )
        .expect("topic");
    let t_diag = w
        .add_topic(
            "/diagnostics",
            "diagnostic_msgs/DiagnosticArray",
            qos(true, 10, false),
        )
        .expect("topic");
    let t_cmd = w
        .add_topic(
            "/flapwing/command",
            "flapwing_msgs/WingCommand",
            qos(true, 100, false),
        )
        .expect("topic");
    let t_marker = w
        .add_topic(
            "/flapwing/marker",
            "visualization_msgs/Marker",
            qos(true, 1, true),
        )
        .expect("topic");

    // (log time, topic index, message index), written in log-time order.
    let mut plan: Vec<(u64, usize, usize)> = Vec::new();
    for i in 0..STATES {
        plan.push((T0 + i as u64 * 1_000_000_000 / 240, 0, i));
    }
    for i in 0..DIAGNOSTICS {
        plan.push((T0 + 50_000_000 + i as u64 * 100_000_000, 1, i));
    }
    for i in 0..COMMANDS {
        plan.push((T0 + 333_333_333 * (i as u64 + 1) - 7, 2, i));
    }
    plan.push((T0 + 1, 3, 0));
    plan.sort();

    let states: Vec<m::WingState> = (0..STATES).map(state).collect();
    let diagnostics: Vec<m::DiagnosticArray> = (0..DIAGNOSTICS).map(diagnostic).collect();
    let commands: Vec<m::WingCommand> = (0..COMMANDS)
        .map(|i| m::WingCommand {
            header: header(T0, ""),
            k_phi: 30.0 + i as f64,
            k_theta: 1410.0,
            k_psi: 0.1 * i as f64,
            m_max: 21.0,
        })
        .collect();
    let marker = marker();
    let mut sequences = [0u32; 4];
    let mut written = Vec::new();
    for (k, (log, topic, i)) in plan.into_iter().enumerate() {
        let (id, name, ty, data) = match topic {
            0 => (
                t_state,
                "/flapwing/state",
                "flapwing_msgs/WingState",
                cdr_bytes(&states[i]),
            ),
            1 => (
                t_diag,
                "/diagnostics",
                "diagnostic_msgs/DiagnosticArray",
                cdr_bytes(&diagnostics[i]),
            ),
            2 => (
                t_cmd,
                "/flapwing/command",
                "flapwing_msgs/WingCommand",
                cdr_bytes(&commands[i]),
            ),
            _ => (
                t_marker,
                "/flapwing/marker",
                "visualization_msgs/Marker",
                cdr_bytes(&marker),
            ),
        };
        let data = data.expect("cdr");
        let publish = log - 1_000;
        w.write(id, log, publish, &data).expect("write");
        written.push(Written {
            topic: name,
            type_name: ty,
            sequence: sequences[topic],
            log_time: log,
            publish_time: publish,
            data,
        });
        sequences[topic] += 1;
        if (k + 1) % flush_every == 0 {
            w.flush().expect("flush");
        }
    }
    let (_, cursor) = w.finish().expect("finish");
    Fixture {
        bytes: cursor.into_inner(),
        written,
        states,
        diagnostics,
        commands,
        marker,
        metadata,
    }
}

/// RFC 4180 rows (quoted cells may hold commas, quotes and line breaks).
pub fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cell.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cell.push(c),
            (false, '"') => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut cell)),
            (false, '\n') => {
                row.push(std::mem::take(&mut cell));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => cell.push(c),
        }
    }
    rows
}
