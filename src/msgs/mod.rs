//! The message types the node publishes, receives and records, as Rust structs: field by field
//! in the order and with the types of their `.msg` definitions, for CDR (serde). Neither DDS nor
//! a file format: [`crate::ros`] sends them, [`crate::bag`] records them, [`convert`] makes them
//! from engine values, [`streams`] lists the topics that carry them, [`cdr`] encodes them,
//! [`sink`] fans the node's streams out to the recorder and other sinks, [`run_info`] names
//! and writes a recording's metadata records; [`scene`] holds the `foxglove_msgs` types of the
//! wing's 3D scene, as Foxglove's generator writes them (data/ros2msg/foxglove_msgs, made by
//! tests/foxglove/gen_foxglove_msgs.mjs).
//!
//! `flapwing_msgs` mirrors `msg/msg/*.msg` (the source of truth; `tests/ros_messages.rs` checks
//! every `FIELDS` table against it); the standard types mirror the ROS 2 Kilted definitions.
//! `ros_message!` writes each struct and its `FIELDS` table from one list.

pub mod cdr;
pub mod convert;
pub mod inbound;
pub mod run_info;
pub mod sink;
pub mod streams;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// A message with a ROS type name and its field table.
pub trait RosMessage: Serialize + DeserializeOwned + 'static {
    const PACKAGE: &'static str;
    const TYPE: &'static str;
    /// (field name, ROS type) in declaration order, as the `.msg` file writes them.
    const FIELDS: &'static [(&'static str, &'static str)];
}

/// A message struct and its [`RosMessage`] impl from one list: each field as
/// `name: RustType = "ros_type"`, or `name as "ros_name": ...` where the ROS name is a Rust
/// keyword (serde then uses the ROS name).
macro_rules! ros_message {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $pkg:literal {
            $( $field:ident $(as $ros:literal)? : $ty:ty = $rostype:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[serde(rename = $ros)])? pub $field: $ty, )*
        }
        impl RosMessage for $name {
            const PACKAGE: &'static str = $pkg;
            const TYPE: &'static str = stringify!($name);
            const FIELDS: &'static [(&'static str, &'static str)] =
                &[$( (ros_message!(@name $field $($ros)?), $rostype) ),*];
        }
    };
    (@name $field:ident) => { stringify!($field) };
    (@name $field:ident $ros:literal) => { $ros };
}

/// The one list of this module's message structs that travel on topics and in recordings
/// (the services' request and reply apart; the scene's types are in [`scene`]):
/// `for_each_message!(m)` expands to `m!(Time, Duration, ...)`, for code that needs an impl or
/// a table entry per type (the DDS marker impls, the property tests' table of every type).
#[macro_export]
macro_rules! for_each_message {
    ($m:ident) => {
        $m! {
            Time,
            Duration,
            Header,
            ColorRGBA,
            Vector3,
            Point,
            Quaternion,
            Pose,
            Transform,
            TransformStamped,
            TFMessage,
            CompressedImage,
            UVCoordinate,
            MeshFile,
            Marker,
            KeyValue,
            DiagnosticStatus,
            DiagnosticArray,
            Coefficients,
            FourierSeries,
            WingState,
            WingAero,
            WingPower,
            WingbeatSummary,
            WingCommand,
            CommandStatus,
            DriveSample,
            SensorFrame,
            Clock,
            ParameterValue,
            Parameter,
            ParameterEvent,
        }
    };
}

// After the macro, which it uses.
pub mod scene;

// ---- builtin_interfaces, std_msgs, geometry_msgs ------------------------------------------

ros_message! {
    /// builtin_interfaces/Time.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Time in "builtin_interfaces" {
        sec: i32 = "int32",
        nanosec: u32 = "uint32",
    }
}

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

ros_message! {
    /// builtin_interfaces/Duration.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Duration in "builtin_interfaces" {
        sec: i32 = "int32",
        nanosec: u32 = "uint32",
    }
}

ros_message! {
    /// std_msgs/Header.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Header in "std_msgs" {
        stamp: Time = "builtin_interfaces/Time",
        frame_id: String = "string",
    }
}

ros_message! {
    /// std_msgs/ColorRGBA.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct ColorRGBA in "std_msgs" {
        r: f32 = "float32",
        g: f32 = "float32",
        b: f32 = "float32",
        a: f32 = "float32",
    }
}

ros_message! {
    /// geometry_msgs/Vector3.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Vector3 in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
    }
}

impl From<nalgebra::Vector3<f64>> for Vector3 {
    fn from(v: nalgebra::Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

ros_message! {
    /// geometry_msgs/Point.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Point in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
    }
}

ros_message! {
    /// geometry_msgs/Quaternion.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
        w: f64 = "float64",
    }
}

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

ros_message! {
    /// geometry_msgs/Pose.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Pose in "geometry_msgs" {
        position: Point = "geometry_msgs/Point",
        orientation: Quaternion = "geometry_msgs/Quaternion",
    }
}

ros_message! {
    /// geometry_msgs/Transform.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Transform in "geometry_msgs" {
        translation: Vector3 = "geometry_msgs/Vector3",
        rotation: Quaternion = "geometry_msgs/Quaternion",
    }
}

ros_message! {
    /// geometry_msgs/TransformStamped.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TransformStamped in "geometry_msgs" {
        header: Header = "std_msgs/Header",
        child_frame_id: String = "string",
        transform: Transform = "geometry_msgs/Transform",
    }
}

ros_message! {
    /// rosgraph_msgs/Clock: the simulated time, on `/clock`.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Clock in "rosgraph_msgs" {
        clock: Time = "builtin_interfaces/Time",
    }
}

ros_message! {
    /// tf2_msgs/TFMessage.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TFMessage in "tf2_msgs" {
        transforms: Vec<TransformStamped> = "geometry_msgs/TransformStamped[]",
    }
}

// ---- visualization_msgs/Marker (Kilted layout) --------------------------------------------

ros_message! {
    /// sensor_msgs/CompressedImage (a Marker field).
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct CompressedImage in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        format: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}

ros_message! {
    /// visualization_msgs/UVCoordinate.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct UVCoordinate in "visualization_msgs" {
        u: f32 = "float32",
        v: f32 = "float32",
    }
}

ros_message! {
    /// visualization_msgs/MeshFile.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct MeshFile in "visualization_msgs" {
        filename: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}

ros_message! {
    /// visualization_msgs/Marker.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Marker in "visualization_msgs" {
        header: Header = "std_msgs/Header",
        ns: String = "string",
        id: i32 = "int32",
        marker_type as "type": i32 = "int32",
        action: i32 = "int32",
        pose: Pose = "geometry_msgs/Pose",
        scale: Vector3 = "geometry_msgs/Vector3",
        color: ColorRGBA = "std_msgs/ColorRGBA",
        lifetime: Duration = "builtin_interfaces/Duration",
        frame_locked: bool = "bool",
        points: Vec<Point> = "geometry_msgs/Point[]",
        colors: Vec<ColorRGBA> = "std_msgs/ColorRGBA[]",
        texture_resource: String = "string",
        texture: CompressedImage = "sensor_msgs/CompressedImage",
        uv_coordinates: Vec<UVCoordinate> = "UVCoordinate[]",
        text: String = "string",
        mesh_resource: String = "string",
        mesh_file: MeshFile = "MeshFile",
        mesh_use_embedded_materials: bool = "bool",
    }
}

impl Marker {
    pub const LINE_STRIP: i32 = 4;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ADD: i32 = 0;
}

// ---- diagnostic_msgs ----------------------------------------------------------------------

ros_message! {
    /// diagnostic_msgs/KeyValue.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct KeyValue in "diagnostic_msgs" {
        key: String = "string",
        value: String = "string",
    }
}

ros_message! {
    /// diagnostic_msgs/DiagnosticStatus.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct DiagnosticStatus in "diagnostic_msgs" {
        level: u8 = "byte",
        name: String = "string",
        message: String = "string",
        hardware_id: String = "string",
        values: Vec<KeyValue> = "KeyValue[]",
    }
}

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
}

ros_message! {
    /// diagnostic_msgs/DiagnosticArray.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct DiagnosticArray in "diagnostic_msgs" {
        header: Header = "std_msgs/Header",
        status: Vec<DiagnosticStatus> = "DiagnosticStatus[]",
    }
}

// ---- std_srvs/Trigger ---------------------------------------------------------------------

/// std_srvs/srv/Trigger request: empty in the .srv; DDS needs one byte (`structure_needs_at_least_one_member`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TriggerRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// std_srvs/srv/Trigger response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}

// ---- flapwing_msgs ------------------------------------------------------------------------

ros_message! {
    /// flapwing_msgs/Coefficients.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Coefficients in "flapwing_msgs" {
        k_phi: f64 = "float64",
        k_theta: f64 = "float64",
        k_psi: f64 = "float64",
        m_max: f64 = "float64",
    }
}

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

ros_message! {
    /// flapwing_msgs/FourierSeries.
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct FourierSeries in "flapwing_msgs" {
        a0: f64 = "float64",
        frequency: f64 = "float64",
        amplitude: [f64; 3] = "float64[3]",
        phase: [f64; 3] = "float64[3]",
    }
}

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

ros_message! {
    /// flapwing_msgs/WingState.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct WingState in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        stroke: f64 = "float64",
        deviation: f64 = "float64",
        rotation: f64 = "float64",
        stroke_rate: f64 = "float64",
        deviation_rate: f64 = "float64",
        rotation_rate: f64 = "float64",
        angular_velocity: Vector3 = "geometry_msgs/Vector3",
        stroke_cycle: f64 = "float64",
        wingbeat: u64 = "uint64",
        step: u64 = "uint64",
    }
}

ros_message! {
    /// flapwing_msgs/WingAero.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct WingAero in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        force: Vector3 = "geometry_msgs/Vector3",
        force_translational: Vector3 = "geometry_msgs/Vector3",
        force_rotational: Vector3 = "geometry_msgs/Vector3",
        moment: Vector3 = "geometry_msgs/Vector3",
        angle_of_attack: f64 = "float64",
        force_coefficient: f64 = "float64",
    }
}

ros_message! {
    /// flapwing_msgs/WingPower.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct WingPower in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        input_torque: f64 = "float64",
        input_power: f64 = "float64",
        aerodynamic_power: f64 = "float64",
        spring_power: f64 = "float64",
        gravity_power: f64 = "float64",
        power_loading: f64 = "float64",
    }
}

ros_message! {
    /// flapwing_msgs/WingbeatSummary.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct WingbeatSummary in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        wingbeat: u64 = "uint64",
        lift_to_weight: f64 = "float64",
        power_loading: f64 = "float64",
        stroke_max: f64 = "float64",
        stroke_min: f64 = "float64",
        deviation_max: f64 = "float64",
        deviation_min: f64 = "float64",
        rotation_max: f64 = "float64",
        rotation_min: f64 = "float64",
        stroke: FourierSeries = "FourierSeries",
        deviation: FourierSeries = "FourierSeries",
        rotation: FourierSeries = "FourierSeries",
        pattern: String = "string",
        coefficients: Coefficients = "Coefficients",
    }
}

ros_message! {
    /// flapwing_msgs/WingCommand.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct WingCommand in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        k_phi: f64 = "float64",
        k_theta: f64 = "float64",
        k_psi: f64 = "float64",
        m_max: f64 = "float64",
    }
}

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

ros_message! {
    /// flapwing_msgs/DriveSample: a HIL drive frame ([`crate::hil::DriveFrame`]).
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct DriveSample in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        seq: u32 = "uint32",
        tick: u64 = "uint64",
        u0: f64 = "float64",
        u1: f64 = "float64",
        flags: u32 = "uint32",
        arrival_step: u64 = "uint64",
        malformed: u8 = "uint8",
    }
}

ros_message! {
    /// flapwing_msgs/SensorFrame: a HIL sensor frame ([`crate::hil::SensorFrame`]).
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct SensorFrame in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        seq: u32 = "uint32",
        tick: u64 = "uint64",
        time: f64 = "float64",
        phi: f64 = "float64",
        theta: f64 = "float64",
        psi: f64 = "float64",
        current: f64 = "float64",
        lift: f64 = "float64",
        torque: f64 = "float64",
        status: u32 = "uint32",
    }
}

ros_message! {
    /// flapwing_msgs/CommandStatus.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct CommandStatus in "flapwing_msgs" {
        header: Header = "std_msgs/Header",
        accepted: bool = "bool",
        source: String = "string",
        field: String = "string",
        reason: String = "string",
        applied_at_step: u64 = "uint64",
        coefficients: Coefficients = "Coefficients",
    }
}

// ---- rcl_interfaces (parameter changes, as recorded) ---------------------------------------

ros_message! {
    /// rcl_interfaces/ParameterValue (`type` is one of ParameterType's codes: 0 not set, 1 bool,
    /// 2 integer, 3 double, 4 string, 5-9 byte/bool/integer/double/string arrays).
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct ParameterValue in "rcl_interfaces" {
        value_type as "type": u8 = "uint8",
        bool_value: bool = "bool",
        integer_value: i64 = "int64",
        double_value: f64 = "float64",
        string_value: String = "string",
        byte_array_value: Vec<u8> = "byte[]",
        bool_array_value: Vec<bool> = "bool[]",
        integer_array_value: Vec<i64> = "int64[]",
        double_array_value: Vec<f64> = "float64[]",
        string_array_value: Vec<String> = "string[]",
    }
}

ros_message! {
    /// rcl_interfaces/Parameter.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Parameter in "rcl_interfaces" {
        name: String = "string",
        value: ParameterValue = "ParameterValue",
    }
}

ros_message! {
    /// rcl_interfaces/ParameterEvent.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct ParameterEvent in "rcl_interfaces" {
        stamp: Time = "builtin_interfaces/Time",
        node: String = "string",
        new_parameters: Vec<Parameter> = "Parameter[]",
        changed_parameters: Vec<Parameter> = "Parameter[]",
        deleted_parameters: Vec<Parameter> = "Parameter[]",
    }
}

/// The flapwing_msgs messages with their `.msg` file stems, for the drift test.
pub const FLAPWING_MESSAGES: &[(&str, &[(&str, &str)])] = &[
    ("Coefficients", Coefficients::FIELDS),
    ("CommandStatus", CommandStatus::FIELDS),
    ("DriveSample", DriveSample::FIELDS),
    ("SensorFrame", SensorFrame::FIELDS),
    ("FourierSeries", FourierSeries::FIELDS),
    ("WingAero", WingAero::FIELDS),
    ("WingCommand", WingCommand::FIELDS),
    ("WingPower", WingPower::FIELDS),
    ("WingState", WingState::FIELDS),
    ("WingbeatSummary", WingbeatSummary::FIELDS),
];
