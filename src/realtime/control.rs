//! The one way into the real-time loop: a [`Controller`] that every front end (ROS parameters,
//! `~/command`, the services, and whatever comes next: a Foxglove server, a HIL link) calls with
//! a [`Change`], and that answers with the loop's [`StatusEvent`] for it.
//!
//! The loop owns what is in force (the model, hence the coefficients and every parameter): each
//! change is a delta it applies, in arrival order, to what is in force at its step. The
//! controller keeps a mirror of it, updated from the loop's statuses in order
//! ([`Controller::settle`]), for validation up front and for what the node reports. A parameter
//! change must also fit the real-time [`budget`](super::budget) the loop measures.

use super::budget::{OverBudget, Pace};
use super::runtime::Telemetry;
use crate::config::parameters::{self, ParameterError, Setting};
use crate::model::{CoefficientBounds, CoefficientError, Coefficients, WingParameters};
use futures::channel::oneshot;
use rtrb::Producer;
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, mpsc};
use std::time::{SystemTime, UNIX_EPOCH};

/// A change a front end asks of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// The four coefficients (`~/command`), validated by the engine against its bounds.
    Command(Coefficients),
    /// One parameter, applied to the parameters in force.
    Parameter(Setting),
    Reset,
    Pause,
    Resume,
}

/// What the front end sends the loop: a change and its ticket (for the answer). `Copy`: the
/// ring's slots are preallocated, nothing is allocated or freed on the loop thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    pub ticket: u64,
    pub change: Change,
}

/// Where a status came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    Command,
    Parameter(&'static str),
    /// `~/reset`, `~/pause` or `~/resume` (the name).
    Service(&'static str),
    /// Not a control: the state diverged (this angle) and the wing was reset to rest.
    Divergence(&'static str),
    /// Not a control: a hardware-in-the-loop `event` (watchdog, resumed, stalled, restart,
    /// max_current) and what it means.
    Hil {
        event: &'static str,
        note: &'static str,
    },
}

impl Source {
    /// The `CommandStatus.source` value.
    pub fn name(self) -> &'static str {
        match self {
            Source::Command => "command",
            Source::Parameter(_) => "parameter",
            Source::Service(s) => s,
            Source::Divergence(_) => "divergence",
            Source::Hil { .. } => "hil",
        }
    }
}

/// Why a change was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    #[error(transparent)]
    Coefficient(#[from] CoefficientError),
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// More than the loop can integrate in real time.
    #[error(transparent)]
    Budget(#[from] OverBudget),
    /// The control ring was full: the change never reached the loop.
    #[error("control queue full: {0} not applied")]
    QueueFull(&'static str),
    /// Refused or cut by the hardware-in-the-loop rules (the reason).
    #[error("{0}")]
    Hil(&'static str),
}

/// The outcome of one change (or a divergence), as the loop or the controller reports it.
#[derive(Debug, Clone)]
pub struct StatusEvent {
    /// The change's ticket (0: not a change, a divergence).
    pub ticket: u64,
    pub stamp_ns: i64,
    pub source: Source,
    /// None: accepted.
    pub error: Option<Rejection>,
    /// Step at which it took effect (accepted) or was rejected.
    pub step: u64,
    /// Parameters in force afterwards (their coefficients included).
    pub params: WingParameters,
}

impl StatusEvent {
    pub fn coefficients(&self) -> Coefficients {
        self.params.coefficients
    }
    pub fn accepted(&self) -> bool {
        self.error.is_none()
    }
}

/// The answer to a [`Controller::submit`]: resolves with the change's status (a receiver that an
/// async task awaits or a thread blocks on).
pub type Pending = oneshot::Receiver<StatusEvent>;

/// What [`Controller::submit`] did with a change.
#[derive(Debug)]
pub struct Submitted {
    pub answer: Pending,
    /// False: the ring was full, the change was rejected (the answer says so).
    pub queued: bool,
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The loop's control handle, shared by every front end (`Sync`).
pub struct Controller {
    ring: Mutex<Producer<Control>>,
    next_ticket: AtomicU64,
    waiters: Mutex<HashMap<u64, oneshot::Sender<StatusEvent>>>,
    /// The parameters in force as the last settled status left them.
    in_force: Mutex<WingParameters>,
    /// Changes sent to the loop and not settled yet.
    in_flight: AtomicU64,
    /// The step the last settled status reported.
    last_step: AtomicU64,
    bounds: CoefficientBounds,
    /// What a change must fit in real time, against what the loop measured (`telemetry`).
    pace: Pace,
    telemetry: Arc<Telemetry>,
    /// Rejections decided here (never reached the loop), to whoever drains statuses.
    rejections: Mutex<mpsc::Sender<StatusEvent>>,
}

impl Controller {
    /// A controller for the loop fed by `ring`, whose parameters in force start as `initial`,
    /// at `pace`, whose step cost the loop measures into `telemetry`; returns it with the
    /// receiver of the rejections it decides itself.
    pub fn new(
        ring: Producer<Control>,
        initial: WingParameters,
        bounds: CoefficientBounds,
        pace: Pace,
        telemetry: Arc<Telemetry>,
    ) -> (Self, mpsc::Receiver<StatusEvent>) {
        let (tx, rx) = mpsc::channel();
        let c = Self {
            ring: Mutex::new(ring),
            next_ticket: AtomicU64::new(1),
            waiters: Mutex::new(HashMap::new()),
            in_force: Mutex::new(initial),
            in_flight: AtomicU64::new(0),
            last_step: AtomicU64::new(0),
            bounds,
            pace,
            telemetry,
            rejections: Mutex::new(tx),
        };
        (c, rx)
    }

    /// The parameters in force, as far as the settled statuses tell.
    pub fn in_force(&self) -> WingParameters {
        *lock(&self.in_force)
    }

    /// Changes sent and not settled yet (0: [`Self::in_force`] is what the loop has).
    pub fn in_flight(&self) -> u64 {
        self.in_flight.load(Ordering::Acquire)
    }

    /// Checks a parameter change against the parameters in force, and that the loop can
    /// integrate the result in real time at its last measured cost (the loop checks both again
    /// against what is in force at its step).
    pub fn check_parameter(
        &self,
        name: &str,
        value: &parameters::Value,
    ) -> Result<Setting, ParameterError> {
        let setting = parameters::setting(name, value)?;
        let mut next = self.in_force();
        setting.apply(&mut next);
        let model = parameters::build_model(&next, &self.bounds, name)?;
        self.pace
            .check(&model, self.telemetry.step_cost())
            .map_err(|e| ParameterError {
                name: setting.name().to_owned(),
                reason: e.to_string(),
            })?;
        Ok(setting)
    }

    /// Sends `change` to the loop. A change that cannot be sent (the ring full) is answered
    /// at once with a rejection, which is also published like any status.
    pub fn submit(&self, change: Change) -> Submitted {
        self.submit_noting(change, |_| {})
    }

    /// [`Self::submit`], with `note` called with the change's ticket before the change can
    /// reach the loop (so that what is noted is there before its status can be).
    pub fn submit_noting(&self, change: Change, note: impl FnOnce(u64)) -> Submitted {
        let (tx, rx) = oneshot::channel();
        let ticket = self.next_ticket.fetch_add(1, Ordering::Relaxed);
        note(ticket);
        lock(&self.waiters).insert(ticket, tx);
        let sent = {
            let mut ring = lock(&self.ring);
            self.in_flight.fetch_add(1, Ordering::AcqRel);
            let ok = ring.push(Control { ticket, change }).is_ok();
            if !ok {
                self.in_flight.fetch_sub(1, Ordering::AcqRel);
            }
            ok
        };
        if !sent {
            let what = match change {
                Change::Command(_) => "command",
                Change::Parameter(_) => "change",
                Change::Reset | Change::Pause | Change::Resume => "request",
            };
            self.reject(ticket, source_of(&change), Rejection::QueueFull(what));
        }
        Submitted {
            answer: rx,
            queued: sent,
        }
    }

    /// Reports a change refused before it reached the loop (e.g. a parameter that failed its
    /// check): its status goes out on `~/command_status` like the loop's.
    pub fn reject(&self, ticket: u64, source: Source, why: Rejection) {
        let ev = StatusEvent {
            ticket,
            stamp_ns: wall_ns(),
            source,
            error: Some(why),
            step: self.last_step.load(Ordering::Relaxed),
            params: self.in_force(),
        };
        let _ = lock(&self.rejections).send(ev);
    }

    /// Called, in order, with every status the loop reports, by whoever drains them: updates
    /// the mirror of what is in force and answers the change's caller.
    pub fn settle(&self, ev: &StatusEvent) {
        self.last_step.store(ev.step, Ordering::Relaxed);
        *lock(&self.in_force) = ev.params;
        if ev.ticket != 0 {
            self.in_flight.fetch_sub(1, Ordering::AcqRel);
            self.answer(ev);
        }
    }

    /// Called with every rejection of [`Self::reject`] (they change nothing in force).
    pub fn settle_rejection(&self, ev: &StatusEvent) {
        self.answer(ev);
    }

    fn answer(&self, ev: &StatusEvent) {
        if let Some(tx) = lock(&self.waiters).remove(&ev.ticket) {
            let _ = tx.send(ev.clone());
        }
    }
}

/// The status source of a change.
pub fn source_of(change: &Change) -> Source {
    match change {
        Change::Command(_) => Source::Command,
        Change::Parameter(s) => Source::Parameter(s.name()),
        Change::Reset => Source::Service("reset"),
        Change::Pause => Source::Service("pause"),
        Change::Resume => Source::Service("resume"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::parameters::Value;
    use crate::realtime::budget::StepCost;
    use crate::realtime::pacing::Rate;
    use rtrb::RingBuffer;

    /// A controller at `rate` whose loop measured 350 ns a step (2.86 million steps/s), and the
    /// ring's consumer end.
    fn controller(rate: Rate, measured: bool) -> (Controller, rtrb::Consumer<Control>) {
        let (tx, rx) = RingBuffer::new(8);
        let telemetry = Arc::new(Telemetry::default());
        if measured {
            telemetry.set_step_cost(StepCost {
                ns_per_step: 350.0,
                substeps: 1,
            });
        }
        let pace = Pace {
            rate,
            steps_per_beat: 120,
        };
        let (c, _rejections) = Controller::new(
            tx,
            WingParameters::default(),
            CoefficientBounds::default(),
            pace,
            telemetry,
        );
        (c, rx)
    }

    /// A gigahertz is refused by its range; a valid 1000 Hz at 50 times real time (6 million
    /// steps/s) by the budget, naming the parameter; free-running or not yet measured, there is
    /// no budget to keep.
    #[test]
    fn a_parameter_change_must_fit_the_budget() {
        let (c, mut ring) = controller(Rate::Factor(50.0), true);
        let e = c
            .check_parameter("flap_frequency", &Value::Double(1e9))
            .expect_err("1 GHz");
        assert!(
            e.reason
                .starts_with("flap_frequency = 1e9 Hz is outside its valid range [10, 1000] Hz"),
            "{e}"
        );
        let e = c
            .check_parameter("flap_frequency", &Value::Integer(1000))
            .expect_err("over budget");
        assert_eq!(e.name, "flap_frequency");
        assert!(
            e.reason.starts_with("needs 6e6 steps/s in real time"),
            "{}",
            e.reason
        );
        // R3 at 50 times real time: 1.44 million steps/s, just over the 1.43 million usable.
        assert!(c.check_parameter("k_psi", &Value::Integer(9)).is_err());
        assert!(ring.pop().is_err(), "a refused change is not sent");
        for (rate, measured) in [(Rate::Max, true), (Rate::Factor(50.0), false)] {
            let (c, _) = controller(rate, measured);
            let s = c
                .check_parameter("flap_frequency", &Value::Integer(1000))
                .expect("no budget to keep");
            assert_eq!(s.name(), "flap_frequency");
        }
        // At real time the same change fits, and an integer is taken as that double.
        let (c, _) = controller(Rate::Factor(1.0), true);
        let s = c
            .check_parameter("k_psi", &Value::Integer(9))
            .expect("k_psi = 9");
        let mut p = WingParameters::default();
        s.apply(&mut p);
        assert_eq!(p.coefficients.k_psi, 9.0);
    }
}
