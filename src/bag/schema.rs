//! The `.msg` text of every type the project records: `flapwing_msgs` from `msg/msg/` (the
//! source of truth), the standard types as ROS 2 Kilted ships them (`data/ros2msg/`, copied
//! from the Kilted packages, comments kept so schemas match what rosbag2 writes), and the
//! `foxglove_msgs` of the scene as Foxglove's generator writes them
//! (tests/foxglove/gen_foxglove_msgs.mjs).

use super::BagError;
use super::msgdef;

/// (`pkg/Type`, `.msg` text), sorted by name.
pub const DEFINITIONS: &[(&str, &str)] = &[
    (
        "builtin_interfaces/Duration",
        include_str!("../../data/ros2msg/builtin_interfaces/Duration.msg"),
    ),
    (
        "builtin_interfaces/Time",
        include_str!("../../data/ros2msg/builtin_interfaces/Time.msg"),
    ),
    (
        "diagnostic_msgs/DiagnosticArray",
        include_str!("../../data/ros2msg/diagnostic_msgs/DiagnosticArray.msg"),
    ),
    (
        "diagnostic_msgs/DiagnosticStatus",
        include_str!("../../data/ros2msg/diagnostic_msgs/DiagnosticStatus.msg"),
    ),
    (
        "diagnostic_msgs/KeyValue",
        include_str!("../../data/ros2msg/diagnostic_msgs/KeyValue.msg"),
    ),
    (
        "flapwing_msgs/Coefficients",
        include_str!("../../msg/msg/Coefficients.msg"),
    ),
    (
        "flapwing_msgs/CommandStatus",
        include_str!("../../msg/msg/CommandStatus.msg"),
    ),
    (
        "flapwing_msgs/DriveSample",
        include_str!("../../msg/msg/DriveSample.msg"),
    ),
    (
        "flapwing_msgs/FourierSeries",
        include_str!("../../msg/msg/FourierSeries.msg"),
    ),
    (
        "flapwing_msgs/SensorFrame",
        include_str!("../../msg/msg/SensorFrame.msg"),
    ),
    (
        "flapwing_msgs/WingAero",
        include_str!("../../msg/msg/WingAero.msg"),
    ),
    (
        "flapwing_msgs/WingCommand",
        include_str!("../../msg/msg/WingCommand.msg"),
    ),
    (
        "flapwing_msgs/WingPower",
        include_str!("../../msg/msg/WingPower.msg"),
    ),
    (
        "flapwing_msgs/WingState",
        include_str!("../../msg/msg/WingState.msg"),
    ),
    (
        "flapwing_msgs/WingbeatSummary",
        include_str!("../../msg/msg/WingbeatSummary.msg"),
    ),
    (
        "foxglove_msgs/ArrowPrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/ArrowPrimitive.msg"),
    ),
    (
        "foxglove_msgs/Color",
        include_str!("../../data/ros2msg/foxglove_msgs/Color.msg"),
    ),
    (
        "foxglove_msgs/CubePrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/CubePrimitive.msg"),
    ),
    (
        "foxglove_msgs/CylinderPrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/CylinderPrimitive.msg"),
    ),
    (
        "foxglove_msgs/KeyValuePair",
        include_str!("../../data/ros2msg/foxglove_msgs/KeyValuePair.msg"),
    ),
    (
        "foxglove_msgs/LinePrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/LinePrimitive.msg"),
    ),
    (
        "foxglove_msgs/ModelPrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/ModelPrimitive.msg"),
    ),
    (
        "foxglove_msgs/SceneEntity",
        include_str!("../../data/ros2msg/foxglove_msgs/SceneEntity.msg"),
    ),
    (
        "foxglove_msgs/SceneEntityDeletion",
        include_str!("../../data/ros2msg/foxglove_msgs/SceneEntityDeletion.msg"),
    ),
    (
        "foxglove_msgs/SceneUpdate",
        include_str!("../../data/ros2msg/foxglove_msgs/SceneUpdate.msg"),
    ),
    (
        "foxglove_msgs/SpherePrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/SpherePrimitive.msg"),
    ),
    (
        "foxglove_msgs/TextPrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/TextPrimitive.msg"),
    ),
    (
        "foxglove_msgs/TriangleListPrimitive",
        include_str!("../../data/ros2msg/foxglove_msgs/TriangleListPrimitive.msg"),
    ),
    (
        "geometry_msgs/Point",
        include_str!("../../data/ros2msg/geometry_msgs/Point.msg"),
    ),
    (
        "geometry_msgs/Pose",
        include_str!("../../data/ros2msg/geometry_msgs/Pose.msg"),
    ),
    (
        "geometry_msgs/Quaternion",
        include_str!("../../data/ros2msg/geometry_msgs/Quaternion.msg"),
    ),
    (
        "geometry_msgs/Transform",
        include_str!("../../data/ros2msg/geometry_msgs/Transform.msg"),
    ),
    (
        "geometry_msgs/TransformStamped",
        include_str!("../../data/ros2msg/geometry_msgs/TransformStamped.msg"),
    ),
    (
        "geometry_msgs/Vector3",
        include_str!("../../data/ros2msg/geometry_msgs/Vector3.msg"),
    ),
    (
        "rcl_interfaces/Parameter",
        include_str!("../../data/ros2msg/rcl_interfaces/Parameter.msg"),
    ),
    (
        "rcl_interfaces/ParameterEvent",
        include_str!("../../data/ros2msg/rcl_interfaces/ParameterEvent.msg"),
    ),
    (
        "rcl_interfaces/ParameterValue",
        include_str!("../../data/ros2msg/rcl_interfaces/ParameterValue.msg"),
    ),
    (
        "rosgraph_msgs/Clock",
        include_str!("../../data/ros2msg/rosgraph_msgs/Clock.msg"),
    ),
    (
        "sensor_msgs/CompressedImage",
        include_str!("../../data/ros2msg/sensor_msgs/CompressedImage.msg"),
    ),
    (
        "std_msgs/ColorRGBA",
        include_str!("../../data/ros2msg/std_msgs/ColorRGBA.msg"),
    ),
    (
        "std_msgs/Header",
        include_str!("../../data/ros2msg/std_msgs/Header.msg"),
    ),
    (
        "tf2_msgs/TFMessage",
        include_str!("../../data/ros2msg/tf2_msgs/TFMessage.msg"),
    ),
    (
        "visualization_msgs/Marker",
        include_str!("../../data/ros2msg/visualization_msgs/Marker.msg"),
    ),
    (
        "visualization_msgs/MeshFile",
        include_str!("../../data/ros2msg/visualization_msgs/MeshFile.msg"),
    ),
    (
        "visualization_msgs/UVCoordinate",
        include_str!("../../data/ros2msg/visualization_msgs/UVCoordinate.msg"),
    ),
];

/// The `.msg` text of `pkg/Type`, if the project knows it.
pub fn definition(type_name: &str) -> Option<&'static str> {
    DEFINITIONS
        .binary_search_by(|(n, _)| (*n).cmp(type_name))
        .ok()
        .map(|i| DEFINITIONS[i].1)
}

/// The `ros2msg` schema (root text and every dependency) of `pkg/Type`.
pub fn schema(type_name: &str) -> Result<String, BagError> {
    msgdef::build_schema(type_name, &definition)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_and_every_schema_builds() {
        assert!(DEFINITIONS.windows(2).all(|w| w[0].0 < w[1].0));
        for (name, _) in DEFINITIONS {
            let s = schema(name).expect(name);
            let defs = msgdef::parse_schema(name, &s).expect(name);
            assert_eq!(defs[0].name, *name);
        }
        let marker = schema("visualization_msgs/Marker").expect("marker");
        for dep in [
            "builtin_interfaces/Duration",
            "builtin_interfaces/Time",
            "geometry_msgs/Pose",
            "sensor_msgs/CompressedImage",
            "std_msgs/ColorRGBA",
            "visualization_msgs/MeshFile",
        ] {
            assert_eq!(
                marker.matches(&format!("\nMSG: {dep}\n")).count(),
                1,
                "{dep}"
            );
        }
    }
}
