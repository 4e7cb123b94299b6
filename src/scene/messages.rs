//! `foxglove_msgs` types as Rust structs for CDR (serde), in the order and with the types of the
//! `.msg` texts the recordings embed (data/ros2msg/foxglove_msgs; `tests/scene.rs` checks every
//! `FIELDS` table against them). Foxglove's 3D panel reads `foxglove_msgs/msg/SceneUpdate`.

use crate::ros::messages::{Duration, Point, Pose, RosMessage, Time, Vector3, ros_message};
use ros2_client::Message;
use serde::{Deserialize, Serialize};

/// foxglove_msgs/Color (0..1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}
ros_message!(
    Color,
    "foxglove_msgs",
    "Color",
    [
        ("r", "float64"),
        ("g", "float64"),
        ("b", "float64"),
        ("a", "float64")
    ]
);

/// foxglove_msgs/KeyValuePair.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}
ros_message!(
    KeyValuePair,
    "foxglove_msgs",
    "KeyValuePair",
    [("key", "string"), ("value", "string")]
);

/// foxglove_msgs/ArrowPrimitive: from `pose.position` along the pose's +x.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    pub pose: Pose,
    pub shaft_length: f64,
    pub shaft_diameter: f64,
    pub head_length: f64,
    pub head_diameter: f64,
    pub color: Color,
}
ros_message!(
    ArrowPrimitive,
    "foxglove_msgs",
    "ArrowPrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("shaft_length", "float64"),
        ("shaft_diameter", "float64"),
        ("head_length", "float64"),
        ("head_diameter", "float64"),
        ("color", "foxglove_msgs/Color")
    ]
);

/// foxglove_msgs/CubePrimitive (and SpherePrimitive: the same fields).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CubePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}
ros_message!(
    CubePrimitive,
    "foxglove_msgs",
    "CubePrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("size", "geometry_msgs/Vector3"),
        ("color", "foxglove_msgs/Color")
    ]
);

/// foxglove_msgs/SpherePrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}
ros_message!(
    SpherePrimitive,
    "foxglove_msgs",
    "SpherePrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("size", "geometry_msgs/Vector3"),
        ("color", "foxglove_msgs/Color")
    ]
);

/// foxglove_msgs/CylinderPrimitive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}
ros_message!(
    CylinderPrimitive,
    "foxglove_msgs",
    "CylinderPrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("size", "geometry_msgs/Vector3"),
        ("bottom_scale", "float64"),
        ("top_scale", "float64"),
        ("color", "foxglove_msgs/Color")
    ]
);

/// foxglove_msgs/LinePrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub line_type: u8,
    pub pose: Pose,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Point>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}
ros_message!(
    LinePrimitive,
    "foxglove_msgs",
    "LinePrimitive",
    [
        ("type", "uint8"),
        ("pose", "geometry_msgs/Pose"),
        ("thickness", "float64"),
        ("scale_invariant", "bool"),
        ("points", "geometry_msgs/Point[]"),
        ("color", "foxglove_msgs/Color"),
        ("colors", "foxglove_msgs/Color[]"),
        ("indices", "uint32[]")
    ]
);

impl LinePrimitive {
    pub const LINE_STRIP: u8 = 0;
    pub const LINE_LOOP: u8 = 1;
    pub const LINE_LIST: u8 = 2;
}

/// foxglove_msgs/TriangleListPrimitive: `points` in triples.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Point>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}
ros_message!(
    TriangleListPrimitive,
    "foxglove_msgs",
    "TriangleListPrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("points", "geometry_msgs/Point[]"),
        ("color", "foxglove_msgs/Color"),
        ("colors", "foxglove_msgs/Color[]"),
        ("indices", "uint32[]")
    ]
);

/// foxglove_msgs/TextPrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TextPrimitive {
    pub pose: Pose,
    pub billboard: bool,
    pub font_size: f64,
    pub scale_invariant: bool,
    pub color: Color,
    pub text: String,
}
ros_message!(
    TextPrimitive,
    "foxglove_msgs",
    "TextPrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("billboard", "bool"),
        ("font_size", "float64"),
        ("scale_invariant", "bool"),
        ("color", "foxglove_msgs/Color"),
        ("text", "string")
    ]
);

/// foxglove_msgs/ModelPrimitive.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelPrimitive {
    pub pose: Pose,
    pub scale: Vector3,
    pub color: Color,
    pub override_color: bool,
    pub url: String,
    pub media_type: String,
    pub data: Vec<u8>,
}
ros_message!(
    ModelPrimitive,
    "foxglove_msgs",
    "ModelPrimitive",
    [
        ("pose", "geometry_msgs/Pose"),
        ("scale", "geometry_msgs/Vector3"),
        ("color", "foxglove_msgs/Color"),
        ("override_color", "bool"),
        ("url", "string"),
        ("media_type", "string"),
        ("data", "uint8[]")
    ]
);

/// foxglove_msgs/SceneEntity: primitives sharing a frame; replaces the entity of the same `id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    /// Zero: until replaced or deleted.
    pub lifetime: Duration,
    /// Follows `frame_id` as it moves (true) or stays where it was drawn in the fixed frame.
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: Vec<ArrowPrimitive>,
    pub cubes: Vec<CubePrimitive>,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub texts: Vec<TextPrimitive>,
    pub models: Vec<ModelPrimitive>,
}
ros_message!(
    SceneEntity,
    "foxglove_msgs",
    "SceneEntity",
    [
        ("timestamp", "builtin_interfaces/Time"),
        ("frame_id", "string"),
        ("id", "string"),
        ("lifetime", "builtin_interfaces/Duration"),
        ("frame_locked", "bool"),
        ("metadata", "foxglove_msgs/KeyValuePair[]"),
        ("arrows", "foxglove_msgs/ArrowPrimitive[]"),
        ("cubes", "foxglove_msgs/CubePrimitive[]"),
        ("spheres", "foxglove_msgs/SpherePrimitive[]"),
        ("cylinders", "foxglove_msgs/CylinderPrimitive[]"),
        ("lines", "foxglove_msgs/LinePrimitive[]"),
        ("triangles", "foxglove_msgs/TriangleListPrimitive[]"),
        ("texts", "foxglove_msgs/TextPrimitive[]"),
        ("models", "foxglove_msgs/ModelPrimitive[]")
    ]
);

/// foxglove_msgs/SceneEntityDeletion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    #[serde(rename = "type")]
    pub deletion_type: u8,
    pub id: String,
}
ros_message!(
    SceneEntityDeletion,
    "foxglove_msgs",
    "SceneEntityDeletion",
    [
        ("timestamp", "builtin_interfaces/Time"),
        ("type", "uint8"),
        ("id", "string")
    ]
);

impl SceneEntityDeletion {
    pub const MATCHING_ID: u8 = 0;
    pub const ALL: u8 = 1;
}

/// foxglove_msgs/SceneUpdate.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}
ros_message!(
    SceneUpdate,
    "foxglove_msgs",
    "SceneUpdate",
    [
        ("deletions", "foxglove_msgs/SceneEntityDeletion[]"),
        ("entities", "foxglove_msgs/SceneEntity[]")
    ]
);
