//! The requests every front end makes of the loop the same way (the ROS services and parameters,
//! the Foxglove server's): reset, pause and resume awaited with a bound, and a parameter change
//! checked against what is in force before it is queued. A refusal is published as a
//! `CommandStatus` whoever asked.

use super::control::{Change, Controller, Rejection, Source, Submitted};
use super::runtime::Telemetry;
use crate::config::parameters::{ParameterError, Value};
use std::sync::atomic::Ordering;
use std::time::Duration;

/// The loop answers a change within a tick; this long is a loop that is not running.
pub const ANSWER_TIMEOUT: Duration = Duration::from_millis(500);

/// `~/reset`, `~/pause`, `~/resume`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    Reset,
    Pause,
    Resume,
}

impl Trigger {
    pub const ALL: [Trigger; 3] = [Trigger::Reset, Trigger::Pause, Trigger::Resume];

    pub fn name(self) -> &'static str {
        match self {
            Trigger::Reset => "reset",
            Trigger::Pause => "pause",
            Trigger::Resume => "resume",
        }
    }

    fn change(self) -> Change {
        match self {
            Trigger::Reset => Change::Reset,
            Trigger::Pause => Change::Pause,
            Trigger::Resume => Change::Resume,
        }
    }
}

/// Sends `kind` to the loop and awaits its answer: Ok with what was done and at which step, Err
/// with why not (as `std_srvs/Trigger` reports them).
pub async fn trigger(
    controller: &Controller,
    telemetry: &Telemetry,
    kind: Trigger,
) -> Result<String, String> {
    let paused = telemetry.paused.load(Ordering::Relaxed);
    match kind {
        Trigger::Pause if paused => return Err("already paused".into()),
        Trigger::Resume if !paused => return Err("not paused".into()),
        _ => {}
    }
    if !telemetry.running.load(Ordering::Relaxed) {
        return Err("the real-time loop is not running".into());
    }
    let Submitted { answer, queued } = controller.submit(kind.change());
    if !queued {
        return Err("control queue full".into());
    }
    let st = match tokio::time::timeout(ANSWER_TIMEOUT, answer).await {
        Ok(Ok(st)) => st,
        _ => return Err("the real-time loop did not answer within 500 ms".into()),
    };
    let what = match kind {
        Trigger::Reset => "reset to rest",
        Trigger::Pause => "paused",
        Trigger::Resume => "resumed",
    };
    Ok(format!("{what} at step {}", st.step))
}

/// Why a parameter change was not queued.
#[derive(Debug, Clone, PartialEq)]
pub enum SetRefused {
    /// It failed its check (already published as a CommandStatus).
    Invalid(ParameterError),
    /// The control queue was full (the loop's rejection is published).
    QueueFull,
}

impl std::fmt::Display for SetRefused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetRefused::Invalid(e) => f.write_str(&e.refusal()),
            SetRefused::QueueFull => f.write_str("control queue full: change not applied"),
        }
    }
}

/// A parameter change as the ROS validator and set action make it, in one call: checked
/// against what is in force (a refusal is published as a CommandStatus), then queued.
pub fn set_parameter(
    controller: &Controller,
    name: &str,
    value: &Value,
) -> Result<Submitted, SetRefused> {
    let setting = controller.check_parameter(name, value).map_err(|e| {
        controller.reject(
            0,
            Source::Parameter("parameter"),
            Rejection::Parameter(e.clone()),
        );
        SetRefused::Invalid(e)
    })?;
    let submitted = controller.submit(Change::Parameter(setting));
    if !submitted.queued {
        return Err(SetRefused::QueueFull);
    }
    Ok(submitted)
}
