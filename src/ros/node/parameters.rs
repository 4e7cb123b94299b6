//! The node's ROS parameters: ros2-client's validator and set action, which hand each change to
//! the [`Controller`] as a delta, and the parameter store kept equal to what the loop has in
//! force (a `WingCommand` changes the four coefficients; a change the loop refused, after it
//! raced another, is put back).

use super::wall_ns;
use crate::config::parameters;
use crate::msgs::convert;
use crate::msgs::sink::Fanout;
use crate::msgs::streams::Stream;
use crate::realtime::control::{Change, Controller, Rejection, Source};
use crate::ros::params::{from_ros, to_ros};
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
    pub sinks: Arc<Fanout>,
    /// Fully qualified node name (for the parameter events of the sinks).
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
        match self.controller.check_parameter(name, &from_ros(value)) {
            Ok(_) => Ok(()),
            Err(e) => {
                let reason = e.refusal();
                self.controller
                    .reject(0, Source::Parameter("parameter"), Rejection::Parameter(e));
                Err(reason)
            }
        }
    }

    /// The set action: the change to the loop (applied there to what is in force at its
    /// step), to the sinks as a parameter event in the order the loop receives it.
    pub fn apply(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        if self.idle() {
            return Ok(());
        }
        let v = from_ros(value);
        let setting = self
            .controller
            .check_parameter(name, &v)
            .map_err(|e| e.refusal())?;
        if !self.controller.submit(Change::Parameter(setting)).queued {
            return Err("control queue full: change not applied".into());
        }
        if self.sinks.wants(Stream::ParameterEvents) {
            let now = wall_ns();
            let ev = convert::parameter_event(now, &self.node_fqn, name, &v);
            self.sinks.record(Stream::ParameterEvents, &ev, now, now);
        }
        Ok(())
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
