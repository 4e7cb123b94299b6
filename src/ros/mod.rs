//! The ROS 2 node (`flapwing node`): the real-time loop ([`crate::realtime::runtime`]) on its own
//! thread, published over DDS with ros2-client. DDS only: no files (`scripts/check-layers.sh`
//! checks that nothing here names [`crate::bag`]); what the node publishes and receives also
//! goes to the sinks of [`crate::msgs::sink`], and [`crate::app`] joins the two.
//!
//! - [`types`]: the project's messages ([`crate::msgs`]) as ros2-client messages, their type names;
//! - [`qos`]: the QoS of every endpoint (from [`crate::msgs::streams`]);
//! - [`params`]: ros2-client's parameter values and descriptors from the project's own and back;
//! - [`node`]: the node itself (its tasks, publisher thread, parameters and services);
//! - [`raw`]: a node publishing raw CDR on any topic (what `replay` sends through);
//! - [`security`]: the SROS2 enclave from `--enclave` or the ROS_SECURITY_* variables;
//! - [`rosout`]: what the library logs, also on `/rosout` while a node runs;
//! - [`shutdown`]: SIGINT/SIGTERM to a flag.

pub mod node;
pub mod params;
pub mod qos;
pub mod raw;
pub mod rosout;
pub mod security;
pub mod shutdown;
pub mod types;

use thiserror::Error;

/// What can go wrong building or running the node.
#[derive(Debug, Error)]
pub enum RosError {
    #[error("invalid wing parameters: {0}")]
    Model(#[from] crate::model::ModelError),
    #[error("invalid coefficients: {0}")]
    Coefficient(#[from] crate::model::CoefficientError),
    /// The case is more than the real-time loop can integrate (the reason is the source).
    #[error("the real-time loop cannot keep up")]
    Budget(#[from] crate::realtime::budget::OverBudget),
    #[error(transparent)]
    Parameter(#[from] crate::config::parameters::ParameterError),
    #[error("invalid ROS name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("DDS: {what}")]
    Dds {
        what: &'static str,
        #[source]
        source: DdsError,
    },
    #[error(transparent)]
    Cdr(#[from] crate::msgs::cdr::CdrError),
    #[error("cannot start thread {0}")]
    Thread(String),
    /// What the caller's `before_publishing` could not set up (a sink); nothing had started.
    #[error("before publishing")]
    Setup(#[source] DdsError),
    #[error("actuator: {0}")]
    Actuator(#[from] crate::model::ActuatorError),
    #[error("hardware in the loop: {0}")]
    Hil(#[from] crate::hil::HilError),
    #[error("cannot open the hardware-in-the-loop link {link}")]
    Link {
        link: String,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Security(#[from] security::SecurityError),
    #[error("the hardware-in-the-loop link failed")]
    LinkFailed(#[source] std::io::Error),
}

/// An error of ros2-client or RustDDS, kept whole (their types differ per call).
pub type DdsError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// `RosError::Dds` for what failed, keeping the DDS error as the source.
pub fn dds<E: std::error::Error + Send + Sync + 'static>(
    what: &'static str,
) -> impl FnOnce(E) -> RosError {
    move |e| RosError::Dds {
        what,
        source: Box::new(e),
    }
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
