//! The HIL core the node wires to its links: the engine, the session's rules and the encoder
//! model together. Still pure: frames (bytes) and times (s) in, sensor frames out; no socket,
//! no clock, no thread. A transport feeds it ([`super::udp`], [`super::serial`]).

use super::encoder::{Encoder, EncoderConfig};
use super::frame::SensorFrame;
use super::session::{Action, Counters, Mode, Notices, Session, SessionConfig, TickReadings};
use crate::realtime::engine::StepEvent;
use crate::realtime::{CompletedWingbeat, Engine};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the link runs (the rest comes from the engine's drive configuration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HilConfig {
    pub mode: Mode,
    /// Seconds without a valid frame before the watchdog acts (default 0.020).
    pub watchdog: f64,
    pub encoder: EncoderConfig,
}

impl Default for HilConfig {
    fn default() -> Self {
        Self {
            mode: Mode::WallClock,
            watchdog: 0.020,
            encoder: EncoderConfig::default(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum HilError {
    #[error(
        "hardware in the loop needs an external drive source (actuator: torque, dc_motor or piezo)"
    )]
    InternalDrive,
    #[error("hardware in the loop needs a control rate (the engine's DriveConfig::control_rate)")]
    NoControlRate,
    #[error("watchdog = {0} s must be a finite number > 0")]
    Watchdog(f64),
    #[error("{0}")]
    Encoder(String),
}

/// What a frame or a step produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Handled {
    /// The frame to send back (lockstep: every CRC-valid frame has one).
    pub reply: Option<SensorFrame>,
    pub notices: Notices,
    /// The frame passed every check (UDP: answer its sender from now on).
    pub valid: bool,
}

/// The engine behind the session.
#[derive(Debug, Clone)]
pub struct Rig {
    engine: Engine,
    session: Session,
    encoder: Encoder,
    /// Steps into the current tick (wall clock).
    steps_in_tick: u32,
    diverged_in_tick: bool,
}

impl Rig {
    /// The rig for `engine`, which must have an external actuator and a control rate.
    pub fn new(engine: Engine, config: HilConfig) -> Result<Self, HilError> {
        let actuator = *engine.actuator().ok_or(HilError::InternalDrive)?;
        let control_rate = engine.control_rate().ok_or(HilError::NoControlRate)?;
        if !(config.watchdog.is_finite() && config.watchdog > 0.0) {
            return Err(HilError::Watchdog(config.watchdog));
        }
        config.encoder.validate().map_err(HilError::Encoder)?;
        let session = Session::new(SessionConfig {
            mode: config.mode,
            watchdog: config.watchdog,
            max_drive: actuator.max_drive,
            max_current: actuator.max_current,
            control_rate,
        });
        Ok(Self {
            engine,
            session,
            encoder: Encoder::new(config.encoder),
            steps_in_tick: 0,
            diverged_in_tick: false,
        })
    }

    pub fn engine(&self) -> &Engine {
        &self.engine
    }
    /// The engine, for the node's controls (commands, parameters, reset) between frames; call
    /// [`Self::sync_limits`] after a change of the actuator's parameters.
    pub fn engine_mut(&mut self) -> &mut Engine {
        &mut self.engine
    }

    /// The session's limits from the actuator in force (`max_drive`, `max_current`).
    pub fn sync_limits(&mut self) {
        if let Some(a) = self.engine.actuator() {
            let (d, c) = (a.max_drive, a.max_current);
            self.session.set_limits(d, c);
        }
    }
    pub fn session(&self) -> &Session {
        &self.session
    }
    pub fn counters(&self) -> &Counters {
        self.session.counters()
    }
    pub fn mode(&self) -> Mode {
        self.session.config().mode
    }

    /// A frame arrived at `now` (s). Lockstep: integrates the tick it is for and answers it;
    /// wall clock: holds its drive from the next step on.
    pub fn on_frame(&mut self, bytes: &[u8], now: f64) -> Handled {
        self.on_frame_with(bytes, now, |_, _| {})
    }

    /// [`Self::on_frame`], handing every step's event to `on_step` (the node publishes the
    /// wingbeats).
    pub fn on_frame_with(
        &mut self,
        bytes: &[u8],
        now: f64,
        mut on_step: impl FnMut(StepEvent<CompletedWingbeat>, &Engine),
    ) -> Handled {
        let r = self.session.receive(bytes, now);
        let mut out = Handled {
            reply: None,
            notices: r.notices,
            valid: r.valid,
        };
        match r.action {
            Action::Ignore => {}
            Action::Reply(f) => out.reply = Some(f),
            Action::Apply { drive, restart } => {
                if restart {
                    self.restart();
                }
                self.engine.set_drive(drive);
            }
            Action::Step { drive, restart } => {
                if restart {
                    self.restart();
                }
                self.engine.set_drive(drive);
                for _ in 0..self.engine.steps_per_tick() {
                    let e = self.engine.step_unfitted();
                    self.diverged_in_tick |= matches!(e, StepEvent::Diverged { .. });
                    on_step(e, &self.engine);
                }
                let (frame, n) = self.finish_tick();
                out.reply = Some(frame);
                out.notices |= n;
            }
        }
        out
    }

    /// Bytes on a serial line that did not make a packet arrived.
    pub fn on_framing_error(&mut self) -> Handled {
        self.session.framing_error();
        Handled::default()
    }

    /// A frame that failed to decode as `code` (`frame::MALFORMED_*`) arrived.
    pub fn on_malformed(&mut self, code: u8) -> Handled {
        self.session.malformed(code);
        Handled::default()
    }

    /// Wall clock: one physics step at `now`, with the watchdog checked first; returns the
    /// sensor frame when the step completes a control tick.
    pub fn step(
        &mut self,
        now: f64,
    ) -> (Option<SensorFrame>, StepEvent<CompletedWingbeat>, Notices) {
        let mut notices = self.poll(now);
        let (frame, e, n) = self.advance();
        notices |= n;
        (frame, e, notices)
    }

    /// Wall clock: one physics step without a look at the watchdog (a rerun, which replays
    /// the recorded trips with [`Self::trip`]).
    pub fn advance(&mut self) -> (Option<SensorFrame>, StepEvent<CompletedWingbeat>, Notices) {
        let mut notices = Notices::default();
        let e = self.engine.step_unfitted();
        self.diverged_in_tick |= matches!(e, StepEvent::Diverged { .. });
        self.steps_in_tick += 1;
        if self.steps_in_tick < self.engine.steps_per_tick() {
            return (None, e, notices);
        }
        self.steps_in_tick = 0;
        let (frame, n) = self.finish_tick();
        notices |= n;
        (Some(frame), e, notices)
    }

    /// The watchdog at `now`: a trip puts the drive safe at once.
    pub fn poll(&mut self, now: f64) -> Notices {
        let n = self.session.poll(now);
        if n.watchdog_tripped {
            self.engine.set_drive(self.session.drive());
        }
        n
    }

    /// Wall clock: the watchdog trips now (a rerun replaying a recorded trip).
    pub fn trip(&mut self) -> Notices {
        let n = self.session.trip();
        if n.watchdog_tripped {
            self.engine.set_drive(self.session.drive());
        }
        n
    }

    fn restart(&mut self) {
        self.engine.reset();
        self.encoder.reset();
        self.steps_in_tick = 0;
        self.diverged_in_tick = false;
    }

    fn finish_tick(&mut self) -> (SensorFrame, Notices) {
        let y = self.engine.state();
        let o = self.engine.last_observation();
        let r = TickReadings {
            phi: self.encoder.read(y[0]),
            theta: y[1],
            psi: y[2],
            current: o.current,
            lift: o.lift,
            torque: o.torque,
            diverged: std::mem::take(&mut self.diverged_in_tick),
        };
        let (frame, n) = self.session.finish_tick(&r);
        if n.over_current {
            self.engine.set_drive(self.session.drive());
        }
        (frame, n)
    }
}
