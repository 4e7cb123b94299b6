//! `/rosout`: while a node runs, what the library logs (through `log`) under the `flapwing`
//! target is also published there, as ROS users expect. The binary's logger calls
//! [`forward`] for every record it prints.

use ros2_client::builtin_interfaces::Time;
use ros2_client::log::LogLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};
use std::sync::Mutex;

static SINK: Mutex<Option<NodeLoggingHandle>> = Mutex::new(None);

/// Publishes `record` on the running node's `/rosout`, if a node runs (records of other crates
/// are left out: DDS's own chatter, and ros2-client's echo of what it publishes).
pub fn forward(record: &log::Record) {
    if !record.target().starts_with("flapwing") {
        return;
    }
    let Ok(sink) = SINK.lock() else {
        return;
    };
    let Some(handle) = sink.as_ref() else {
        return;
    };
    let level = match record.level() {
        log::Level::Error => LogLevel::Error,
        log::Level::Warn => LogLevel::Warn,
        log::Level::Info => LogLevel::Info,
        log::Level::Debug | log::Level::Trace => LogLevel::Debug,
    };
    handle.rosout_raw(
        Time::now(),
        level,
        handle.base_name(),
        &record.args().to_string(),
        record.file().unwrap_or(""),
        record.module_path().unwrap_or(""),
        record.line().unwrap_or(0),
    );
}

/// Forwards to this node's `/rosout` until the guard is dropped.
pub(crate) struct Attached;

pub(crate) fn attach(handle: NodeLoggingHandle) -> Attached {
    if let Ok(mut sink) = SINK.lock() {
        *sink = Some(handle);
    }
    Attached
}

impl Drop for Attached {
    fn drop(&mut self) {
        if let Ok(mut sink) = SINK.lock() {
            *sink = None;
        }
    }
}
