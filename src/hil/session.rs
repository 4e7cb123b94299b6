//! The rules of issue 12 §3 as a state machine: frames and times (seconds, any monotonic origin)
//! in; what to apply, what to answer, the status bits and the counters out. Pure: no clock, no
//! socket, no engine. [`super::Rig`] puts it in front of the engine.
//!
//! Lockstep: the wing waits for the drive frame of tick k, integrates tick k and answers with
//! the sensor frame of tick k. A repeat of tick k − 1 (the board lost the reply) is answered
//! with the stored reply without stepping; a frame for any other tick is refused (bit 4) and
//! answered with the last reply and its status bits. Every frame that passes the CRC is
//! answered. After the watchdog time without a valid frame the peer is reported stalled.
//!
//! Wall clock: a frame is applied when it arrives (the engine holds it from its next step) and
//! a sensor frame goes out every control tick. After the watchdog time without a valid frame
//! the drive goes to its safe state (0), bit 0 is set, and the next valid frame resumes.
//!
//! In both: a frame of the wrong length, magic or CRC, with a NaN or an infinity, or over
//! `max_drive` is never applied (the last good value holds, or the safe state); each is
//! counted by kind and flagged in the next reply. A disabled frame (flag bit 0 clear) applies
//! the safe state and is counted. A tick that ends over `max_current` cuts the drive to the
//! safe state for the next tick (bit 1). A restart frame (flag bit 1) brings the wing to rest
//! and is tick 0.

use super::frame::{
    DriveFrame, MALFORMED_CRC, MALFORMED_FRAMING, MALFORMED_LONG, MALFORMED_MAGIC, MALFORMED_SHORT,
    STATUS_DIVERGED, STATUS_LIMIT, STATUS_MALFORMED, STATUS_WATCHDOG, STATUS_WRONG_TICK,
    SensorFrame,
};
use crate::model::DriveValue;
use serde::{Deserialize, Serialize};

/// How the wing's time relates to the board's frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Frames are applied as they arrive; one sensor frame per control tick.
    #[default]
    WallClock,
    /// The wing integrates tick k when the frame for tick k arrives, and answers it.
    Lockstep,
}

/// The session's constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    pub mode: Mode,
    /// Seconds without a valid frame before the watchdog acts (default 0.020).
    pub watchdog: f64,
    /// |u₀|, |u₁| above this is refused.
    pub max_drive: f64,
    /// |current| above this at a tick's end cuts the drive for the next tick, A.
    pub max_current: f64,
    /// Control ticks per second: the sensor frame's time is (tick + 1) / this.
    pub control_rate: f64,
}

/// What happened to the frames, by kind, since the session started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Counters {
    /// Every frame handed to the session.
    pub received: u64,
    /// Frames whose drive was applied (lockstep: ticks integrated).
    pub applied: u64,
    /// Lockstep repeats of tick k − 1, answered with the stored reply.
    pub repeated: u64,
    /// Disabled frames (drive off).
    pub disabled: u64,
    pub restarts: u64,
    pub short: u64,
    pub long: u64,
    pub bad_magic: u64,
    pub bad_crc: u64,
    /// Serial bytes that did not make a COBS packet.
    pub framing: u64,
    pub not_finite: u64,
    pub over_limit: u64,
    pub wrong_tick: u64,
    pub over_current: u64,
    pub watchdog_trips: u64,
    /// Lockstep: times the peer went quiet for the watchdog time.
    pub stalls: u64,
    pub diverged: u64,
    /// Sensor frames made (replies and, in wall clock, the periodic frames).
    pub sensor_frames: u64,
}

/// [`Counters`]' fields by name, in [`Counters::values`] order (the `/diagnostics` keys).
const COUNTER_NAMES: [&str; Counters::LEN] = [
    "received",
    "applied",
    "repeated",
    "disabled",
    "restarts",
    "short",
    "long",
    "bad_magic",
    "bad_crc",
    "framing",
    "not_finite",
    "over_limit",
    "wrong_tick",
    "over_current",
    "watchdog_trips",
    "stalls",
    "diverged",
    "sensor_frames",
];

impl Counters {
    pub const LEN: usize = 18;
    pub const NAMES: [&'static str; Self::LEN] = COUNTER_NAMES;

    /// Every counter, in [`Self::NAMES`] order.
    pub fn values(&self) -> [u64; Self::LEN] {
        [
            self.received,
            self.applied,
            self.repeated,
            self.disabled,
            self.restarts,
            self.short,
            self.long,
            self.bad_magic,
            self.bad_crc,
            self.framing,
            self.not_finite,
            self.over_limit,
            self.wrong_tick,
            self.over_current,
            self.watchdog_trips,
            self.stalls,
            self.diverged,
            self.sensor_frames,
        ]
    }

    /// The counters from [`Self::values`].
    pub fn from_values(v: [u64; Self::LEN]) -> Self {
        let [
            received,
            applied,
            repeated,
            disabled,
            restarts,
            short,
            long,
            bad_magic,
            bad_crc,
            framing,
            not_finite,
            over_limit,
            wrong_tick,
            over_current,
            watchdog_trips,
            stalls,
            diverged,
            sensor_frames,
        ] = v;
        Self {
            received,
            applied,
            repeated,
            disabled,
            restarts,
            short,
            long,
            bad_magic,
            bad_crc,
            framing,
            not_finite,
            over_limit,
            wrong_tick,
            over_current,
            watchdog_trips,
            stalls,
            diverged,
            sensor_frames,
        }
    }

    /// Frames refused for what they hold or how they arrived.
    pub fn refused(&self) -> u64 {
        self.short
            + self.long
            + self.bad_magic
            + self.bad_crc
            + self.framing
            + self.not_finite
            + self.over_limit
            + self.wrong_tick
    }
}

/// What the caller must do with a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Lockstep: integrate one tick with `drive` (from rest first if `restart`), then call
    /// [`Session::finish_tick`], whose frame is the answer.
    Step { drive: DriveValue, restart: bool },
    /// Wall clock: hold `drive` from the next physics step on (from rest first if `restart`).
    Apply { drive: DriveValue, restart: bool },
    /// Answer with this frame; nothing else changes.
    Reply(SensorFrame),
    /// Neither apply nor answer (the frame failed its length, magic or CRC; in wall clock any
    /// refused frame).
    Ignore,
}

/// Things worth telling the world (the node: `~/command_status`, `/diagnostics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Notices {
    /// Wall clock: the watchdog has just tripped; the drive is at its safe state.
    pub watchdog_tripped: bool,
    /// A valid frame came after a trip or a stall.
    pub resumed: bool,
    /// Lockstep: no valid frame for the watchdog time; the wing waits.
    pub stalled: bool,
    pub restarted: bool,
    /// The current limit has just cut the drive.
    pub over_current: bool,
}

impl Notices {
    pub fn any(&self) -> bool {
        self.watchdog_tripped || self.resumed || self.stalled || self.restarted || self.over_current
    }

    fn merge(&mut self, o: Notices) {
        self.watchdog_tripped |= o.watchdog_tripped;
        self.resumed |= o.resumed;
        self.stalled |= o.stalled;
        self.restarted |= o.restarted;
        self.over_current |= o.over_current;
    }
}

/// The session's answer to a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    pub action: Action,
    pub notices: Notices,
    /// The frame passed every check (UDP: its sender becomes the peer answered).
    pub valid: bool,
}

/// What a finished tick measured, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickReadings {
    /// φ as the encoder reads it.
    pub phi: f64,
    pub theta: f64,
    pub psi: f64,
    pub current: f64,
    pub lift: f64,
    pub torque: f64,
    /// The state diverged during the tick and was reset.
    pub diverged: bool,
}

/// The drive's safe state: zero torque, zero volts on both channels.
pub const SAFE: DriveValue = DriveValue {
    u0: 0.0,
    u1: 0.0,
    du0: 0.0,
    du1: 0.0,
};

/// The reply before any tick has completed: tick 2⁶⁴ − 1, the wing at rest.
const NO_TICK_YET: u64 = u64::MAX;

/// The state machine.
#[derive(Debug, Clone)]
pub struct Session {
    config: SessionConfig,
    counters: Counters,
    /// The tick the next integration is (lockstep: the frame awaited).
    next_tick: u64,
    last_reply: SensorFrame,
    /// Status bits of events since the last sensor frame.
    pending: u32,
    seq_applied: u32,
    /// The drive in force (wall clock) or for the tick being integrated (lockstep).
    drive: DriveValue,
    last_valid: Option<f64>,
    tripped: bool,
    stalled: bool,
    /// The current limit cut the drive; cleared by the next valid frame (wall clock) or after
    /// one tick (lockstep).
    cut: bool,
}

impl Session {
    pub fn new(config: SessionConfig) -> Self {
        Self {
            config,
            counters: Counters::default(),
            next_tick: 0,
            last_reply: SensorFrame {
                tick: NO_TICK_YET,
                ..SensorFrame::default()
            },
            pending: 0,
            seq_applied: 0,
            drive: SAFE,
            last_valid: None,
            tripped: false,
            stalled: false,
            cut: false,
        }
    }

    pub fn config(&self) -> &SessionConfig {
        &self.config
    }
    /// New limits (the actuator's parameters changed) from the next frame and tick on.
    pub fn set_limits(&mut self, max_drive: f64, max_current: f64) {
        self.config.max_drive = max_drive;
        self.config.max_current = max_current;
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    /// The tick the next integration completes.
    pub fn next_tick(&self) -> u64 {
        self.next_tick
    }
    /// The drive in force.
    pub fn drive(&self) -> DriveValue {
        self.drive
    }
    /// The last sensor frame made.
    pub fn last_reply(&self) -> &SensorFrame {
        &self.last_reply
    }
    /// Wall clock: the watchdog holds the drive safe.
    pub fn tripped(&self) -> bool {
        self.tripped
    }

    /// A frame of `bytes` arrived at `now` (s).
    pub fn receive(&mut self, bytes: &[u8], now: f64) -> Received {
        self.counters.received += 1;
        let refused = |s: &mut Self, bit: u32| {
            s.pending |= bit;
            let action = match s.config.mode {
                Mode::Lockstep => Action::Reply(s.reply_with_pending()),
                Mode::WallClock => Action::Ignore,
            };
            Received {
                action,
                notices: Notices::default(),
                valid: false,
            }
        };
        let frame = match DriveFrame::decode(bytes) {
            Ok(f) => f,
            Err(e) => {
                self.count_malformed(e.code());
                return Received {
                    action: Action::Ignore,
                    notices: Notices::default(),
                    valid: false,
                };
            }
        };
        if frame.enabled() {
            if !(frame.u0.is_finite() && frame.u1.is_finite()) {
                self.counters.not_finite += 1;
                return refused(self, STATUS_MALFORMED);
            }
            let max = self.config.max_drive;
            if frame.u0.abs() > max || frame.u1.abs() > max {
                self.counters.over_limit += 1;
                return refused(self, STATUS_LIMIT);
            }
        }
        let restart = frame.restart();
        if self.config.mode == Mode::Lockstep && !restart && frame.tick != self.next_tick {
            if self.next_tick > 0 && frame.tick == self.next_tick - 1 {
                self.counters.repeated += 1;
                self.last_valid = Some(now);
                let notices = Notices {
                    resumed: std::mem::take(&mut self.stalled),
                    ..Notices::default()
                };
                return Received {
                    action: Action::Reply(self.last_reply),
                    notices,
                    valid: true,
                };
            }
            self.counters.wrong_tick += 1;
            return refused(self, STATUS_WRONG_TICK);
        }
        // Taken.
        let mut notices = Notices::default();
        if restart {
            self.counters.restarts += 1;
            self.next_tick = 0;
            self.last_reply = SensorFrame {
                tick: NO_TICK_YET,
                ..SensorFrame::default()
            };
            self.cut = false;
            notices.restarted = true;
        }
        if self.tripped || self.stalled {
            notices.resumed = true;
        }
        self.tripped = false;
        self.stalled = false;
        self.last_valid = Some(now);
        self.seq_applied = frame.seq;
        if !frame.enabled() {
            self.counters.disabled += 1;
        }
        let cut = self.cut && self.config.mode == Mode::Lockstep;
        self.cut = false;
        self.drive = if frame.enabled() && !cut {
            DriveValue::held(frame.u0, frame.u1)
        } else {
            SAFE
        };
        self.counters.applied += 1;
        let action = match self.config.mode {
            Mode::Lockstep => Action::Step {
                drive: self.drive,
                restart,
            },
            Mode::WallClock => Action::Apply {
                drive: self.drive,
                restart,
            },
        };
        Received {
            action,
            notices,
            valid: true,
        }
    }

    /// Bytes on a serial line that did not make a packet (a COBS error): counted, flagged as
    /// malformed in the next reply, never answered.
    pub fn framing_error(&mut self) {
        self.malformed(MALFORMED_FRAMING);
    }

    /// A frame that failed to decode as `code` (`MALFORMED_*`; how a rerun feeds back what a
    /// recording says arrived): counted, flagged in the next reply, never answered.
    pub fn malformed(&mut self, code: u8) {
        self.counters.received += 1;
        self.count_malformed(code);
    }

    fn count_malformed(&mut self, code: u8) {
        let c = &mut self.counters;
        match code {
            MALFORMED_SHORT => c.short += 1,
            MALFORMED_LONG => c.long += 1,
            MALFORMED_MAGIC => c.bad_magic += 1,
            MALFORMED_CRC => c.bad_crc += 1,
            _ => c.framing += 1,
        }
        self.pending |= STATUS_MALFORMED;
    }

    /// Wall clock: the watchdog trips now, whatever the time (a rerun replays a recorded trip
    /// at its step instead of timing it). Nothing if it has tripped already.
    pub fn trip(&mut self) -> Notices {
        if self.config.mode != Mode::WallClock || self.tripped {
            return Notices::default();
        }
        self.tripped = true;
        self.drive = SAFE;
        self.counters.watchdog_trips += 1;
        Notices {
            watchdog_tripped: true,
            ..Notices::default()
        }
    }

    /// Lockstep: the peer has been quiet for the watchdog time (reported once).
    pub fn stalled(&self) -> bool {
        self.stalled
    }

    /// When the watchdog acts if no valid frame comes first (s, the clock of [`Self::receive`]):
    /// the instant a caller waiting on its link should wake at and [`Self::poll`]. None before
    /// the first valid frame and once it has acted (tripped; lockstep: reported the stall).
    pub fn deadline(&self) -> Option<f64> {
        let since = self.last_valid?;
        let acted = match self.config.mode {
            Mode::WallClock => self.tripped,
            Mode::Lockstep => self.stalled,
        };
        (!acted).then_some(since + self.config.watchdog)
    }

    /// The watchdog at `now` (s): call at least once per control tick. Wall clock: a trip puts
    /// the drive safe (apply [`Session::drive`]); lockstep: a stall is reported once.
    pub fn poll(&mut self, now: f64) -> Notices {
        let mut n = Notices::default();
        // Armed by the first valid frame: before it the drive is safe and no board is late.
        let Some(since) = self.last_valid else {
            return n;
        };
        if now < since + self.config.watchdog {
            return n;
        }
        match self.config.mode {
            Mode::WallClock if !self.tripped => n = self.trip(),
            Mode::Lockstep if !self.stalled => {
                self.stalled = true;
                self.counters.stalls += 1;
                n.stalled = true;
            }
            _ => {}
        }
        n
    }

    /// A control tick has been integrated: its sensor frame (lockstep: the answer to the
    /// frame that started it; wall clock: to send to the peer), with the pending status bits.
    /// Also returns whether the current limit has cut the drive (apply [`Session::drive`]).
    pub fn finish_tick(&mut self, r: &TickReadings) -> (SensorFrame, Notices) {
        let mut notices = Notices::default();
        if r.diverged {
            self.counters.diverged += 1;
            self.pending |= STATUS_DIVERGED;
        }
        if r.current.abs() > self.config.max_current {
            self.counters.over_current += 1;
            self.pending |= STATUS_LIMIT;
            self.cut = true;
            self.drive = SAFE;
            notices.over_current = true;
        }
        let tick = self.next_tick;
        let frame = SensorFrame {
            seq: self.seq_applied,
            tick,
            time: (tick as f64 + 1.0) / self.config.control_rate,
            phi: r.phi,
            theta: r.theta,
            psi: r.psi,
            current: r.current,
            lift: r.lift,
            torque: r.torque,
            status: self.take_status(),
        };
        self.next_tick += 1;
        self.last_reply = frame;
        self.counters.sensor_frames += 1;
        (frame, notices)
    }

    fn take_status(&mut self) -> u32 {
        let s = self.pending
            | if self.tripped && self.config.mode == Mode::WallClock {
                STATUS_WATCHDOG
            } else {
                0
            };
        self.pending = 0;
        s
    }

    /// The last reply with the status bits pending now (a refused frame's answer).
    fn reply_with_pending(&mut self) -> SensorFrame {
        self.counters.sensor_frames += 1;
        SensorFrame {
            status: self.take_status(),
            ..self.last_reply
        }
    }
}

/// [`Notices`] accumulated over several calls.
impl std::ops::BitOrAssign for Notices {
    fn bitor_assign(&mut self, rhs: Self) {
        self.merge(rhs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_round_trip_through_their_values_in_name_order() {
        let v: [u64; Counters::LEN] = std::array::from_fn(|i| 10 + i as u64);
        let c = Counters::from_values(v);
        assert_eq!(c.values(), v);
        assert_eq!((c.received, c.sensor_frames), (10, 27));
        assert_eq!(Counters::NAMES[8], "bad_crc");
        assert_eq!(c.bad_crc, 18);
    }
}
