//! The project's messages ([`crate::msgs`]) as ros2-client messages: the marker impls, their
//! type names, and the std_srvs/Trigger service type.

use crate::msgs::{self as m, RosMessage};
use ros2_client::{Message, MessageTypeName, ServiceTypeName};

macro_rules! dds_messages {
    ($($t:ident),* $(,)?) => { $(impl Message for m::$t {})* };
}

crate::for_each_message!(dds_messages);
dds_messages!(TriggerRequest, TriggerResponse);

/// The ROS type name of `M`.
pub fn type_name<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::TYPE)
}

/// The service type name of std_srvs/srv/Trigger.
pub fn trigger_type() -> ServiceTypeName {
    ServiceTypeName::new("std_srvs", "Trigger")
}
