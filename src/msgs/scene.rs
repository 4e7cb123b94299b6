//! `foxglove_msgs` types as Rust structs for CDR (serde), in the order and with the types of the
//! `.msg` texts the recordings embed (data/ros2msg/foxglove_msgs; `tests/scene.rs` checks every
//! `FIELDS` table against them). Foxglove's 3D panel reads `foxglove_msgs/msg/SceneUpdate`.

use super::{Duration, Point, Pose, RosMessage, Time, Vector3};
use serde::{Deserialize, Serialize};

ros_message! {
    /// foxglove_msgs/Color (0..1).
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Color in "foxglove_msgs" {
        r: f64 = "float64",
        g: f64 = "float64",
        b: f64 = "float64",
        a: f64 = "float64",
    }
}

ros_message! {
    /// foxglove_msgs/KeyValuePair.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct KeyValuePair in "foxglove_msgs" {
        key: String = "string",
        value: String = "string",
    }
}

ros_message! {
    /// foxglove_msgs/ArrowPrimitive: from `pose.position` along the pose's +x.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct ArrowPrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        shaft_length: f64 = "float64",
        shaft_diameter: f64 = "float64",
        head_length: f64 = "float64",
        head_diameter: f64 = "float64",
        color: Color = "foxglove_msgs/Color",
    }
}

ros_message! {
    /// foxglove_msgs/CubePrimitive (and SpherePrimitive: the same fields).
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct CubePrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        size: Vector3 = "geometry_msgs/Vector3",
        color: Color = "foxglove_msgs/Color",
    }
}

ros_message! {
    /// foxglove_msgs/SpherePrimitive.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct SpherePrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        size: Vector3 = "geometry_msgs/Vector3",
        color: Color = "foxglove_msgs/Color",
    }
}

ros_message! {
    /// foxglove_msgs/CylinderPrimitive.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct CylinderPrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        size: Vector3 = "geometry_msgs/Vector3",
        bottom_scale: f64 = "float64",
        top_scale: f64 = "float64",
        color: Color = "foxglove_msgs/Color",
    }
}

ros_message! {
    /// foxglove_msgs/LinePrimitive.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct LinePrimitive in "foxglove_msgs" {
        line_type as "type": u8 = "uint8",
        pose: Pose = "geometry_msgs/Pose",
        thickness: f64 = "float64",
        scale_invariant: bool = "bool",
        points: Vec<Point> = "geometry_msgs/Point[]",
        color: Color = "foxglove_msgs/Color",
        colors: Vec<Color> = "foxglove_msgs/Color[]",
        indices: Vec<u32> = "uint32[]",
    }
}

impl LinePrimitive {
    pub const LINE_STRIP: u8 = 0;
    pub const LINE_LOOP: u8 = 1;
    pub const LINE_LIST: u8 = 2;
}

ros_message! {
    /// foxglove_msgs/TriangleListPrimitive: `points` in triples.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TriangleListPrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        points: Vec<Point> = "geometry_msgs/Point[]",
        color: Color = "foxglove_msgs/Color",
        colors: Vec<Color> = "foxglove_msgs/Color[]",
        indices: Vec<u32> = "uint32[]",
    }
}

ros_message! {
    /// foxglove_msgs/TextPrimitive.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TextPrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        billboard: bool = "bool",
        font_size: f64 = "float64",
        scale_invariant: bool = "bool",
        color: Color = "foxglove_msgs/Color",
        text: String = "string",
    }
}

ros_message! {
    /// foxglove_msgs/ModelPrimitive.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct ModelPrimitive in "foxglove_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        scale: Vector3 = "geometry_msgs/Vector3",
        color: Color = "foxglove_msgs/Color",
        override_color: bool = "bool",
        url: String = "string",
        media_type: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}

ros_message! {
    /// foxglove_msgs/SceneEntity: primitives sharing a frame; replaces the entity of the same `id`.
    /// A zero `lifetime` keeps it until replaced or deleted; `frame_locked` makes it follow
    /// `frame_id` as it moves (else it stays where it was drawn in the fixed frame).
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct SceneEntity in "foxglove_msgs" {
        timestamp: Time = "builtin_interfaces/Time",
        frame_id: String = "string",
        id: String = "string",
        lifetime: Duration = "builtin_interfaces/Duration",
        frame_locked: bool = "bool",
        metadata: Vec<KeyValuePair> = "foxglove_msgs/KeyValuePair[]",
        arrows: Vec<ArrowPrimitive> = "foxglove_msgs/ArrowPrimitive[]",
        cubes: Vec<CubePrimitive> = "foxglove_msgs/CubePrimitive[]",
        spheres: Vec<SpherePrimitive> = "foxglove_msgs/SpherePrimitive[]",
        cylinders: Vec<CylinderPrimitive> = "foxglove_msgs/CylinderPrimitive[]",
        lines: Vec<LinePrimitive> = "foxglove_msgs/LinePrimitive[]",
        triangles: Vec<TriangleListPrimitive> = "foxglove_msgs/TriangleListPrimitive[]",
        texts: Vec<TextPrimitive> = "foxglove_msgs/TextPrimitive[]",
        models: Vec<ModelPrimitive> = "foxglove_msgs/ModelPrimitive[]",
    }
}

ros_message! {
    /// foxglove_msgs/SceneEntityDeletion.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct SceneEntityDeletion in "foxglove_msgs" {
        timestamp: Time = "builtin_interfaces/Time",
        deletion_type as "type": u8 = "uint8",
        id: String = "string",
    }
}

impl SceneEntityDeletion {
    pub const MATCHING_ID: u8 = 0;
    pub const ALL: u8 = 1;
}

ros_message! {
    /// foxglove_msgs/SceneUpdate.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct SceneUpdate in "foxglove_msgs" {
        deletions: Vec<SceneEntityDeletion> = "foxglove_msgs/SceneEntityDeletion[]",
        entities: Vec<SceneEntity> = "foxglove_msgs/SceneEntity[]",
    }
}
