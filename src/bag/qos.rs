//! The QoS a recorded topic was offered with, as rosbag2 writes it in a channel's
//! `offered_qos_profiles` metadata: YAML, one list item per publisher, enums as integers
//! (Humble parses only integers), infinite durations as `9223372036 s 854775807 ns`.

pub use crate::msgs::streams::OfferedQos;
use serde::Serialize;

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
    /// Jazzy writes); None if the text says nothing usable. A depth of 0 (rosbag2 writes it with
    /// history "unknown" for what it saw on the wire) becomes 10, rclpy's default.
    pub fn from_yaml(text: &str) -> Option<Self> {
        let q = QosInfo::from_yaml(text)?;
        let reliable = match q.reliability.as_str() {
            "reliable" => true,
            "best_effort" => false,
            _ => return None,
        };
        Some(Self {
            reliable,
            depth: u32::try_from(q.depth).ok().filter(|d| *d > 0).unwrap_or(10),
            transient_local: q.durability == "transient_local",
        })
    }
}

/// The offered QoS of a topic's first recorded publisher, as words.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct QosInfo {
    /// Publishers listed in `offered_qos_profiles`.
    pub publishers: usize,
    /// `reliable`, `best_effort`, `system_default`, `unknown`.
    pub reliability: String,
    /// `keep_last`, `keep_all`, `system_default`, `unknown`.
    pub history: String,
    pub depth: u64,
    /// `transient_local`, `volatile`, `system_default`, `unknown`.
    pub durability: String,
}

impl QosInfo {
    /// Reads `offered_qos_profiles` (integers, or the names Jazzy and later write). rosbag2
    /// records history 3 (unknown) and depth 0 for what it saw on the wire, so the history is
    /// kept as written rather than assumed to be keep-last.
    pub fn from_yaml(text: &str) -> Option<Self> {
        let doc: serde_norway::Value = serde_norway::from_str(text).ok()?;
        let list = doc.as_sequence()?;
        let first = list.first()?;
        let word = |key: &str, names: [&str; 4]| -> String {
            match first.get(key) {
                Some(v) => match (v.as_u64(), v.as_str()) {
                    (Some(i), _) => names
                        .get(i as usize)
                        .map_or_else(|| format!("{key} {i}"), |n| (*n).to_owned()),
                    (None, Some(s)) => s.to_ascii_lowercase(),
                    _ => "unknown".into(),
                },
                None => "unknown".into(),
            }
        };
        Some(Self {
            publishers: list.len(),
            reliability: word(
                "reliability",
                ["system_default", "reliable", "best_effort", "unknown"],
            ),
            history: word(
                "history",
                ["system_default", "keep_last", "keep_all", "unknown"],
            ),
            depth: first.get("depth").and_then(|d| d.as_u64()).unwrap_or(0),
            durability: word(
                "durability",
                ["system_default", "transient_local", "volatile", "unknown"],
            ),
        })
    }

    /// `reliable, keep last 10, transient local` (and the publisher count if more than one).
    pub fn summary(&self) -> String {
        let history = match self.history.as_str() {
            "keep_last" => format!("keep last {}", self.depth),
            "keep_all" => "keep all".to_owned(),
            other => format!("history {}", other.replace('_', " ")),
        };
        let mut s = format!(
            "{}, {history}, {}",
            self.reliability.replace('_', " "),
            self.durability.replace('_', " ")
        );
        if self.publishers > 1 {
            s.push_str(&format!(" ({} publishers)", self.publishers));
        }
        s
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
