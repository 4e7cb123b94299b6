//! The QoS a recorded topic was offered with, as rosbag2 writes it in a channel's
//! `offered_qos_profiles` metadata: YAML, one list item per publisher, enums as integers
//! (Humble parses only integers), infinite durations as `9223372036 s 854775807 ns`.

use serde::{Deserialize, Serialize};

/// The three QoS choices the project makes per endpoint (the rest are the ROS defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OfferedQos {
    pub reliable: bool,
    /// Keep-last depth.
    pub depth: u32,
    pub transient_local: bool,
}

impl OfferedQos {
    /// The `offered_qos_profiles` text of a topic with one publisher of this QoS (no trailing
    /// newline).
    pub fn to_yaml(&self) -> String {
        const INFINITE: &str = "    sec: 9223372036\n    nsec: 854775807";
        format!(
            "- history: 1\n  depth: {}\n  reliability: {}\n  durability: {}\n  deadline:\n{INFINITE}\n  lifespan:\n{INFINITE}\n  liveliness: 1\n  liveliness_lease_duration:\n{INFINITE}\n  avoid_ros_namespace_conventions: false",
            self.depth,
            if self.reliable { 1 } else { 2 },
            if self.transient_local { 1 } else { 2 },
        )
    }

    /// Reads back the first profile of an `offered_qos_profiles` text (integers or the names
    /// Jazzy writes); None if the text says nothing usable.
    pub fn from_yaml(text: &str) -> Option<Self> {
        let doc: serde_norway::Value = serde_norway::from_str(text).ok()?;
        let first = doc.as_sequence()?.first()?;
        let int_or_name = |key: &str, names: &[(&str, i64)]| -> Option<i64> {
            let v = first.get(key)?;
            if let Some(i) = v.as_i64() {
                return Some(i);
            }
            let s = v.as_str()?.to_ascii_lowercase();
            names.iter().find(|(n, _)| *n == s).map(|(_, i)| *i)
        };
        let reliability = int_or_name("reliability", &[("reliable", 1), ("best_effort", 2)])?;
        let durability =
            int_or_name("durability", &[("transient_local", 1), ("volatile", 2)]).unwrap_or(2);
        let depth = first.get("depth").and_then(|d| d.as_u64()).unwrap_or(10);
        Some(Self {
            reliable: reliability != 2,
            depth: u32::try_from(depth).unwrap_or(u32::MAX),
            transient_local: durability == 1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_round_trip_and_rosbag2_text() {
        let q = OfferedQos {
            reliable: false,
            depth: 10,
            transient_local: false,
        };
        let y = q.to_yaml();
        assert!(y.starts_with("- history: 1\n  depth: 10\n  reliability: 2\n  durability: 2\n"));
        assert!(!y.ends_with('\n'));
        assert_eq!(OfferedQos::from_yaml(&y), Some(q));
        let jazzy = "- history: keep_last\n  depth: 5\n  reliability: reliable\n  durability: transient_local\n";
        assert_eq!(
            OfferedQos::from_yaml(jazzy),
            Some(OfferedQos {
                reliable: true,
                depth: 5,
                transient_local: true
            })
        );
        assert_eq!(OfferedQos::from_yaml("not: a list"), None);
    }
}
