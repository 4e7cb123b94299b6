//! A rosbag2 bag folder's `metadata.yaml`, as `ros2 bag record -b/-d` leaves it beside its
//! split files, so that rosbag2's tools (`ros2 bag info`, `ros2 bag play`, the `rosbags`
//! library) open a split recording's folder as one bag. Format version 5 (Humble; later
//! distributions read it too). Pure: numbers in, text out.

use super::qos::OfferedQos;
use serde::Serialize;

/// One finished file of a split recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// File name, relative to the folder.
    pub path: String,
    /// Log times of its first and last message (None if it holds none).
    pub span: Option<(u64, u64)>,
    pub messages: u64,
    /// Messages per topic, in the order of [`TopicInfo`]s given to [`metadata_yaml`].
    pub per_topic: Vec<u64>,
}

/// A recorded topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    pub qos: OfferedQos,
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize)]
struct TopicMetadata {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    serialization_format: &'static str,
    offered_qos_profiles: String,
}

#[derive(Serialize)]
struct TopicWithCount {
    topic_metadata: TopicMetadata,
    message_count: u64,
}

#[derive(Serialize)]
struct FileInfo {
    path: String,
    starting_time: SinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}

#[derive(Serialize)]
struct Information {
    version: u32,
    storage_identifier: &'static str,
    duration: Nanoseconds,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount>,
    compression_format: &'static str,
    compression_mode: &'static str,
    relative_file_paths: Vec<String>,
    files: Vec<FileInfo>,
    custom_data: std::collections::BTreeMap<String, String>,
}

#[derive(Serialize)]
struct Document {
    rosbag2_bagfile_information: Information,
}

/// The `metadata.yaml` of a folder holding `parts`, in order.
pub fn metadata_yaml(topics: &[TopicInfo], parts: &[Part]) -> Result<String, serde_norway::Error> {
    let spans: Vec<(u64, u64)> = parts.iter().filter_map(|p| p.span).collect();
    let start = spans.iter().map(|s| s.0).min().unwrap_or(0);
    let end = spans.iter().map(|s| s.1).max().unwrap_or(start);
    let doc = Document {
        rosbag2_bagfile_information: Information {
            version: 5,
            storage_identifier: "mcap",
            duration: Nanoseconds {
                nanoseconds: end - start,
            },
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count: parts.iter().map(|p| p.messages).sum(),
            topics_with_message_count: topics
                .iter()
                .enumerate()
                .map(|(i, t)| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: t.name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr",
                        offered_qos_profiles: t.qos.to_yaml(),
                    },
                    message_count: parts.iter().filter_map(|p| p.per_topic.get(i)).sum(),
                })
                .collect(),
            compression_format: "",
            compression_mode: "",
            relative_file_paths: parts.iter().map(|p| p.path.clone()).collect(),
            files: parts
                .iter()
                .map(|p| {
                    let (a, b) = p.span.unwrap_or((0, 0));
                    FileInfo {
                        path: p.path.clone(),
                        starting_time: SinceEpoch {
                            nanoseconds_since_epoch: a,
                        },
                        duration: Nanoseconds { nanoseconds: b - a },
                        message_count: p.messages,
                    }
                })
                .collect(),
            custom_data: Default::default(),
        },
    };
    serde_norway::to_string(&doc)
}

/// The files a `metadata.yaml` lists, in order (its `relative_file_paths`).
pub fn relative_file_paths(yaml: &str) -> Result<Vec<String>, String> {
    let doc: serde_norway::Value = serde_norway::from_str(yaml).map_err(|e| e.to_string())?;
    let info = doc
        .get("rosbag2_bagfile_information")
        .ok_or("no rosbag2_bagfile_information")?;
    if let Some(s) = info.get("storage_identifier").and_then(|v| v.as_str())
        && s != "mcap"
    {
        return Err(format!("storage `{s}` is not mcap"));
    }
    let paths = info
        .get("relative_file_paths")
        .and_then(|v| v.as_sequence())
        .ok_or("no relative_file_paths")?;
    paths
        .iter()
        .map(|p| {
            p.as_str()
                .map(str::to_owned)
                .ok_or_else(|| "a relative file path is not text".to_owned())
        })
        .collect()
}

/// The total message count a `metadata.yaml` gives.
pub fn message_count(yaml: &str) -> Option<u64> {
    let doc: serde_norway::Value = serde_norway::from_str(yaml).ok()?;
    doc.get("rosbag2_bagfile_information")?
        .get("message_count")?
        .as_u64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yaml_lists_the_files_and_sums_the_counts() {
        let qos = OfferedQos {
            reliable: true,
            depth: 10,
            transient_local: false,
        };
        let topics = vec![
            TopicInfo {
                name: "/a".into(),
                type_name: "p/msg/A".into(),
                qos,
            },
            TopicInfo {
                name: "/b".into(),
                type_name: "p/msg/B".into(),
                qos,
            },
        ];
        let parts = vec![
            Part {
                path: "run_0.mcap".into(),
                span: Some((100, 200)),
                messages: 5,
                per_topic: vec![3, 2],
            },
            Part {
                path: "run_1.mcap".into(),
                span: Some((250, 400)),
                messages: 4,
                per_topic: vec![4, 0],
            },
        ];
        let y = metadata_yaml(&topics, &parts).expect("yaml");
        assert_eq!(
            relative_file_paths(&y).expect("paths"),
            ["run_0.mcap", "run_1.mcap"]
        );
        let v: serde_norway::Value = serde_norway::from_str(&y).expect("parse");
        let info = &v["rosbag2_bagfile_information"];
        assert_eq!(info["message_count"].as_u64(), Some(9));
        assert_eq!(info["duration"]["nanoseconds"].as_u64(), Some(300));
        assert_eq!(
            info["starting_time"]["nanoseconds_since_epoch"].as_u64(),
            Some(100)
        );
        let t = &info["topics_with_message_count"];
        assert_eq!(t[0]["message_count"].as_u64(), Some(7));
        assert_eq!(t[1]["topic_metadata"]["type"].as_str(), Some("p/msg/B"));
        assert_eq!(
            info["files"][1]["duration"]["nanoseconds"].as_u64(),
            Some(150)
        );
        assert_eq!(message_count(&y), Some(9));
        assert!(relative_file_paths("rosbag2_bagfile_information: {storage_identifier: sqlite3, relative_file_paths: []}").is_err());
    }
}
