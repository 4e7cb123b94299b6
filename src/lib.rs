//! flapwing: Yi Qin's (2014) three-degree-of-freedom flapping-wing oscillation system.
//!
//! The crate is a pipeline with thin shells around it:
//! - [`model`]: the physics of thesis chapter 2 (pure);
//! - [`solver`]: the integrators (know only a state and its derivative);
//! - [`analysis`]: the protocol of §3.1 and the figures of a run (pure);
//! - [`config`]: parameter files (ROS 2 layout) and their validation;
//! - [`study`]: the parameter sweep and the optimisation (thesis §3.2, ch. 4);
//! - [`realtime`]: the fixed-step engine, its wingbeat summaries and the node's loop thread
//!   (no ROS, no I/O);
//! - [`msgs`]: the message types the node publishes and records, and their conversion from
//!   engine values (neither DDS nor a file format);
//! - [`scene`]: the wing as a 3D scene for Foxglove (pure);
//! - [`bag`]: MCAP recordings (files only);
//! - [`ros`]: the ROS 2 node and `replay` over DDS;
//! - [`foxglove`]: the Foxglove WebSocket server (no DDS, no files);
//! - [`ros`]: the ROS 2 node and a raw-CDR node over DDS (DDS only);
//! - [`heap`]: glibc's heap figures and trim (the node's memory over hours);
//! - [`hil`]: hardware in the loop: the frame codec, the lockstep and watchdog rules, the links;
//! - [`app`]: the node with its recording, and `replay`: `ros` and `bag` joined;
//! - [`plot`]: the figures (SVG/PNG);
//! - [`readable`]: numbers in messages, at most six significant digits;
//! - `cli` (binary only): the command-line shell, which prints what the library logs.

// Library code reports through `log`; only the binary prints.
#![cfg_attr(not(test), deny(clippy::print_stdout, clippy::print_stderr))]

pub mod analysis;
pub mod app;
pub mod bag;
pub mod config;
pub mod foxglove;
pub mod heap;
pub mod hil;
pub mod model;
pub mod msgs;
pub mod plot;
pub mod readable;
pub mod realtime;
pub mod ros;
pub mod scene;
pub mod solver;
pub mod study;
