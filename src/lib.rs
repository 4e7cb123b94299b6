//! flapwing: Yi Qin's (2014) three-degree-of-freedom flapping-wing oscillation system.
//!
//! The crate is a pipeline with thin shells around it:
//! - [`model`]: the physics of thesis chapter 2 (pure);
//! - [`solver`]: the integrators (know only a state and its derivative);
//! - [`analysis`]: the protocol of §3.1 and the figures of a run (pure);
//! - [`config`]: parameter files (ROS 2 layout) and their validation;
//! - [`study`]: the parameter sweep and the optimisation (thesis §3.2, ch. 4);
//! - [`scene`]: the wing as a 3D scene for Foxglove (pure); [`foxglove`]: its WebSocket server;
//! - `cli` (binary only): the command-line shell.

pub mod analysis;
pub mod bag;
pub mod config;
pub mod foxglove;
pub mod model;
pub mod plot;
pub mod realtime;
pub mod ros;
pub mod scene;
pub mod solver;
pub mod study;
