//! The wing as a 3D scene (`foxglove_msgs/SceneUpdate`), pure: its planform as a triangle mesh
//! in the wing frame, the aerodynamic force as an arrow at its centre of pressure, and the path
//! of the wing tip over the last wingbeat in the body frame (the figure-of-eight). The node, the
//! Foxglove server and `simulate --mcap` publish or record what [`WingScene`] builds.
//!
//! The `foxglove_msgs` types it fills are [`crate::msgs::scene`].
//!
//! - [`geometry`]: planform mesh, wing-tip position, centre of pressure (numbers in, numbers out);
//! - [`wing`]: the scene of one sample;
//! - [`tap`]: the node's scenes, a few a second, from its published samples and wingbeats.

pub mod geometry;
pub mod tap;
pub mod wing;

pub use wing::WingScene;
