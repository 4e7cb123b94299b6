//! Hardware in the loop (issue 12 §2-3): a drive board talks to the wing over a link.
//!
//! - [`frame`]: the 40-byte drive frame and the 80-byte sensor frame, CRC-32 (sans-io);
//! - [`cobs`]: COBS framing with a zero delimiter for serial lines (sans-io);
//! - [`session`]: the lockstep, watchdog and limit rules as a state machine (pure);
//! - [`encoder`]: the stroke encoder a board reads: quantised, noisy, late (pure);
//! - [`rig`]: the engine behind the session and the encoder: the core a shell wires to a link;
//! - [`link`], [`udp`], [`serial`]: thin I/O (a `Link` trait, UDP, a tty), and a blocking
//!   lockstep loop for a plain thread; [`spec`]: the `--hil` link names;
//! - [`convert`]: the frames as the node's messages (`~/drive`, `~/sensors`) and back;
//! - [`ring`]: a link fed from another thread (the node's ROS link);
//! - [`runtime`]: the node's loop thread with a board in it (the link is its clock).
//!
//! docs/hil.md has the wire format, a C struct, the timing of both modes and how to connect a
//! board.

pub mod cobs;
pub mod convert;
pub mod encoder;
pub mod frame;
pub mod link;
pub mod rig;
pub mod ring;
pub mod runtime;
pub mod serial;
pub mod session;
pub mod spec;
pub mod udp;

pub use encoder::{Encoder, EncoderConfig};
pub use frame::{DriveFrame, FrameError, SensorFrame};
pub use link::{Incoming, Link, serve_lockstep};
pub use rig::{Handled, HilConfig, HilError, Rig};
pub use serial::SerialLink;
pub use session::{Counters, Mode, Notices, Session, SessionConfig};
pub use spec::LinkSpec;
pub use udp::UdpLink;
