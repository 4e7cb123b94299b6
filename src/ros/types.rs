//! The project's messages ([`crate::msgs`]) as ros2-client messages: the marker impls, their
//! type names, and the std_srvs/Trigger service type.

use crate::msgs::{self as m, RosMessage};
use ros2_client::{Message, MessageTypeName, ServiceTypeName};

macro_rules! dds_messages {
    ($($t:ident),* $(,)?) => { $(impl Message for m::$t {})* };
}

dds_messages!(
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
    TriggerRequest,
    TriggerResponse,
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
);

/// The ROS type name of `M`.
pub fn type_name<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::TYPE)
}

/// The service type name of std_srvs/srv/Trigger.
pub fn trigger_type() -> ServiceTypeName {
    ServiceTypeName::new("std_srvs", "Trigger")
}
