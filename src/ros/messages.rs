//! ROS 2 message types as Rust structs, field by field in the order and with the types of their
//! `.msg` definitions, for ros2-client's CDR (serde). `flapwing_msgs` mirrors `msg/msg/*.msg`
//! (the source of truth; `tests/ros_messages.rs` checks every `FIELDS` table against it); the
//! standard types mirror the ROS 2 Kilted definitions. Each struct carries `FIELDS`: its
//! (name, ROS type) list, as the `.msg` file writes it.

use ros2_client::{Message, MessageTypeName, ServiceTypeName};
use serde::{Deserialize, Serialize};

/// A message with a ROS type name and its field table.
pub trait RosMessage: Message {
    const PACKAGE: &'static str;
    const TYPE: &'static str;
    /// (field name, ROS type) in declaration order.
    const FIELDS: &'static [(&'static str, &'static str)];
    fn type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::TYPE)
    }
}

macro_rules! ros_message {
    ($t:ty, $pkg:literal, $name:literal, [$(($f:literal, $ty:literal)),* $(,)?]) => {
        impl Message for $t {}
        impl RosMessage for $t {
            const PACKAGE: &'static str = $pkg;
            const TYPE: &'static str = $name;
            const FIELDS: &'static [(&'static str, &'static str)] = &[$(($f, $ty)),*];
        }
    };
}
pub(crate) use ros_message;

// ---- builtin_interfaces, std_msgs, geometry_msgs ------------------------------------------

/// builtin_interfaces/Time.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}
ros_message!(
    Time,
    "builtin_interfaces",
    "Time",
    [("sec", "int32"), ("nanosec", "uint32")]
);

impl Time {
    /// From nanoseconds since the Unix epoch (clamped to the i32 seconds range).
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        let nanosec = ns.rem_euclid(1_000_000_000) as u32;
        Self {
            sec: sec.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32,
            nanosec,
        }
    }
}

/// builtin_interfaces/Duration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}
ros_message!(
    Duration,
    "builtin_interfaces",
    "Duration",
    [("sec", "int32"), ("nanosec", "uint32")]
);

/// std_msgs/Header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}
ros_message!(
    Header,
    "std_msgs",
    "Header",
    [("stamp", "builtin_interfaces/Time"), ("frame_id", "string")]
);

/// std_msgs/ColorRGBA.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}
ros_message!(
    ColorRGBA,
    "std_msgs",
    "ColorRGBA",
    [
        ("r", "float32"),
        ("g", "float32"),
        ("b", "float32"),
        ("a", "float32")
    ]
);

/// geometry_msgs/Vector3.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_message!(
    Vector3,
    "geometry_msgs",
    "Vector3",
    [("x", "float64"), ("y", "float64"), ("z", "float64")]
);

impl From<nalgebra::Vector3<f64>> for Vector3 {
    fn from(v: nalgebra::Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

/// geometry_msgs/Point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_message!(
    Point,
    "geometry_msgs",
    "Point",
    [("x", "float64"), ("y", "float64"), ("z", "float64")]
);

/// geometry_msgs/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}
ros_message!(
    Quaternion,
    "geometry_msgs",
    "Quaternion",
    [
        ("x", "float64"),
        ("y", "float64"),
        ("z", "float64"),
        ("w", "float64")
    ]
);

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// geometry_msgs/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}
ros_message!(
    Pose,
    "geometry_msgs",
    "Pose",
    [
        ("position", "geometry_msgs/Point"),
        ("orientation", "geometry_msgs/Quaternion")
    ]
);

/// geometry_msgs/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}
ros_message!(
    Transform,
    "geometry_msgs",
    "Transform",
    [
        ("translation", "geometry_msgs/Vector3"),
        ("rotation", "geometry_msgs/Quaternion")
    ]
);

/// geometry_msgs/TransformStamped.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}
ros_message!(
    TransformStamped,
    "geometry_msgs",
    "TransformStamped",
    [
        ("header", "std_msgs/Header"),
        ("child_frame_id", "string"),
        ("transform", "geometry_msgs/Transform")
    ]
);

/// tf2_msgs/TFMessage.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}
ros_message!(
    TFMessage,
    "tf2_msgs",
    "TFMessage",
    [("transforms", "geometry_msgs/TransformStamped[]")]
);

// ---- visualization_msgs/Marker (Kilted layout) --------------------------------------------

/// sensor_msgs/CompressedImage (a Marker field).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}
ros_message!(
    CompressedImage,
    "sensor_msgs",
    "CompressedImage",
    [
        ("header", "std_msgs/Header"),
        ("format", "string"),
        ("data", "uint8[]")
    ]
);

/// visualization_msgs/UVCoordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}
ros_message!(
    UVCoordinate,
    "visualization_msgs",
    "UVCoordinate",
    [("u", "float32"), ("v", "float32")]
);

/// visualization_msgs/MeshFile.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}
ros_message!(
    MeshFile,
    "visualization_msgs",
    "MeshFile",
    [("filename", "string"), ("data", "uint8[]")]
);

/// visualization_msgs/Marker.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    #[serde(rename = "type")]
    pub marker_type: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRGBA,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRGBA>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}
ros_message!(
    Marker,
    "visualization_msgs",
    "Marker",
    [
        ("header", "std_msgs/Header"),
        ("ns", "string"),
        ("id", "int32"),
        ("type", "int32"),
        ("action", "int32"),
        ("pose", "geometry_msgs/Pose"),
        ("scale", "geometry_msgs/Vector3"),
        ("color", "std_msgs/ColorRGBA"),
        ("lifetime", "builtin_interfaces/Duration"),
        ("frame_locked", "bool"),
        ("points", "geometry_msgs/Point[]"),
        ("colors", "std_msgs/ColorRGBA[]"),
        ("texture_resource", "string"),
        ("texture", "sensor_msgs/CompressedImage"),
        ("uv_coordinates", "UVCoordinate[]"),
        ("text", "string"),
        ("mesh_resource", "string"),
        ("mesh_file", "MeshFile"),
        ("mesh_use_embedded_materials", "bool"),
    ]
);

impl Marker {
    pub const LINE_STRIP: i32 = 4;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ADD: i32 = 0;
}

// ---- diagnostic_msgs ----------------------------------------------------------------------

/// diagnostic_msgs/KeyValue.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}
ros_message!(
    KeyValue,
    "diagnostic_msgs",
    "KeyValue",
    [("key", "string"), ("value", "string")]
);

/// diagnostic_msgs/DiagnosticStatus.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}
ros_message!(
    DiagnosticStatus,
    "diagnostic_msgs",
    "DiagnosticStatus",
    [
        ("level", "byte"),
        ("name", "string"),
        ("message", "string"),
        ("hardware_id", "string"),
        ("values", "KeyValue[]")
    ]
);

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
}

/// diagnostic_msgs/DiagnosticArray.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(
    DiagnosticArray,
    "diagnostic_msgs",
    "DiagnosticArray",
    [
        ("header", "std_msgs/Header"),
        ("status", "DiagnosticStatus[]")
    ]
);

// ---- std_srvs/Trigger ---------------------------------------------------------------------

/// std_srvs/srv/Trigger request: empty in the .srv; DDS needs one byte (`structure_needs_at_least_one_member`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TriggerRequest {
    pub structure_needs_at_least_one_member: u8,
}
impl Message for TriggerRequest {}

/// std_srvs/srv/Trigger response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}
impl Message for TriggerResponse {}

/// The service type name of std_srvs/srv/Trigger.
pub fn trigger_type() -> ServiceTypeName {
    ServiceTypeName::new("std_srvs", "Trigger")
}

// ---- flapwing_msgs ------------------------------------------------------------------------

/// flapwing_msgs/Coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Coefficients {
    pub k_phi: f64,
    pub k_theta: f64,
    pub k_psi: f64,
    pub m_max: f64,
}
ros_message!(
    Coefficients,
    "flapwing_msgs",
    "Coefficients",
    [
        ("k_phi", "float64"),
        ("k_theta", "float64"),
        ("k_psi", "float64"),
        ("m_max", "float64")
    ]
);

impl From<crate::model::Coefficients> for Coefficients {
    fn from(c: crate::model::Coefficients) -> Self {
        Self {
            k_phi: c.k_phi,
            k_theta: c.k_theta,
            k_psi: c.k_psi,
            m_max: c.m_max,
        }
    }
}

/// flapwing_msgs/FourierSeries.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FourierSeries {
    pub a0: f64,
    pub frequency: f64,
    pub amplitude: [f64; 3],
    pub phase: [f64; 3],
}
ros_message!(
    FourierSeries,
    "flapwing_msgs",
    "FourierSeries",
    [
        ("a0", "float64"),
        ("frequency", "float64"),
        ("amplitude", "float64[3]"),
        ("phase", "float64[3]")
    ]
);

impl From<crate::analysis::fourier::FourierSeries> for FourierSeries {
    fn from(f: crate::analysis::fourier::FourierSeries) -> Self {
        Self {
            a0: f.a0,
            frequency: f.frequency,
            amplitude: f.amplitude,
            phase: f.phase,
        }
    }
}

/// flapwing_msgs/WingState.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WingState {
    pub header: Header,
    pub stroke: f64,
    pub deviation: f64,
    pub rotation: f64,
    pub stroke_rate: f64,
    pub deviation_rate: f64,
    pub rotation_rate: f64,
    pub angular_velocity: Vector3,
    pub stroke_cycle: f64,
    pub wingbeat: u64,
    pub step: u64,
}
ros_message!(
    WingState,
    "flapwing_msgs",
    "WingState",
    [
        ("header", "std_msgs/Header"),
        ("stroke", "float64"),
        ("deviation", "float64"),
        ("rotation", "float64"),
        ("stroke_rate", "float64"),
        ("deviation_rate", "float64"),
        ("rotation_rate", "float64"),
        ("angular_velocity", "geometry_msgs/Vector3"),
        ("stroke_cycle", "float64"),
        ("wingbeat", "uint64"),
        ("step", "uint64"),
    ]
);

/// flapwing_msgs/WingAero.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WingAero {
    pub header: Header,
    pub force: Vector3,
    pub force_translational: Vector3,
    pub force_rotational: Vector3,
    pub moment: Vector3,
    pub angle_of_attack: f64,
    pub force_coefficient: f64,
}
ros_message!(
    WingAero,
    "flapwing_msgs",
    "WingAero",
    [
        ("header", "std_msgs/Header"),
        ("force", "geometry_msgs/Vector3"),
        ("force_translational", "geometry_msgs/Vector3"),
        ("force_rotational", "geometry_msgs/Vector3"),
        ("moment", "geometry_msgs/Vector3"),
        ("angle_of_attack", "float64"),
        ("force_coefficient", "float64"),
    ]
);

/// flapwing_msgs/WingPower.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WingPower {
    pub header: Header,
    pub input_torque: f64,
    pub input_power: f64,
    pub aerodynamic_power: f64,
    pub spring_power: f64,
    pub gravity_power: f64,
    pub power_loading: f64,
}
ros_message!(
    WingPower,
    "flapwing_msgs",
    "WingPower",
    [
        ("header", "std_msgs/Header"),
        ("input_torque", "float64"),
        ("input_power", "float64"),
        ("aerodynamic_power", "float64"),
        ("spring_power", "float64"),
        ("gravity_power", "float64"),
        ("power_loading", "float64"),
    ]
);

/// flapwing_msgs/WingbeatSummary.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WingbeatSummary {
    pub header: Header,
    pub wingbeat: u64,
    pub lift_to_weight: f64,
    pub power_loading: f64,
    pub stroke_max: f64,
    pub stroke_min: f64,
    pub deviation_max: f64,
    pub deviation_min: f64,
    pub rotation_max: f64,
    pub rotation_min: f64,
    pub stroke: FourierSeries,
    pub deviation: FourierSeries,
    pub rotation: FourierSeries,
    pub pattern: String,
    pub coefficients: Coefficients,
}
ros_message!(
    WingbeatSummary,
    "flapwing_msgs",
    "WingbeatSummary",
    [
        ("header", "std_msgs/Header"),
        ("wingbeat", "uint64"),
        ("lift_to_weight", "float64"),
        ("power_loading", "float64"),
        ("stroke_max", "float64"),
        ("stroke_min", "float64"),
        ("deviation_max", "float64"),
        ("deviation_min", "float64"),
        ("rotation_max", "float64"),
        ("rotation_min", "float64"),
        ("stroke", "FourierSeries"),
        ("deviation", "FourierSeries"),
        ("rotation", "FourierSeries"),
        ("pattern", "string"),
        ("coefficients", "Coefficients"),
    ]
);

/// flapwing_msgs/WingCommand.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WingCommand {
    pub header: Header,
    pub k_phi: f64,
    pub k_theta: f64,
    pub k_psi: f64,
    pub m_max: f64,
}
ros_message!(
    WingCommand,
    "flapwing_msgs",
    "WingCommand",
    [
        ("header", "std_msgs/Header"),
        ("k_phi", "float64"),
        ("k_theta", "float64"),
        ("k_psi", "float64"),
        ("m_max", "float64"),
    ]
);

impl WingCommand {
    pub fn coefficients(&self) -> crate::model::Coefficients {
        crate::model::Coefficients {
            k_phi: self.k_phi,
            k_theta: self.k_theta,
            k_psi: self.k_psi,
            m_max: self.m_max,
        }
    }
}

/// flapwing_msgs/CommandStatus.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CommandStatus {
    pub header: Header,
    pub accepted: bool,
    pub source: String,
    pub field: String,
    pub reason: String,
    pub applied_at_step: u64,
    pub coefficients: Coefficients,
}
ros_message!(
    CommandStatus,
    "flapwing_msgs",
    "CommandStatus",
    [
        ("header", "std_msgs/Header"),
        ("accepted", "bool"),
        ("source", "string"),
        ("field", "string"),
        ("reason", "string"),
        ("applied_at_step", "uint64"),
        ("coefficients", "Coefficients"),
    ]
);

// ---- rcl_interfaces (parameter changes, as recorded) ---------------------------------------

/// rcl_interfaces/ParameterValue (`type` is one of ParameterType's codes: 0 not set, 1 bool,
/// 2 integer, 3 double, 4 string, 5-9 byte/bool/integer/double/string arrays).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ParameterValue {
    #[serde(rename = "type")]
    pub value_type: u8,
    pub bool_value: bool,
    pub integer_value: i64,
    pub double_value: f64,
    pub string_value: String,
    pub byte_array_value: Vec<u8>,
    pub bool_array_value: Vec<bool>,
    pub integer_array_value: Vec<i64>,
    pub double_array_value: Vec<f64>,
    pub string_array_value: Vec<String>,
}
ros_message!(
    ParameterValue,
    "rcl_interfaces",
    "ParameterValue",
    [
        ("type", "uint8"),
        ("bool_value", "bool"),
        ("integer_value", "int64"),
        ("double_value", "float64"),
        ("string_value", "string"),
        ("byte_array_value", "byte[]"),
        ("bool_array_value", "bool[]"),
        ("integer_array_value", "int64[]"),
        ("double_array_value", "float64[]"),
        ("string_array_value", "string[]"),
    ]
);

/// rcl_interfaces/Parameter.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Parameter {
    pub name: String,
    pub value: ParameterValue,
}
ros_message!(
    Parameter,
    "rcl_interfaces",
    "Parameter",
    [("name", "string"), ("value", "ParameterValue")]
);

/// rcl_interfaces/ParameterEvent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ParameterEvent {
    pub stamp: Time,
    pub node: String,
    pub new_parameters: Vec<Parameter>,
    pub changed_parameters: Vec<Parameter>,
    pub deleted_parameters: Vec<Parameter>,
}
ros_message!(
    ParameterEvent,
    "rcl_interfaces",
    "ParameterEvent",
    [
        ("stamp", "builtin_interfaces/Time"),
        ("node", "string"),
        ("new_parameters", "Parameter[]"),
        ("changed_parameters", "Parameter[]"),
        ("deleted_parameters", "Parameter[]"),
    ]
);

/// The flapwing_msgs messages with their `.msg` file stems, for the drift test.
pub const FLAPWING_MESSAGES: &[(&str, &[(&str, &str)])] = &[
    ("Coefficients", Coefficients::FIELDS),
    ("CommandStatus", CommandStatus::FIELDS),
    ("FourierSeries", FourierSeries::FIELDS),
    ("WingAero", WingAero::FIELDS),
    ("WingCommand", WingCommand::FIELDS),
    ("WingPower", WingPower::FIELDS),
    ("WingState", WingState::FIELDS),
    ("WingbeatSummary", WingbeatSummary::FIELDS),
];
