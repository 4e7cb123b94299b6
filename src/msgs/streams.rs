//! The node's streams: every topic it publishes or receives, with its message type, topic name
//! and offered QoS. One list: the node's publishers and endpoint table, its recorder,
//! `simulate --mcap` and `replay` all derive from it (a new sink subscribes to the same list).

use serde::{Deserialize, Serialize};

/// The three QoS choices the project makes per endpoint (the rest are the ROS defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OfferedQos {
    pub reliable: bool,
    /// Keep-last depth.
    pub depth: u32,
    pub transient_local: bool,
}

/// What a topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    State,
    Aero,
    Power,
    Wingbeat,
    CommandStatus,
    Tf,
    Marker,
    Diagnostics,
    /// The wing as a `foxglove_msgs/SceneUpdate` ([`crate::scene`]).
    Scene,
    /// Received: `~/command`.
    Command,
    /// Received: accepted parameter changes, as `rcl_interfaces/ParameterEvent`.
    ParameterEvents,
    /// Received (hardware in the loop): every drive frame, on any link; `~/drive` in from a
    /// micro-ROS board.
    Drive,
    /// Hardware in the loop: every sensor frame made; `~/sensors` out to a micro-ROS board.
    Sensors,
    /// Hardware in the loop, lockstep: the simulated time, `/clock`.
    Clock,
}

pub const SENSOR_DATA: OfferedQos = OfferedQos {
    reliable: false,
    depth: 10,
    transient_local: false,
};
pub const LATCHED_EVENTS: OfferedQos = OfferedQos {
    reliable: true,
    depth: 100,
    transient_local: true,
};
/// Keep last 1000: a second of commands at 1 kHz waits in the reader while the node is not
/// scheduled (the soak saw stalls of half a second on a loaded machine); past the depth the
/// oldest would be lost unanswered, whereas a full control ring answers "queue full".
pub const COMMAND: OfferedQos = OfferedQos {
    reliable: true,
    depth: 1000,
    transient_local: false,
};
pub const TF: OfferedQos = OfferedQos {
    reliable: true,
    depth: 100,
    transient_local: false,
};
pub const MARKER: OfferedQos = OfferedQos {
    reliable: true,
    depth: 1,
    transient_local: true,
};
pub const DIAGNOSTICS: OfferedQos = OfferedQos {
    reliable: true,
    depth: 10,
    transient_local: false,
};
pub const SERVICES: OfferedQos = OfferedQos {
    reliable: true,
    depth: 10,
    transient_local: false,
};
/// A board's link over ROS (issue 12 §2): best effort, keep last 1.
pub const HIL_LINK: OfferedQos = OfferedQos {
    reliable: false,
    depth: 1,
    transient_local: false,
};
/// rclcpp's `ClockQoS` (best effort, keep last 1, volatile): what `use_sim_time` nodes ask.
pub const CLOCK: OfferedQos = OfferedQos {
    reliable: false,
    depth: 1,
    transient_local: false,
};
/// rclcpp's parameter-events QoS (reliable, keep last 1000, volatile).
pub const PARAMETER_EVENTS: OfferedQos = OfferedQos {
    reliable: true,
    depth: 1000,
    transient_local: false,
};

impl Stream {
    pub const ALL: [Stream; 14] = [
        Stream::State,
        Stream::Aero,
        Stream::Power,
        Stream::Wingbeat,
        Stream::CommandStatus,
        Stream::Tf,
        Stream::Marker,
        Stream::Diagnostics,
        Stream::Scene,
        Stream::Command,
        Stream::ParameterEvents,
        Stream::Drive,
        Stream::Sensors,
        Stream::Clock,
    ];

    /// True for the hardware-in-the-loop streams: a node has them only with `--hil`.
    pub fn hil(self) -> bool {
        matches!(self, Stream::Drive | Stream::Sensors | Stream::Clock)
    }

    /// The streams of a node (with the hardware-in-the-loop ones if `hil`), in [`Self::ALL`]
    /// order.
    pub fn of_node(hil: bool) -> impl Iterator<Item = Stream> {
        Self::ALL.into_iter().filter(move |s| hil || !s.hil())
    }

    /// Position in [`Stream::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// `pkg/Type`.
    pub fn type_name(self) -> &'static str {
        match self {
            Stream::State => "flapwing_msgs/WingState",
            Stream::Aero => "flapwing_msgs/WingAero",
            Stream::Power => "flapwing_msgs/WingPower",
            Stream::Wingbeat => "flapwing_msgs/WingbeatSummary",
            Stream::CommandStatus => "flapwing_msgs/CommandStatus",
            Stream::Tf => "tf2_msgs/TFMessage",
            Stream::Marker => "visualization_msgs/Marker",
            Stream::Diagnostics => "diagnostic_msgs/DiagnosticArray",
            Stream::Scene => "foxglove_msgs/SceneUpdate",
            Stream::Command => "flapwing_msgs/WingCommand",
            Stream::ParameterEvents => "rcl_interfaces/ParameterEvent",
            Stream::Drive => "flapwing_msgs/DriveSample",
            Stream::Sensors => "flapwing_msgs/SensorFrame",
            Stream::Clock => "rosgraph_msgs/Clock",
        }
    }

    pub fn qos(self) -> OfferedQos {
        match self {
            Stream::State | Stream::Aero | Stream::Power | Stream::Scene => SENSOR_DATA,
            Stream::Wingbeat | Stream::CommandStatus => LATCHED_EVENTS,
            Stream::Tf => TF,
            Stream::Marker => MARKER,
            Stream::Diagnostics => DIAGNOSTICS,
            Stream::Command => COMMAND,
            Stream::ParameterEvents => PARAMETER_EVENTS,
            Stream::Drive | Stream::Sensors => HIL_LINK,
            Stream::Clock => CLOCK,
        }
    }

    /// The topic name for a node whose private namespace is `private` (`/flapwing`).
    pub fn topic(self, private: &str) -> String {
        let base = match self {
            Stream::Tf => return "/tf".into(),
            Stream::Diagnostics => return "/diagnostics".into(),
            Stream::ParameterEvents => return "/parameter_events".into(),
            Stream::Clock => return "/clock".into(),
            Stream::State => "state",
            Stream::Aero => "aero",
            Stream::Power => "power",
            Stream::Wingbeat => "wingbeat",
            Stream::CommandStatus => "command_status",
            Stream::Marker => "marker",
            Stream::Scene => "scene",
            Stream::Command => "command",
            Stream::Drive => "drive",
            Stream::Sensors => "sensors",
        };
        format!("{private}/{base}")
    }

    /// False for what goes to recordings and Foxglove only (the scene, a Foxglove type).
    pub fn over_dds(self) -> bool {
        self != Stream::Scene
    }

    /// True for what the node receives rather than publishes.
    pub fn received(self) -> bool {
        matches!(
            self,
            Stream::Command | Stream::ParameterEvents | Stream::Drive
        )
    }

    /// The stream a topic of a node with private namespace `private` carries.
    pub fn from_topic(private: &str, topic: &str) -> Option<Stream> {
        Stream::ALL.into_iter().find(|s| s.topic(private) == topic)
    }

    /// The time a message of this stream is about (ns), read from its little-endian CDR: the
    /// stamp that leads it (its header's, a Clock's or a parameter event's), or the first
    /// transform's for /tf; None for the scene (a stamp per entity) or bytes too short.
    pub fn stamp_ns(self, cdr: &[u8]) -> Option<i64> {
        // After the 4-byte encapsulation header; a /tf message starts with its sequence length.
        let at = match self {
            Stream::Scene => return None,
            Stream::Tf => 8,
            _ => 4,
        };
        if cdr.get(..2) != Some(&[0, 1]) {
            return None;
        }
        let word = |i: usize| -> Option<[u8; 4]> { cdr.get(i..i + 4)?.try_into().ok() };
        if self == Stream::Tf && u32::from_le_bytes(word(4)?) == 0 {
            return None;
        }
        let sec = i32::from_le_bytes(word(at)?);
        let nanosec = u32::from_le_bytes(word(at + 4)?);
        Some(i64::from(sec) * 1_000_000_000 + i64::from(nanosec))
    }
}

#[cfg(test)]
mod tests {
    use super::Stream;
    use crate::msgs::{self as m, cdr};

    #[test]
    fn a_message_is_about_the_stamp_that_leads_it() {
        let ns = 4_569_000_123_i64;
        let header = m::Header {
            stamp: m::Time::from_nanos(ns),
            frame_id: "flapwing/body".into(),
        };
        let state = cdr::encode(&m::WingState {
            header: header.clone(),
            ..Default::default()
        })
        .expect("encodes");
        assert_eq!(Stream::State.stamp_ns(&state), Some(ns));
        let clock = cdr::encode(&m::Clock {
            clock: m::Time::from_nanos(ns),
        })
        .expect("encodes");
        assert_eq!(Stream::Clock.stamp_ns(&clock), Some(ns));
        let tf = |n: usize| {
            cdr::encode(&m::TFMessage {
                transforms: vec![
                    m::TransformStamped {
                        header: header.clone(),
                        ..Default::default()
                    };
                    n
                ],
            })
            .expect("encodes")
        };
        assert_eq!(Stream::Tf.stamp_ns(&tf(2)), Some(ns));
        assert_eq!(Stream::Tf.stamp_ns(&tf(0)), None);
        assert_eq!(Stream::Scene.stamp_ns(&state), None);
        assert_eq!(Stream::State.stamp_ns(&state[..7]), None);
        let mut big_endian = state.clone();
        big_endian[1] = 0;
        assert_eq!(Stream::State.stamp_ns(&big_endian), None);
    }
}
