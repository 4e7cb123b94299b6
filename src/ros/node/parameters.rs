//! The node's ROS parameters: ros2-client's validator and set action, which hand each change to
//! the [`Controller`] as a delta (Foxglove's Parameters panel takes the same path:
//! [`ParamCallbacks::set`]), and the parameter store kept equal to what the loop has in force
//! (a `WingCommand` changes the four coefficients; a change the loop refused, after it raced
//! another, is put back).

use super::wall_ns;
use crate::config::parameters::{self, ParameterError};
use crate::msgs::convert;
use crate::msgs::streams::Stream;
use crate::realtime::control::{Change, Controller, Rejection, Source, Submitted};
use crate::ros::params::{from_ros, to_ros};
use crate::ros::tap::Tap;
use ros2_client::{Node, ParameterValue};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    /// Set while this thread writes what is in force into the parameter store: the store's
    /// validator and set action must then not act (the loop has it already).
    static SYNCING: Cell<bool> = const { Cell::new(false) };
}

/// State shared by the parameter callbacks.
pub(super) struct ParamCallbacks {
    pub controller: Arc<Controller>,
    /// False while ros2-client declares the parameters (it runs both callbacks on each).
    pub ready: AtomicBool,
    pub tap: Option<Tap>,
    /// Fully qualified node name (for recorded parameter events).
    pub node_fqn: String,
}

impl ParamCallbacks {
    fn idle(&self) -> bool {
        !self.ready.load(Ordering::Acquire) || SYNCING.with(|s| s.get())
    }

    /// The validator: the change checked against what is in force; a refusal is also
    /// published as a CommandStatus.
    pub fn validate(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        if self.idle() {
            return Ok(());
        }
        self.check(name, &from_ros(value))
            .map_err(|e| format!("{}: {}", e.name, e.reason))
    }

    /// The set action: the change to the loop (applied there to what is in force at its
    /// step), recorded as a parameter event in the order the loop receives it.
    pub fn apply(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        if self.idle() {
            return Ok(());
        }
        self.submit(name, &from_ros(value)).map(|_| ())
    }

    /// A change from another front end (Foxglove's Parameters panel): checked and refused as
    /// the validator does, then sent and recorded as the set action does. The answer resolves
    /// with the loop's status for it; Err is why not (the parameter's name left out).
    pub fn set(&self, name: &str, value: &parameters::Value) -> Result<Submitted, String> {
        self.check(name, value).map_err(|e| e.reason)?;
        self.submit(name, value)
    }

    /// The change checked against what is in force; a refusal is published as a CommandStatus.
    fn check(&self, name: &str, value: &parameters::Value) -> Result<(), ParameterError> {
        self.controller
            .check_parameter(name, value)
            .map(|_| ())
            .inspect_err(|e| {
                self.controller.reject(
                    0,
                    Source::Parameter("parameter"),
                    Rejection::Parameter(e.clone()),
                );
            })
    }

    fn submit(&self, name: &str, v: &parameters::Value) -> Result<Submitted, String> {
        let setting = self
            .controller
            .check_parameter(name, v)
            .map_err(|e| e.to_string())?;
        let submitted = self.controller.submit(Change::Parameter(setting));
        if !submitted.queued {
            return Err("control queue full: change not applied".into());
        }
        if let Some(tap) = &self.tap {
            let now = wall_ns();
            let ev = convert::parameter_event(now, &self.node_fqn, name, v);
            tap.record(Stream::ParameterEvents, &ev, now, now);
        }
        Ok(submitted)
    }
}

/// Writes into the node's parameter store every parameter that differs from what the loop has
/// in force, once no change is under way (one that is may not be in the store yet).
pub(super) fn sync_store(node: &Node, controller: &Controller) {
    if controller.in_flight() > 0 {
        return;
    }
    let in_force = controller.in_force();
    SYNCING.with(|s| s.set(true));
    for (name, v) in parameters::values(&in_force) {
        let want = to_ros(&v);
        if node.get_parameter(name).as_ref() != Some(&want)
            && let Err(e) = node.set_parameter(name, want)
        {
            log::warn!("parameter {name} not updated to the value in force: {e}");
        }
    }
    SYNCING.with(|s| s.set(false));
}
