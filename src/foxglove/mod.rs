//! A Foxglove WebSocket server (the `foxglove` SDK's, on tokio): the app connects to
//! `ws://127.0.0.1:8765` and sees the streams as the recordings hold them, with no ROS install.
//!
//! - [`channels`]: one channel per stream (topic, `ros2msg` schema text, `cdr` bytes); an
//!   unsubscribed channel encodes nothing;
//! - [`control`]: the listener traits a program implements to take parameters, published
//!   commands and service calls, and the status levels;
//! - [`server`]: start, stop, status messages, per-client statistics (a slow client's queue
//!   drops for that client only, counted);
//! - [`node_sink`]: the live node's streams served, as a sink of its fan-out
//!   ([`crate::msgs::sink`]);
//! - [`replay`]: a recording served with its timing (`flapwing replay --foxglove`);
//! - [`cpu`]: what the server costs (CPU of the process and of the server's thread).
//!
//! The live node's listeners (`flapwing node --foxglove`: its Parameters panel, client publish
//! and services through the node's one control path) are `src/app/foxglove.rs`.
//!
//! Clients: the server speaks `foxglove.sdk.v1` and `foxglove.sdk.v1.1` (what the Foxglove app
//! offers) and the protocol's former name `foxglove.websocket.v1` (what `@foxglove/ws-protocol`
//! clients and older viewers offer; vendor/README.md).

pub mod channels;
mod clients;
pub mod control;
pub mod cpu;
pub mod node_sink;
mod parameters;
pub mod replay;
pub mod server;

pub use channels::{Channel, ChannelSpec};
pub use clients::{ClientStats, ServerStats, decode_command};
pub use control::{
    CommandListener, Control, ParamValue, ParameterListener, Refusal, ServiceCall, ServiceListener,
    StatusLevel,
};
pub use node_sink::{LiveReport, NodeSink, SimClock};
pub use server::{DEFAULT_ADDR, FoxgloveServer, SERVER_THREAD, ServerConfig, parse_addr};

use thiserror::Error;

#[derive(Debug, Error)]
pub enum FoxgloveError {
    #[error("--foxglove {addr}: {reason}")]
    Address { addr: String, reason: String },
    #[error("cannot serve Foxglove on {addr}: {reason}")]
    Bind {
        addr: std::net::SocketAddr,
        reason: String,
    },
    #[error("Foxglove server runtime: {0}")]
    Runtime(#[source] std::io::Error),
    #[error("channel {topic}: {reason}")]
    Channel { topic: String, reason: String },
    #[error("channel {topic}: {source}")]
    Schema {
        topic: String,
        #[source]
        source: crate::bag::BagError,
    },
    #[error("recording: {0}")]
    Recording(#[source] crate::bag::playlist::PlaylistError),
}
