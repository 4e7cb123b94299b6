//! The wing at a fixed step: the core of the real-time node. One [`Engine::step`] advances the
//! model by one step of 1/`steps_per_beat` of a drive period ([`WingRk4`]: RK4, split at the lift
//! switch, substeps for stiff springs); coefficients change only
//! between steps ([`Engine::apply`]); a diverged state is brought back to rest. No allocation,
//! no locking, no I/O, no clock: the node paces it and moves its outputs off the thread.
//!
//! What drives the stroke is the engine's too ([`Engine::with_drive`]): the internal sinusoid, or
//! an actuator fed a value that the caller sets between steps ([`Engine::set_drive`], held until
//! the next one: a zero-order hold) or a built-in waveform. With a control rate the step is
//! chosen so that a whole number of steps fills one control tick ([`Engine::steps_per_tick`]).

use super::stepper::{Actuated, DriveSignal, Observation, StepReport, WingRk4};
use super::wingbeat::{
    CompletedWingbeat, Point, WingbeatSamples, WingbeatSummary, WingbeatTracker,
};
use crate::model::{
    Actuation, ActuatorError, ActuatorParams, ActuatorSample, CoefficientBounds, CoefficientError,
    Coefficients, DriveValue, State, WingModel, WingOutputs,
};
use crate::solver::OdeSystem;
use serde::{Deserialize, Serialize};

/// Configuration of the fixed-step engine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EngineConfig {
    /// Integration steps per drive period (default 120: L and PL within 1e-4 of a converged
    /// solution for the thesis's cases and 305 of 309 periodic cases measured across Table 4.1's
    /// box, median 1.8e-6, stiff springs getting substeps; not in the low-k̂θ corner;
    /// docs/model.md §15).
    pub steps_per_beat: u32,
    /// |φ|, |ψ| beyond this (rad) count as divergence; |θ| is always limited below π/2.
    pub angle_limit: f64,
    /// What a command may set.
    pub bounds: CoefficientBounds,
}

impl EngineConfig {
    /// Checks the step count against its range (`model::limits::STEPS_PER_BEAT`).
    pub fn validate(&self) -> Result<(), crate::model::ModelError> {
        crate::model::validation::check_count(
            &crate::model::limits::STEPS_PER_BEAT,
            u64::from(self.steps_per_beat),
        )
    }
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            steps_per_beat: 120,
            angle_limit: std::f64::consts::PI,
            bounds: CoefficientBounds::default(),
        }
    }
}

/// What drives the engine's stroke and how often a drive value may change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct DriveConfig {
    pub actuator: ActuatorParams,
    /// Control ticks per second (Hz): the step is shortened, if need be, until a whole number
    /// of steps fills one tick. None: the step is 1/`steps_per_beat` of a drive period.
    pub control_rate: Option<f64>,
}

impl DriveConfig {
    /// Checks the actuator's parameters and the control rate (finite, > 0).
    pub fn validate(&self) -> Result<(), ActuatorError> {
        self.actuator.validate()?;
        if let Some(r) = self.control_rate
            && !(r.is_finite() && r > 0.0 && r <= 1e6)
        {
            return Err(ActuatorError::OutOfRange {
                name: "control_rate",
                value: r,
                min: 0.0,
                max: 1e6,
                unit: "Hz",
            });
        }
        Ok(())
    }

    /// (steps per control tick, step in t̂) for a drive frequency `f` and `steps_per_beat`.
    pub fn step_for(&self, f: f64, steps_per_beat: u32) -> (u32, f64) {
        let n = f64::from(steps_per_beat.max(4));
        match self.control_rate {
            None => (1, 1.0 / n),
            Some(rate) => {
                let per_tick = (n * f / rate).ceil().clamp(1.0, 1e6);
                (per_tick as u32, f / (rate * per_tick))
            }
        }
    }
}

/// One instant of the wing, SI, with its place in the wingbeat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Integration steps since the start (never reset, so it orders everything).
    pub step: u64,
    pub t_hat: f64,
    /// Completed wingbeats since the start or the last reset.
    pub wingbeat: u64,
    /// Stroke cycle τ ∈ [0, 1) (3.1), from the last stroke minimum and the last wingbeat's length.
    pub stroke_cycle: f64,
    pub outputs: WingOutputs,
}

/// What happened in a step. `W` is the completed wingbeat: its summary ([`Engine::step`]), or
/// its figures before the Fourier fit ([`Engine::step_unfitted`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepEvent<W = WingbeatSummary> {
    Nothing,
    /// A wingbeat was completed inside the step.
    Wingbeat(W),
    /// The state diverged (non-finite, or an angle beyond its limit) and was reset to rest.
    Diverged {
        step: u64,
        angle: &'static str,
        value: f64,
    },
}

impl<W> StepEvent<W> {
    /// The same event with its wingbeat, if any, mapped by `f`.
    pub fn map_wingbeat<V>(self, f: impl FnOnce(W) -> V) -> StepEvent<V> {
        match self {
            StepEvent::Nothing => StepEvent::Nothing,
            StepEvent::Wingbeat(w) => StepEvent::Wingbeat(f(w)),
            StepEvent::Diverged { step, angle, value } => {
                StepEvent::Diverged { step, angle, value }
            }
        }
    }
}

/// The real-time wing.
#[derive(Debug, Clone)]
pub struct Engine {
    model: WingModel,
    config: EngineConfig,
    rk: WingRk4,
    y: State,
    t_hat: f64,
    step: u64,
    tracker: WingbeatTracker,
    last_minimum: Option<f64>,
    last_period: f64,
    wingbeats: u64,
    divergences: u64,
    /// The actuator in force (None: the internal drive).
    actuation: Option<Actuation>,
    /// What the actuator is fed.
    signal: DriveSignal,
    /// The actuator's state (the DC motor's current when L > 0).
    x: f64,
    steps_per_tick: u32,
    control_rate: Option<f64>,
    /// The observation at the end of the last step.
    last: Observation,
}

impl Engine {
    pub fn new(model: WingModel, config: EngineConfig) -> Self {
        let n = config.steps_per_beat.max(4);
        let p = model.params();
        let half_weight = 0.5 * p.insect.insect_mass * p.insect.gravity;
        Self {
            y: model.rest_state(),
            rk: WingRk4::new(1.0 / f64::from(n), &model),
            model,
            config,
            t_hat: 0.0,
            step: 0,
            tracker: WingbeatTracker::new(half_weight, n as usize),
            last_minimum: None,
            last_period: 1.0,
            wingbeats: 0,
            divergences: 0,
            actuation: None,
            signal: DriveSignal::Held(DriveValue::default()),
            x: 0.0,
            steps_per_tick: 1,
            control_rate: None,
            last: Observation {
                lift: 0.0,
                input_power: 0.0,
                stroke_rate: 0.0,
                torque: 0.0,
                current: 0.0,
            },
        }
    }

    /// An engine whose stroke is driven as `drive` says, from rest with the drive value at 0 (the
    /// safe state). `internal` without a control rate is [`Engine::new`].
    pub fn with_drive(
        model: WingModel,
        config: EngineConfig,
        drive: DriveConfig,
    ) -> Result<Self, ActuatorError> {
        drive.validate()?;
        let (per_tick, h) = drive.step_for(model.frequency(), config.steps_per_beat);
        let mut e = Self::new(model, config);
        if drive.control_rate.is_some() {
            e.rk = WingRk4::new(h, &e.model);
            let p = e.model.params();
            let per_beat = (1.0 / h).ceil() as usize;
            e.tracker =
                WingbeatTracker::new(0.5 * p.insect.insect_mass * p.insect.gravity, per_beat);
        }
        e.steps_per_tick = per_tick;
        e.control_rate = drive.control_rate;
        if !drive.actuator.is_internal() {
            let a = Actuation::new(drive.actuator, &e.model)?;
            e.rk.retune_with(&e.model, a.fastest_mode(&e.model));
            e.actuation = Some(a);
        }
        Ok(e)
    }

    pub fn model(&self) -> &WingModel {
        &self.model
    }
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }
    pub fn coefficients(&self) -> Coefficients {
        self.model.coefficients()
    }
    pub fn step_index(&self) -> u64 {
        self.step
    }
    pub fn t_hat(&self) -> f64 {
        self.t_hat
    }
    pub fn state(&self) -> &State {
        &self.y
    }
    pub fn divergences(&self) -> u64 {
        self.divergences
    }
    /// Step size in seconds of simulated time.
    pub fn step_seconds(&self) -> f64 {
        self.rk.h() / self.model.frequency()
    }
    /// Most samples of a wingbeat [`completed_samples`](Self::completed_samples) holds.
    pub fn wingbeat_capacity(&self) -> usize {
        self.tracker.capacity()
    }
    /// Substeps per step for the model in force (stiff springs take more).
    pub fn substeps(&self) -> u32 {
        self.rk.substeps()
    }
    /// Evaluations of the right-hand side so far.
    pub fn evaluations(&self) -> u64 {
        self.rk.evaluations()
    }
    /// Integration steps per control tick (1 without a control rate).
    pub fn steps_per_tick(&self) -> u32 {
        self.steps_per_tick
    }
    pub fn control_rate(&self) -> Option<f64> {
        self.control_rate
    }
    /// The actuator in force (None: the internal drive).
    pub fn actuator(&self) -> Option<&ActuatorParams> {
        self.actuation.as_ref().map(|a| a.params())
    }
    /// What the actuator is fed.
    pub fn drive_signal(&self) -> &DriveSignal {
        &self.signal
    }
    /// The actuator's state (the DC motor's current, A, when it has an inductance; else 0).
    pub fn actuator_state(&self) -> f64 {
        self.x
    }
    /// The evaluation at the end of the last step: lift, input power, the drive's torque on the
    /// wing (N m) and the actuator's current (A).
    pub fn last_observation(&self) -> &Observation {
        &self.last
    }

    /// Holds `u` from the next step on (zero-order hold); ignored by the internal drive. A new
    /// value drops the kept first stage, which was evaluated with the old one.
    pub fn set_drive(&mut self, u: DriveValue) {
        if self.actuation.is_none() {
            return;
        }
        let held = DriveSignal::Held(u);
        if self.signal != held {
            self.signal = held;
            self.rk.invalidate();
        }
    }

    /// Feeds the actuator a built-in waveform from the next step on.
    pub fn set_waveform(&mut self, w: crate::model::Waveform) {
        self.signal = DriveSignal::Waveform(w);
        self.rk.invalidate();
    }

    /// Validates `c` against the configured bounds and puts it in force from the next step on.
    /// Returns the index of the first step that uses it. A rejected command changes nothing.
    pub fn apply(&mut self, c: Coefficients) -> Result<u64, CoefficientError> {
        c.validate_within(&self.config.bounds)?;
        self.model.set_coefficients(c).map_err(|e| match e {
            crate::model::ModelError::Coefficient(e) => e,
            _ => CoefficientError::NotFinite {
                field: "k_phi",
                value: f64::NAN,
            },
        })?;
        self.retune();
        Ok(self.step)
    }

    fn retune(&mut self) {
        let mode = self
            .actuation
            .as_ref()
            .map_or(0.0, |a| a.fastest_mode(&self.model));
        self.rk.retune_with(&self.model, mode);
    }

    /// Replaces the whole model (e.g. a new frequency or morphology) from the next step on,
    /// keeping the state; the coefficients come with the new model and must pass the bounds.
    pub fn replace_model(&mut self, model: WingModel) -> Result<u64, CoefficientError> {
        model.coefficients().validate_within(&self.config.bounds)?;
        self.model = model;
        if let Some(a) = &mut self.actuation {
            *a = a.rescaled(&self.model);
        }
        self.retune();
        Ok(self.step)
    }

    /// Puts `params` in force for the external actuator from the next step on (the same kind:
    /// the source is chosen at construction); its state carries over. None: no external
    /// actuator, nothing changed. A rejected value changes nothing.
    pub fn set_actuator(&mut self, params: ActuatorParams) -> Option<Result<u64, ActuatorError>> {
        let a = self.actuation.as_ref()?;
        if params.kind != a.params().kind {
            return Some(Err(ActuatorError::Kind {
                value: params.kind.name().to_string(),
            }));
        }
        match Actuation::new(params, &self.model) {
            Ok(a) => {
                self.actuation = Some(a);
                self.rk.invalidate();
                self.retune();
                Some(Ok(self.step))
            }
            Err(e) => Some(Err(e)),
        }
    }

    /// Back to rest (all six states zero, §3.1); time and the step counter go on.
    pub fn reset(&mut self) {
        self.y = self.model.rest_state();
        self.x = 0.0;
        self.rk.invalidate();
        // Restart the drive phase too, so that a reset case repeats the thesis's protocol.
        self.t_hat = self.t_hat.ceil();
        self.tracker.clear();
        self.last_minimum = None;
        self.last_period = 1.0;
        self.wingbeats = 0;
    }

    fn point(&self, r: StepReport) -> Point {
        Point {
            t_hat: self.t_hat,
            state: self.y,
            stroke_rate: r.end.stroke_rate,
            lift: r.end.lift,
            input_power: r.end.input_power,
            lift_integral: r.lift_integral,
            power_integral: r.power_integral,
        }
    }

    fn diverged(&self) -> Option<(&'static str, f64)> {
        let lim = self.config.angle_limit;
        let names = ["stroke", "deviation", "rotation"];
        for (k, name) in names.iter().enumerate() {
            let l = if k == 1 {
                lim.min(std::f64::consts::FRAC_PI_2 - 1e-6)
            } else {
                lim
            };
            if !self.y[k].is_finite() || self.y[k].abs() > l {
                return Some((name, self.y[k]));
            }
        }
        if self.y[3..].iter().any(|v| !v.is_finite()) {
            return Some(("angular velocity", f64::NAN));
        }
        if !self.x.is_finite() {
            return Some(("actuator current", self.x));
        }
        None
    }

    /// One fixed step.
    pub fn step(&mut self) -> StepEvent {
        let event = self.step_unfitted();
        event.map_wingbeat(|c| c.summarize(self.completed_samples()))
    }

    /// The samples of the wingbeat [`step_unfitted`](Self::step_unfitted) completed last; they
    /// stay until the next one completes.
    pub fn completed_samples(&self) -> WingbeatSamples<'_> {
        self.tracker.completed_samples()
    }

    /// [`step`](Self::step) without the wingbeat's Fourier fit, which
    /// [`CompletedWingbeat::summarize`] makes from [`completed_samples`](Self::completed_samples)
    /// later or elsewhere (the node: on its publisher thread), to the same bits.
    pub fn step_unfitted(&mut self) -> StepEvent<CompletedWingbeat> {
        if self.step == 0 && self.t_hat == 0.0 {
            let end = match &self.actuation {
                None => self.rk.observe(&self.model, self.t_hat, &self.y),
                Some(a) => {
                    let d = Actuated {
                        actuation: a,
                        signal: &self.signal,
                    };
                    self.rk
                        .observe_driven(&self.model, &d, self.t_hat, &self.y, self.x)
                }
            };
            self.last = end;
            let start = StepReport {
                end,
                lift_integral: 0.0,
                power_integral: 0.0,
            };
            self.tracker
                .push_unfitted(self.point(start), self.coefficients());
        }
        let o = match &self.actuation {
            None => self.rk.step(&self.model, self.t_hat, &mut self.y),
            Some(a) => {
                let d = Actuated {
                    actuation: a,
                    signal: &self.signal,
                };
                self.rk
                    .step_driven(&self.model, &d, self.t_hat, &mut self.y, &mut self.x)
            }
        };
        self.last = o.end;
        self.step += 1;
        self.t_hat += self.rk.h();
        if let Some((angle, value)) = self.diverged() {
            self.divergences += 1;
            self.reset();
            return StepEvent::Diverged {
                step: self.step,
                angle,
                value,
            };
        }
        match self
            .tracker
            .push_unfitted(self.point(o), self.coefficients())
        {
            Some(s) => {
                self.last_minimum = Some(s.t_end);
                self.last_period = s.t_end - s.t_start;
                self.wingbeats += 1;
                StepEvent::Wingbeat(s)
            }
            None => StepEvent::Nothing,
        }
    }

    /// The current instant.
    pub fn sample(&self) -> Sample {
        let tau = match self.last_minimum {
            Some(m) => ((self.t_hat - m) / self.last_period).clamp(0.0, 1.0 - f64::EPSILON),
            None => self.t_hat.rem_euclid(1.0),
        };
        let outputs = match self.actuator_sample_and_outputs() {
            Some((o, _)) => o,
            None => self.model.outputs(self.t_hat, &self.y),
        };
        Sample {
            step: self.step,
            t_hat: self.t_hat,
            wingbeat: self.wingbeats,
            stroke_cycle: tau,
            outputs,
        }
    }

    /// The actuator's side of the current instant (None: the internal drive).
    pub fn actuator_sample(&self) -> Option<ActuatorSample> {
        self.actuator_sample_and_outputs().map(|(_, a)| a)
    }

    fn actuator_sample_and_outputs(&self) -> Option<(WingOutputs, ActuatorSample)> {
        let a = self.actuation.as_ref()?;
        let u = self.signal.at(self.t_hat, self.model.frequency());
        Some(a.outputs(&self.model, self.t_hat, &self.y, self.x, &u))
    }

    /// Right-hand side at the current state (for diagnostics).
    pub fn derivative(&self) -> State {
        let mut dy = [0.0; 6];
        self.model.rhs(self.t_hat, &self.y, &mut dy);
        dy
    }
}
