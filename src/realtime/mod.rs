//! The real-time side of the wing, free of ROS: the fixed-step [`engine`] with its on-the-fly
//! [`wingbeat`] summaries and its [`stepper`] (RK4 split at the lift switch, with substeps for
//! stiff springs and the wing's repeated work taken out), the cubic [`hermite`] interpolant both
//! use inside a step, and the wall-clock [`pacing`] that the node's loop uses.

pub mod engine;
pub mod hermite;
pub mod pacing;
pub mod stepper;
pub mod wingbeat;

pub use engine::{DriveConfig, Engine, EngineConfig, Sample, StepEvent};
pub use wingbeat::{CompletedWingbeat, WingbeatSamples, WingbeatSummary, WingbeatTracker};
