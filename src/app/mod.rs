//! The assembly above both shells: [`crate::ros`] knows DDS, [`crate::bag`] knows files, neither
//! names the other (`scripts/check-layers.sh`); here they are joined.
//!
//! - [`node`]: `flapwing node`, the ROS node with its recording subscribed as a sink of its
//!   streams ([`crate::msgs::sink`]);
//! - [`foxglove`]: `node --foxglove`, the Foxglove server as another sink, its listeners on the
//!   node's control path;
//! - [`replay`]: `flapwing replay`, the records of a file ([`crate::bag::playlist`]) sent as raw
//!   CDR through a ROS node ([`crate::ros::raw`]) with their recorded timing.

pub mod foxglove;
pub mod node;
pub mod replay;

use thiserror::Error;

/// What can go wrong assembling or running the node or a replay.
#[derive(Debug, Error)]
pub enum AppError {
    #[error(transparent)]
    Ros(#[from] crate::ros::RosError),
    #[error(transparent)]
    Playlist(#[from] crate::bag::playlist::PlaylistError),
    #[error(transparent)]
    Parameter(#[from] crate::config::parameters::ParameterError),
}
