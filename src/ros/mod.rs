//! The ROS 2 node (`flapwing node`): the real-time [`crate::realtime::Engine`] on its own loop
//! thread, published over DDS with ros2-client.
//!
//! - [`messages`]: the message types, mirroring `msg/msg/*.msg` and the standard ones;
//! - [`qos`]: the QoS of every endpoint (a table);
//! - [`params`]: the node's parameters and their validation;
//! - [`runtime`]: the loop thread and its rings (no locks, no allocation, no I/O);
//! - [`wingbeat_ring`]: completed wingbeats from the loop to the publisher, which fits them;
//! - [`convert`]: engine values to messages;
//! - [`node`]: the ROS side (publishers, subscription, services, parameters) and its threads;
//! - [`replay`]: `flapwing replay`, a recording republished with its timing;
//! - [`shutdown`]: SIGINT/SIGTERM to a flag;
//! - [`tap`]: the node's recording tap and the metadata records of a recording;
//! - [`scene_tap`]: the wing's scene in the node's recordings.

pub mod convert;
pub mod messages;
pub mod node;
pub mod params;
pub mod qos;
pub mod replay;
pub mod runtime;
pub mod scene_tap;
pub mod shutdown;
pub mod tap;
pub mod wingbeat_ring;

use thiserror::Error;

/// What can go wrong building or running the node.
#[derive(Debug, Error)]
pub enum RosError {
    #[error("invalid wing parameters: {0}")]
    Model(#[from] crate::model::ModelError),
    #[error("invalid coefficients: {0}")]
    Coefficient(#[from] crate::model::CoefficientError),
    #[error("parameter {name}: {reason}")]
    Parameter { name: String, reason: String },
    #[error("invalid ROS name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("DDS: {0}")]
    Dds(String),
    #[error("cannot start thread {0}")]
    Thread(String),
}

/// "/a/b" → ("/a", "b"); "/b" → ("/", "b"): a fully qualified ROS name as namespace and base.
pub fn split_name(full: &str) -> (String, String) {
    match full.rfind('/') {
        Some(0) | None => ("/".into(), full.trim_start_matches('/').into()),
        Some(i) => (full[..i].into(), full[i + 1..].into()),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_split_into_namespace_and_base() {
        assert_eq!(
            super::split_name("/flapwing/state"),
            ("/flapwing".into(), "state".into())
        );
        assert_eq!(super::split_name("/tf"), ("/".into(), "tf".into()));
        assert_eq!(super::split_name("/a/b/c"), ("/a/b".into(), "c".into()));
    }
}
