//! The real-time side of the wing, free of ROS: the fixed-step [`engine`] with its on-the-fly
//! [`wingbeat`] summaries and its [`stepper`] (RK4 split at the lift switch, with substeps for
//! stiff springs and the wing's repeated work taken out), the cubic [`hermite`] interpolant both
//! use inside a step, the wall-clock [`pacing`], and the node's loop: its thread ([`runtime`]),
//! the ring of completed wingbeats it hands to the publisher ([`wingbeat_ring`]) under the
//! [`ceiling`] on summaries per second, the one way in for changes ([`control`]), the requests
//! every front end makes through it alike ([`requests`]), and the [`budget`] every change must
//! fit (what a case needs against what the loop measured it can do, first by [`calibration`]).

pub mod budget;
pub mod calibration;
pub mod ceiling;
pub mod control;
pub mod engine;
pub mod hermite;
pub mod pacing;
pub mod requests;
pub mod runtime;
pub mod stepper;
pub mod wingbeat;
pub mod wingbeat_ring;

pub use engine::{DriveConfig, Engine, EngineConfig, Sample, StepEvent};
pub use wingbeat::{CompletedWingbeat, WingbeatSamples, WingbeatSummary, WingbeatTracker};
