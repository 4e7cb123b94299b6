//! The node's real-time loop thread: it owns the [`Engine`] (and so everything in force), ticks
//! about every millisecond (`std::thread::sleep` to the next tick), applies the controls it finds
//! in its ring at the tick boundary, each as a delta to what is in force then
//! ([`control`](super::control)), runs the steps due ([`pacing::steps_due`], batch capped), and
//! pushes decimated samples, completed wingbeats (figures and samples: the publisher side fits
//! them, [`wingbeat_ring`](super::wingbeat_ring), at most
//! [`WINGBEATS_PER_SECOND`](super::ceiling::WINGBEATS_PER_SECOND) a second) and statuses into
//! preallocated rings, and times its own stepping ([`Telemetry::step_cost`]). It never blocks,
//! does no I/O, takes no lock and allocates nothing, except the message of a parameter change
//! the model itself rejects (the controller checks each change before it is sent, so only one
//! that raced another change gets that far): what does not fit in a ring is counted.

use super::budget::{self, StepCost, StepTimer};
use super::ceiling::EventCeiling;
use super::control::{Change, Control, Rejection, Source, StatusEvent};
use super::wingbeat::CompletedWingbeat;
use super::wingbeat_ring::{WingbeatReceiver, WingbeatSender, wingbeat_ring};
use crate::config::parameters::{self, ParameterError, Setting};
use crate::realtime::pacing::{self, LoopStats, Rate};
use crate::realtime::{Engine, Sample, StepEvent};
use rtrb::{Consumer, Producer, RingBuffer};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// A value with the wall-clock time (ns since the Unix epoch) at which the loop produced it.
#[derive(Debug, Clone, Copy)]
pub struct Stamped<T> {
    pub stamp_ns: i64,
    pub value: T,
}

fn f64_store(a: &AtomicU64, v: f64) {
    a.store(v.to_bits(), Ordering::Relaxed);
}
fn f64_load(a: &AtomicU64) -> f64 {
    f64::from_bits(a.load(Ordering::Relaxed))
}

/// Counters and figures the loop publishes for diagnostics and the exit summary (atomics only).
#[derive(Debug, Default)]
pub struct Telemetry {
    pub ticks: AtomicU64,
    pub overruns: AtomicU64,
    pub steps: AtomicU64,
    pub wingbeats: AtomicU64,
    /// Wingbeats completed over all resets.
    pub wingbeats_total: AtomicU64,
    pub divergences: AtomicU64,
    pub samples_dropped: AtomicU64,
    pub wingbeats_dropped: AtomicU64,
    /// Wingbeats not handed out: over the ceiling on summaries per second.
    pub wingbeats_thinned: AtomicU64,
    pub statuses_dropped: AtomicU64,
    /// Times the loop fell so far behind that it gave up the backlog.
    pub rebases: AtomicU64,
    /// Free-running ticks cut short because the publisher had not drained the rings yet.
    pub backpressure: AtomicU64,
    pub jitter_p50_us: AtomicU64,
    pub jitter_p99_us: AtomicU64,
    pub jitter_max_us: AtomicU64,
    /// Simulated seconds integrated so far.
    pub sim_seconds: AtomicU64,
    /// Wall ns per step the loop measured (f64 bits; 0: not yet), at `step_substeps` substeps.
    pub step_ns: AtomicU64,
    pub step_substeps: AtomicU64,
    pub paused: AtomicBool,
    pub running: AtomicBool,
}

impl Telemetry {
    pub fn jitter_us(&self) -> (f64, f64, f64) {
        (
            f64_load(&self.jitter_p50_us),
            f64_load(&self.jitter_p99_us),
            f64_load(&self.jitter_max_us),
        )
    }
    pub fn sim_seconds(&self) -> f64 {
        f64_load(&self.sim_seconds)
    }
    pub fn get(a: &AtomicU64) -> u64 {
        a.load(Ordering::Relaxed)
    }
    /// What a step costs the loop, as last measured (None: not yet).
    pub fn step_cost(&self) -> Option<StepCost> {
        let ns = f64_load(&self.step_ns);
        (ns > 0.0).then(|| StepCost {
            ns_per_step: ns,
            substeps: self.step_substeps.load(Ordering::Relaxed) as u32,
        })
    }
    /// What a loop other than [`Loop`] reports at the end of each of its ticks.
    pub fn set_progress(&self, steps: u64, sim_seconds: f64, stats: &LoopStats) {
        self.steps.store(steps, Ordering::Relaxed);
        self.overruns.store(stats.overruns, Ordering::Relaxed);
        f64_store(&self.sim_seconds, sim_seconds);
        f64_store(&self.jitter_max_us, stats.max_jitter_us);
    }
    /// The jitter percentiles of `stats` (a sort: every half second or so, and at the end).
    pub fn set_percentiles(&self, stats: &LoopStats) {
        f64_store(&self.jitter_p50_us, stats.percentile(0.5));
        f64_store(&self.jitter_p99_us, stats.percentile(0.99));
    }
    pub fn set_step_cost(&self, c: StepCost) {
        self.step_substeps
            .store(u64::from(c.substeps), Ordering::Relaxed);
        f64_store(&self.step_ns, c.ns_per_step);
    }
}

/// Pacing of the loop.
#[derive(Debug, Clone, Copy)]
pub struct LoopConfig {
    pub rate: Rate,
    /// Wall-clock publish rate of samples, Hz.
    pub publish_rate: f64,
    /// Nominal tick.
    pub tick: Duration,
}

impl LoopConfig {
    /// The node's tick, 1 ms.
    pub const TICK: Duration = Duration::from_millis(1);

    /// `rate` and `publish_rate` (Hz) at the node's tick.
    pub fn new(rate: Rate, publish_rate: f64) -> Self {
        Self {
            rate,
            publish_rate,
            tick: Self::TICK,
        }
    }
}

/// At most this many steps between two looks at the clock when free-running (`--rate max`).
const MAX_BATCH: usize = 32;

/// The free-running batch: the largest length up to [`MAX_BATCH`] that shares no factor with
/// `steps_per_beat`. Samples are taken at batch ends, so a common factor would leave them at a
/// few phases of the wingbeat only (32 steps at 120 per wingbeat: 15 of 120); co-prime, they
/// visit every step's phase.
fn free_running_batch(steps_per_beat: u32) -> usize {
    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    let n = steps_per_beat.max(1) as usize;
    (MAX_BATCH / 2..=MAX_BATCH)
        .rev()
        .find(|&b| gcd(b, n) == 1)
        .unwrap_or(MAX_BATCH - 1)
}

/// Ring capacities (allocated once, before the loop starts).
pub const CONTROL_RING: usize = 256;
pub const SAMPLE_RING: usize = 8192;
pub const WINGBEAT_RING: usize = 1024;
pub const STATUS_RING: usize = 1024;
/// Status slots no control may take: kept for the statuses the loop reports on its own
/// (divergences, hardware-in-the-loop events).
const STATUS_RESERVE: usize = MAX_BATCH;

/// The publisher side of the loop's rings.
pub struct LoopOutputs {
    pub samples: Consumer<Stamped<Sample>>,
    pub wingbeats: WingbeatReceiver,
    pub statuses: Consumer<StatusEvent>,
}

/// The loop's ends of its rings, its telemetry and its clock: what any loop over the engine
/// uses to take the controls and hand out what it made (the paced [`Loop`] here, the HIL loop
/// of `crate::hil::runtime`, which the link's frames pace).
pub struct Ports {
    controls: Consumer<Control>,
    samples: Producer<Stamped<Sample>>,
    wingbeats: WingbeatSender,
    statuses: Producer<StatusEvent>,
    telemetry: Arc<Telemetry>,
    /// The pace every change must fit ([`budget::check`]).
    rate: Rate,
    t0: Instant,
    t0_wall_ns: i64,
    /// Some: everything is stamped with this simulated time (ns) instead of the wall clock
    /// (hardware in the loop, in lockstep).
    sim_stamp_ns: Option<i64>,
    paused: bool,
    /// At most [`WINGBEATS_PER_SECOND`](crate::realtime::ceiling::WINGBEATS_PER_SECOND)
    /// wingbeats handed out per second of wall time.
    ceiling: EventCeiling,
}

/// What [`Ports::apply`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Applied {
    /// The pacing clock must start again from now (a reset, a new model, a resume).
    pub rebase: bool,
    /// A parameter was put in force (the step may have changed).
    pub parameter: bool,
}

impl Ports {
    /// The rings for `engine`'s loop, whose changes must fit `rate`; returns the loop's ends,
    /// the control producer and the publisher's ends.
    pub fn new(
        engine: &Engine,
        rate: Rate,
        telemetry: Arc<Telemetry>,
    ) -> (Self, Producer<Control>, LoopOutputs) {
        let (ctl_tx, ctl_rx) = RingBuffer::new(CONTROL_RING);
        let (s_tx, s_rx) = RingBuffer::new(SAMPLE_RING);
        let (w_tx, w_rx) = wingbeat_ring(
            WINGBEAT_RING,
            engine.config().steps_per_beat as usize + 2,
            engine.wingbeat_capacity() + MAX_BATCH,
        );
        let (st_tx, st_rx) = RingBuffer::new(STATUS_RING);
        let t0_wall_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos() as i64)
            .unwrap_or(0);
        let ports = Self {
            controls: ctl_rx,
            samples: s_tx,
            wingbeats: w_tx,
            statuses: st_tx,
            telemetry,
            rate,
            t0: Instant::now(),
            t0_wall_ns,
            sim_stamp_ns: None,
            paused: false,
            ceiling: EventCeiling::wingbeats(),
        };
        let outputs = LoopOutputs {
            samples: s_rx,
            wingbeats: w_rx,
            statuses: st_rx,
        };
        (ports, ctl_tx, outputs)
    }

    pub fn telemetry(&self) -> &Arc<Telemetry> {
        &self.telemetry
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    /// The wall clock, ns since the Unix epoch (the loop's statuses are stamped by it outside
    /// lockstep, so events ordered by it are in the loop's order).
    pub fn wall_ns(&self) -> i64 {
        self.t0_wall_ns + self.t0.elapsed().as_nanos() as i64
    }

    /// The stamp of what is made now: the wall clock, or the simulated time set by
    /// [`Self::set_sim_stamp`].
    pub fn stamp_ns(&self) -> i64 {
        self.sim_stamp_ns.unwrap_or_else(|| self.wall_ns())
    }

    /// Stamps everything from now on with simulated time `ns` (None: the wall clock again).
    pub fn set_sim_stamp(&mut self, ns: Option<i64>) {
        self.sim_stamp_ns = ns;
    }

    /// The next control waiting, if any and if its status has a slot: a change applied must
    /// never lose its status (a recording's rerun applies what the statuses say), so while the
    /// publisher is behind, controls wait in their ring and a full control ring refuses new
    /// ones with an answer ("queue full") instead.
    pub fn pop_control(&mut self) -> Option<Control> {
        if self.statuses.slots() <= STATUS_RESERVE {
            return None;
        }
        self.controls.pop().ok()
    }

    /// Reports a status of the loop (a change's outcome, a divergence, a HIL event).
    pub fn status(
        &mut self,
        engine: &Engine,
        ticket: u64,
        source: Source,
        error: Option<Rejection>,
        step: u64,
    ) {
        let ev = StatusEvent {
            ticket,
            stamp_ns: self.stamp_ns(),
            source,
            error,
            step,
            params: *engine.model().params(),
        };
        if self.statuses.push(ev).is_err() {
            self.telemetry
                .statuses_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Whether the loop can integrate `model` at its pace at its last measured step cost
    /// (the controller checked the change already; this catches one that raced another).
    fn fits(&self, engine: &Engine, model: &crate::model::WingModel) -> Result<(), Rejection> {
        let steps_per_beat = engine.config().steps_per_beat;
        budget::check(model, self.rate, steps_per_beat, self.telemetry.step_cost())
            .map_err(Rejection::Budget)
    }

    /// A parameter set in the parameters in force, their model rebuilt and swapped in (an
    /// actuator constant: the actuator's parameters in force, rebuilt).
    fn set_parameter(&self, engine: &mut Engine, setting: Setting) -> Result<u64, Rejection> {
        let refuse = |reason: String| {
            Rejection::Parameter(ParameterError {
                name: setting.name().to_string(),
                reason,
            })
        };
        if let Setting::Actuator(..) = setting {
            let mut a = engine
                .actuator()
                .copied()
                .ok_or_else(|| refuse("no external actuator is in force".into()))?;
            setting.apply_actuator(&mut a);
            return match engine.set_actuator(a) {
                Some(Ok(step)) => Ok(step),
                Some(Err(e)) => Err(refuse(e.to_string())),
                None => Err(refuse("no external actuator is in force".into())),
            };
        }
        if engine.control_rate().is_some() && setting.name() == "flap_frequency" {
            // It is the time base of the step, which a whole number of fills one control tick.
            return Err(refuse(
                "with a control rate (hardware in the loop) the drive frequency sets the step: \
                 it is fixed at start"
                    .into(),
            ));
        }
        let mut next = *engine.model().params();
        setting.apply(&mut next);
        let model = parameters::build_model(&next, &engine.config().bounds, setting.name())?;
        self.fits(engine, &model)?;
        Ok(engine.replace_model(model)?)
    }

    /// The four coefficients put in force, if the loop can integrate them at its pace
    /// (stiffer springs take more substeps).
    fn set_coefficients(
        &self,
        engine: &mut Engine,
        c: crate::model::Coefficients,
    ) -> Result<u64, Rejection> {
        c.validate_within(&engine.config().bounds)?;
        let mut model = *engine.model();
        if model.set_coefficients(c).is_ok() {
            self.fits(engine, &model)?;
        }
        Ok(engine.apply(c)?)
    }

    /// Applies one control to `engine` and reports its status.
    pub fn apply(&mut self, engine: &mut Engine, c: Control) -> Applied {
        let ticket = c.ticket;
        let step = engine.step_index();
        let rebase = Applied {
            rebase: true,
            parameter: false,
        };
        match c.change {
            Change::Command(c) => {
                match self.set_coefficients(engine, c) {
                    Ok(step) => self.status(engine, ticket, Source::Command, None, step),
                    Err(e) => self.status(engine, ticket, Source::Command, Some(e), step),
                }
                Applied::default()
            }
            Change::Parameter(setting) => {
                let source = Source::Parameter(setting.name());
                match self.set_parameter(engine, setting) {
                    Ok(step) => {
                        self.status(engine, ticket, source, None, step);
                        Applied {
                            rebase: true,
                            parameter: true,
                        }
                    }
                    Err(e) => {
                        self.status(engine, ticket, source, Some(e), step);
                        rebase
                    }
                }
            }
            Change::Reset => {
                engine.reset();
                self.telemetry.wingbeats.store(0, Ordering::Relaxed);
                self.status(engine, ticket, Source::Service("reset"), None, step);
                rebase
            }
            Change::Pause => {
                self.paused = true;
                self.telemetry.paused.store(true, Ordering::Relaxed);
                self.status(engine, ticket, Source::Service("pause"), None, step);
                Applied::default()
            }
            Change::Resume => {
                self.paused = false;
                self.telemetry.paused.store(false, Ordering::Relaxed);
                self.status(engine, ticket, Source::Service("resume"), None, step);
                rebase
            }
        }
    }

    /// Hands out the engine's current sample.
    pub fn push_sample(&mut self, engine: &Engine) {
        let s = Stamped {
            stamp_ns: self.stamp_ns(),
            value: engine.sample(),
        };
        if self.samples.push(s).is_err() {
            self.telemetry
                .samples_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
    }

    /// What a step of `engine` produced: a completed wingbeat to the ring (under the ceiling),
    /// a divergence reported (on `~/command_status` too, and counted on /diagnostics).
    pub fn step_event(&mut self, engine: &Engine, event: StepEvent<CompletedWingbeat>) {
        match event {
            StepEvent::Nothing => {}
            StepEvent::Wingbeat(w) => {
                self.telemetry.wingbeats.fetch_add(1, Ordering::Relaxed);
                self.telemetry
                    .wingbeats_total
                    .fetch_add(1, Ordering::Relaxed);
                // The ceiling counts wall time (simulated stamps go back at a board's restart).
                let wall = self.wall_ns();
                if !self.ceiling.admit(wall) {
                    self.telemetry
                        .wingbeats_thinned
                        .fetch_add(1, Ordering::Relaxed);
                } else if self
                    .wingbeats
                    // Stamped at the instant admitted, so the stamps keep the ceiling too.
                    .push(
                        self.sim_stamp_ns.unwrap_or(wall),
                        w,
                        engine.completed_samples(),
                    )
                    .is_err()
                {
                    self.telemetry
                        .wingbeats_dropped
                        .fetch_add(1, Ordering::Relaxed);
                }
            }
            StepEvent::Diverged { step, angle, .. } => {
                self.telemetry.divergences.fetch_add(1, Ordering::Relaxed);
                self.telemetry.wingbeats.store(0, Ordering::Relaxed);
                self.status(engine, 0, Source::Divergence(angle), None, step);
            }
        }
    }

    /// Room in the rings for `margin` more wingbeats (holding `samples` samples between them)
    /// and statuses: a loop with no deadline waits for the publisher rather than drop them.
    pub fn has_room(&self, margin: usize, samples: usize) -> bool {
        self.wingbeats.has_room(margin, samples) && self.statuses.slots() >= margin
    }
}

/// The loop, ready to run on its thread.
pub struct Loop {
    engine: Engine,
    config: LoopConfig,
    ports: Ports,
    stop: Arc<AtomicBool>,
    stats: LoopStats,
    decimation: u64,
    decimation_count: u64,
    /// Steps per free-running batch ([`free_running_batch`]).
    batch: usize,
    last_publish: Instant,
    sim_seconds: f64,
    /// The stepping time measured for [`Telemetry::step_cost`].
    timer: StepTimer,
}

/// Steps per wall second of `engine` at `rate` (None: unpaced).
fn step_rate(engine: &Engine, rate: Rate) -> Option<f64> {
    match rate {
        Rate::Factor(f) => Some(f / engine.step_seconds()),
        Rate::Max => None,
    }
}

/// Decimation = max(1, round(step rate / publish rate)).
pub fn decimation(step_rate: f64, publish_rate: f64) -> u64 {
    let d = (step_rate / publish_rate).round();
    if d.is_finite() && d >= 1.0 {
        d as u64
    } else {
        1
    }
}

impl Loop {
    /// Builds the loop and its rings; returns the control producer and the output consumers.
    pub fn new(
        engine: Engine,
        config: LoopConfig,
        telemetry: Arc<Telemetry>,
        stop: Arc<AtomicBool>,
    ) -> (Self, Producer<Control>, LoopOutputs) {
        let (ports, ctl_tx, outputs) = Ports::new(&engine, config.rate, telemetry);
        let decim = step_rate(&engine, config.rate)
            .map(|r| decimation(r, config.publish_rate))
            .unwrap_or(1);
        let batch = free_running_batch(engine.config().steps_per_beat);
        let l = Self {
            engine,
            config,
            ports,
            stop,
            stats: LoopStats::new(),
            decimation: decim,
            decimation_count: 0,
            batch,
            last_publish: Instant::now(),
            sim_seconds: 0.0,
            timer: StepTimer::default(),
        };
        (l, ctl_tx, outputs)
    }

    /// Samples are decimated by this factor (1 when unpaced: then by wall time).
    pub fn decimation(&self) -> u64 {
        self.decimation
    }

    /// Applies one control; true if the pacing clock must be rebased.
    fn handle(&mut self, c: Control) -> bool {
        let a = self.ports.apply(&mut self.engine, c);
        if a.parameter
            && let Some(r) = step_rate(&self.engine, self.config.rate)
        {
            self.decimation = decimation(r, self.config.publish_rate);
        }
        a.rebase
    }

    fn step_once(&mut self, decimate: bool) {
        self.sim_seconds += self.engine.step_seconds();
        let e = self.engine.step_unfitted();
        self.ports.step_event(&self.engine, e);
        if decimate {
            self.decimation_count += 1;
            if self.decimation_count >= self.decimation {
                self.decimation_count = 0;
                self.ports.push_sample(&self.engine);
            }
        }
    }

    /// Runs until `stop` is set; returns the engine and the loop statistics.
    pub fn run(mut self) -> (Engine, LoopStats) {
        let tick = self.config.tick;
        let publish_period = Duration::from_secs_f64(1.0 / self.config.publish_rate.max(1e-3));
        let mut base = Instant::now();
        let mut base_steps = self.engine.step_index();
        let mut last_tick = base;
        let mut next = base + tick;
        let mut late = false;
        let mut last_percentiles = base;
        let telemetry = self.ports.telemetry.clone();
        telemetry.running.store(true, Ordering::Relaxed);
        while !self.stop.load(Ordering::Relaxed) {
            let start = Instant::now();
            if telemetry.ticks.load(Ordering::Relaxed) > 0 {
                self.stats.record(start - last_tick, tick, late);
            }
            last_tick = start;
            telemetry.ticks.fetch_add(1, Ordering::Relaxed);

            let mut rebase = false;
            while let Some(c) = self.ports.pop_control() {
                rebase |= self.handle(c);
            }
            if rebase {
                base = start;
                base_steps = self.engine.step_index();
            }

            let (stepping, steps_before) = (Instant::now(), self.engine.step_index());
            if !self.ports.paused() {
                match self.config.rate {
                    Rate::Factor(_) => {
                        let h = self.engine.step_seconds();
                        let per_tick = step_rate(&self.engine, self.config.rate)
                            .map(|r| r * tick.as_secs_f64())
                            .unwrap_or(1.0);
                        let max_batch = ((4.0 * per_tick).ceil() as u64).max(64);
                        let done = self.engine.step_index() - base_steps;
                        let due =
                            pacing::steps_due(start - base, self.config.rate, h, done, u64::MAX);
                        // More than 100 ms behind: give the backlog up rather than race.
                        let limit = ((0.1 / tick.as_secs_f64()) * per_tick).ceil() as u64;
                        if due > limit.max(max_batch) {
                            telemetry.rebases.fetch_add(1, Ordering::Relaxed);
                            base = start;
                            base_steps = self.engine.step_index();
                        } else {
                            for _ in 0..due.min(max_batch) {
                                self.step_once(true);
                            }
                        }
                    }
                    Rate::Max => {
                        // The whole tick: free-running has no deadline to leave room for.
                        let budget = tick;
                        // As fast as possible, but never faster than the publisher drains
                        // the rings: with no deadline to keep, waiting loses nothing, while a
                        // full ring would drop wingbeat summaries or statuses.
                        // A step completes at most one wingbeat and reports at most one
                        // divergence, so a batch needs at most MAX_BATCH free slots in each ring;
                        // the wingbeats it completes hold at most the one under way's samples
                        // and the batch's.
                        let margin = MAX_BATCH;
                        let samples = self.engine.wingbeat_capacity() + MAX_BATCH;
                        loop {
                            if !self.ports.has_room(margin, samples) {
                                telemetry.backpressure.fetch_add(1, Ordering::Relaxed);
                                break;
                            }
                            for _ in 0..self.batch {
                                self.step_once(false);
                            }
                            let now = Instant::now();
                            if now - self.last_publish >= publish_period {
                                self.last_publish = now;
                                self.ports.push_sample(&self.engine);
                            }
                            if now - start >= budget {
                                break;
                            }
                        }
                    }
                }
            }

            let stepped = self.engine.step_index() - steps_before;
            if stepped > 0 {
                self.timer
                    .record(stepping.elapsed().as_nanos() as u64, stepped);
            }
            let t = &telemetry;
            t.steps.store(self.engine.step_index(), Ordering::Relaxed);
            t.overruns.store(self.stats.overruns, Ordering::Relaxed);
            f64_store(&t.sim_seconds, self.sim_seconds);
            f64_store(&t.jitter_max_us, self.stats.max_jitter_us);
            if start - last_percentiles >= Duration::from_millis(500) {
                last_percentiles = start;
                f64_store(&t.jitter_p50_us, self.stats.percentile(0.5));
                f64_store(&t.jitter_p99_us, self.stats.percentile(0.99));
                if let Some(ns_per_step) = self.timer.take() {
                    t.set_step_cost(StepCost {
                        ns_per_step,
                        substeps: self.engine.substeps(),
                    });
                }
            }

            let now = Instant::now();
            // Free-running, a tick is only a slice between looks at the controls: it uses all of
            // its time by design and is never late.
            late = !matches!(self.config.rate, Rate::Max) && now - start > tick;
            next += tick;
            if next > now {
                std::thread::sleep(next - now);
            } else {
                next = now;
            }
        }
        let t = &telemetry;
        f64_store(&t.jitter_p50_us, self.stats.percentile(0.5));
        f64_store(&t.jitter_p99_us, self.stats.percentile(0.99));
        t.running.store(false, Ordering::Relaxed);
        (self.engine, self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Coefficients, WingModel, WingParameters};
    use crate::realtime::EngineConfig;

    /// The loop at R3 with a 1 ms tick, with its control producer, outputs, telemetry and stop.
    fn default_loop(
        rate: Rate,
    ) -> (
        Loop,
        Producer<Control>,
        LoopOutputs,
        Arc<Telemetry>,
        Arc<AtomicBool>,
    ) {
        let model = WingModel::new(WingParameters::default()).expect("model");
        let engine = Engine::new(model, EngineConfig::default());
        let telemetry = Arc::new(Telemetry::default());
        let stop = Arc::new(AtomicBool::new(false));
        let config = LoopConfig::new(rate, 1000.0);
        let (l, ctl, out) = Loop::new(engine, config, telemetry.clone(), stop.clone());
        (l, ctl, out, telemetry, stop)
    }

    #[test]
    fn free_running_batches_share_no_factor_with_the_wingbeat() {
        assert_eq!(free_running_batch(120), 31);
        assert_eq!(free_running_batch(124), 29);
        assert_eq!(free_running_batch(150), 31);
        assert_eq!(free_running_batch(200), 31);
        assert_eq!(free_running_batch(31 * 29 * 23 * 19 * 17), 32);
        for n in 4..2000u32 {
            let b = free_running_batch(n);
            assert!((16..=MAX_BATCH).contains(&b));
            // Batch ends visit every phase: k b mod n takes all n values.
            let mut seen = vec![false; n as usize];
            for k in 0..n as usize {
                seen[(k * b) % n as usize] = true;
            }
            assert!(seen.iter().all(|s| *s), "{n}: {b}");
        }
    }

    #[test]
    fn decimation_rule() {
        assert_eq!(decimation(48_000.0, 1000.0), 48);
        assert_eq!(decimation(480.0, 1000.0), 1);
        assert_eq!(decimation(f64::NAN, 1000.0), 1);
    }

    #[test]
    fn loop_applies_controls_and_reports() {
        let (l, mut ctl, mut out, _telemetry, stop) = default_loop(Rate::Factor(1.0));
        assert_eq!(l.decimation(), 29);
        let bad = Coefficients {
            k_theta: -1.0,
            ..Coefficients::default()
        };
        let command = |ticket, c| Control {
            ticket,
            change: Change::Command(c),
        };
        ctl.push(command(1, bad)).expect("push");
        ctl.push(command(2, Coefficients::default())).expect("push");
        let h = std::thread::spawn(move || l.run());
        std::thread::sleep(Duration::from_millis(300));
        stop.store(true, Ordering::Relaxed);
        let (engine, _) = h.join().expect("join");
        assert!(engine.step_index() > 1000, "{}", engine.step_index());
        let s1 = out.statuses.pop().expect("status");
        assert!(
            matches!(&s1.error, Some(Rejection::Coefficient(e)) if e.field() == "k_theta"),
            "{s1:?}"
        );
        let s2 = out.statuses.pop().expect("status");
        assert!(s2.error.is_none());
        assert_eq!((s1.ticket, s2.ticket), (1, 2));
        assert!(out.samples.slots() > 10);
        assert!(out.wingbeats.len() > 5);
    }

    /// Commands flooding in while nobody drains the statuses (the publisher descheduled): no
    /// status of an applied change is dropped; the controls wait, then their ring refuses more.
    #[test]
    fn a_full_status_ring_holds_controls_back_instead_of_dropping_statuses() {
        let model = WingModel::new(WingParameters::default()).expect("model");
        let mut engine = Engine::new(model, EngineConfig::default());
        let telemetry = Arc::new(Telemetry::default());
        let (mut ports, mut ctl, mut out) =
            Ports::new(&engine, Rate::Factor(1.0), telemetry.clone());
        let (mut ticket, mut applied) = (0u64, 0u64);
        for _ in 0..3 * STATUS_RING / CONTROL_RING {
            while ctl
                .push(Control {
                    ticket: ticket + 1,
                    change: Change::Command(Coefficients::default()),
                })
                .is_ok()
            {
                ticket += 1;
            }
            while let Some(c) = ports.pop_control() {
                ports.apply(&mut engine, c);
                applied += 1;
            }
        }
        assert_eq!(Telemetry::get(&telemetry.statuses_dropped), 0);
        assert_eq!(applied as usize, STATUS_RING - STATUS_RESERVE);
        assert_eq!(
            ctl.slots(),
            0,
            "the controls not applied wait in their ring"
        );
        assert_eq!(ticket, applied + CONTROL_RING as u64);
        // The reserve still takes a divergence's status.
        ports.status(&engine, 0, Source::Divergence("phi"), None, 0);
        assert_eq!(Telemetry::get(&telemetry.statuses_dropped), 0);
        // Drained, the statuses are every applied one in order, and the waiting controls go on.
        let tickets: Vec<u64> = std::iter::from_fn(|| out.statuses.pop().ok())
            .map(|s| s.ticket)
            .collect();
        let mut expected: Vec<u64> = (1..=applied).collect();
        expected.push(0);
        assert_eq!(tickets, expected);
        let mut more = 0;
        while let Some(c) = ports.pop_control() {
            assert_eq!(c.ticket, applied + 1 + more);
            ports.apply(&mut engine, c);
            more += 1;
        }
        assert_eq!(more, CONTROL_RING as u64);
    }

    /// Free-running with nobody draining the wingbeat ring: the loop waits instead of dropping
    /// summaries, and goes on once the ring is drained.
    #[test]
    fn free_running_waits_for_the_publisher_instead_of_dropping() {
        let (l, _ctl, mut out, telemetry, stop) = default_loop(Rate::Max);
        let h = std::thread::spawn(move || l.run());
        // Free-running, WINGBEAT_RING wingbeats under the ceiling on summaries per second take
        // about half a second; wait until the loop has stopped on the full ring (bounded: 60 s).
        let t0 = Instant::now();
        while Telemetry::get(&telemetry.backpressure) == 0 && t0.elapsed() < Duration::from_secs(60)
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        // Handed out: the wingbeats under the ceiling on summaries per second.
        let handed = || {
            Telemetry::get(&telemetry.wingbeats_total)
                - Telemetry::get(&telemetry.wingbeats_thinned)
        };
        let held = handed();
        assert!(
            Telemetry::get(&telemetry.backpressure) > 0,
            "no backpressure after {held} wingbeats"
        );
        std::thread::sleep(Duration::from_millis(100));
        assert_eq!(handed(), held, "stepped on with a full ring");
        assert_eq!(
            out.wingbeats.len() as u64,
            held,
            "every wingbeat handed out is in the ring"
        );
        // Draining fits each wingbeat, so the loop may go on meanwhile: at least `held` come out.
        let mut drained = 0;
        while out.wingbeats.pop().is_some() {
            drained += 1;
        }
        assert!(drained >= held, "{drained} of {held}");
        // Drained: it goes on.
        let t1 = Instant::now();
        while handed() == held && t1.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(10));
        }
        stop.store(true, Ordering::Relaxed);
        h.join().expect("join");
        assert!(handed() > held, "did not resume");
        assert_eq!(Telemetry::get(&telemetry.wingbeats_dropped), 0);
        assert!(
            held as usize >= WINGBEAT_RING - MAX_BATCH,
            "stopped early: {held}"
        );
    }

    /// Free-running, drained: the wingbeats handed out keep under the ceiling in every second
    /// (their stamps are the times the ceiling admitted), and the loop measures its step cost.
    #[test]
    fn free_running_hands_out_at_most_the_ceiling_per_second() {
        let (l, _ctl, mut out, telemetry, stop) = default_loop(Rate::Max);
        let h = std::thread::spawn(move || l.run());
        let mut stamps = Vec::new();
        let t0 = Instant::now();
        // At least 1.5 s (the ceiling binds over more than one window), and until the loop has
        // measured its step cost (bounded: 60 s, a machine too loaded to run the loop at all).
        while t0.elapsed() < Duration::from_millis(1500)
            || (telemetry.step_cost().is_none() && t0.elapsed() < Duration::from_secs(60))
        {
            while let Some(w) = out.wingbeats.pop() {
                stamps.push(w.stamp_ns);
            }
            while out.samples.pop().is_ok() {}
            std::thread::sleep(Duration::from_millis(1));
        }
        stop.store(true, Ordering::Relaxed);
        h.join().expect("join");
        let ceiling = crate::realtime::ceiling::WINGBEATS_PER_SECOND;
        for (i, &t) in stamps.iter().enumerate() {
            let n = stamps[i..]
                .iter()
                .take_while(|&&u| u < t + 1_000_000_000)
                .count();
            assert!(n <= ceiling, "{n} wingbeats in the second from {t}");
        }
        let total = Telemetry::get(&telemetry.wingbeats_total);
        let thinned = Telemetry::get(&telemetry.wingbeats_thinned);
        assert!(stamps.len() as u64 <= total - thinned);
        let cost = telemetry.step_cost().expect("measured");
        assert!(cost.ns_per_step > 0.0 && cost.substeps >= 1, "{cost:?}");
    }

    /// A change the loop could not integrate in real time is refused by the loop itself (here
    /// it reached the loop without the controller's check, as one that raced another would):
    /// a frequency, and stiffer springs that take more substeps; a change that fits is taken.
    #[test]
    fn the_loop_refuses_what_it_cannot_integrate_in_real_time() {
        let (l, mut ctl, mut out, telemetry, stop) = default_loop(Rate::Factor(1.0));
        // A slow machine: 10 µs a step, 100 000 steps/s, half of it usable. R3 at real time
        // needs 28 800.
        telemetry.set_step_cost(StepCost {
            ns_per_step: 10_000.0,
            substeps: 1,
        });
        let setting = |name, v| parameters::setting(name, &parameters::Value::Double(v));
        let stiff = Coefficients {
            k_theta: 50_000.0,
            ..Coefficients::default()
        };
        for (ticket, change) in [
            (
                1,
                Change::Parameter(setting("flap_frequency", 1000.0).expect("1 kHz")),
            ),
            (2, Change::Command(stiff)),
            (
                3,
                Change::Parameter(setting("flap_frequency", 200.0).expect("200 Hz")),
            ),
        ] {
            ctl.push(Control { ticket, change }).expect("push");
        }
        let h = std::thread::spawn(move || l.run());
        let mut statuses = Vec::new();
        let t0 = Instant::now();
        while statuses.len() < 3 && t0.elapsed() < Duration::from_secs(60) {
            while let Ok(st) = out.statuses.pop() {
                statuses.push(st);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        stop.store(true, Ordering::Relaxed);
        let (engine, _) = h.join().expect("join");
        assert_eq!(statuses.len(), 3, "{statuses:?}");
        let Some(Rejection::Budget(e)) = &statuses[0].error else {
            panic!("{:?}", statuses[0]);
        };
        assert_eq!((e.needed, e.frequency), (120_000.0, 1000.0));
        assert!(e.to_string().starts_with("needs 120000 steps/s"), "{e}");
        let Some(Rejection::Budget(e)) = &statuses[1].error else {
            panic!("{:?}", statuses[1]);
        };
        assert!(e.substeps > 1, "{e:?}");
        assert_eq!(statuses[1].coefficients(), Coefficients::default());
        assert!(statuses[2].accepted(), "{:?}", statuses[2]);
        assert_eq!(engine.model().frequency(), 200.0);
        assert_eq!(engine.coefficients(), Coefficients::default());
    }
}
