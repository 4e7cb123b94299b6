//! The node's loop with a board in it (issue 12 §3). On its thread it owns the [`Rig`] (the
//! engine, the session's rules, the encoder) and the link, because the link is its clock: in
//! lockstep a drive frame starts the tick it answers; in wall clock the loop waits on the link
//! until the next control tick is due, so that a frame is taken the moment it arrives and
//! holds from the next physics step (and a watchdog deadline before the tick ends the wait
//! there, so the drive goes safe at the deadline). It takes the node's controls and hands out samples,
//! wingbeats and statuses through the same [`Ports`] as the paced loop, and every drive frame
//! received and sensor frame made through its own ring (the recorder, `~/sensors`). Rings and
//! buffers are allocated before it starts; a frame allocates nothing.

use super::frame::{DECODED, DRIVE_FRAME_LEN, DriveFrame, MALFORMED_FRAMING, SensorFrame};
use super::link::{Incoming, Link};
use super::rig::{Handled, Rig};
use super::session::{Counters, Mode, Notices};
use crate::realtime::control::{Change, Control, Rejection, Source, source_of};
use crate::realtime::pacing::LoopStats;
use crate::realtime::runtime::Ports;
use rtrb::{Consumer, Producer, RingBuffer};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A drive frame as it arrived, for the recording (`~/drive`) and a rerun.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveRecord {
    /// When it arrived, ns since the Unix epoch.
    pub arrival_ns: i64,
    /// The engine's step count when it was taken: in wall clock its drive holds from this step
    /// on; in lockstep it starts the tick that begins here.
    pub step: u64,
    /// The frame (zeros if it did not decode).
    pub frame: DriveFrame,
    /// `frame::DECODED`, or the `MALFORMED_*` kind it failed as.
    pub malformed: u8,
}

/// What the loop hands the publisher besides the paced loop's outputs, in the order it
/// happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HilEvent {
    Drive(DriveRecord),
    /// A sensor frame made (sent to the peer, if there is one yet), stamped like every
    /// message of the node (simulated time in lockstep).
    Sensor {
        stamp_ns: i64,
        frame: SensorFrame,
    },
}

/// Room for this many events between two drains of the publisher (10 kHz for a second).
pub const EVENT_RING: usize = 16_384;

/// The link's figures for `/diagnostics` and the exit summary (atomics only: the loop writes,
/// the node reads).
#[derive(Debug, Default)]
pub struct HilTelemetry {
    counters: [AtomicU64; Counters::LEN],
    pub tripped: AtomicBool,
    pub stalled: AtomicBool,
    /// Events that did not fit in the ring (lost for the recording and `~/sensors`).
    pub events_dropped: AtomicU64,
    /// Sensor frames the link failed to send.
    pub send_errors: AtomicU64,
    /// The simulated time at the end of the last tick, ns (lockstep: `/clock`).
    pub sim_ns: AtomicI64,
    /// Ticks completed.
    pub ticks: AtomicU64,
}

impl HilTelemetry {
    /// The session's counters as last stored.
    pub fn counters(&self) -> Counters {
        Counters::from_values(std::array::from_fn(|i| {
            self.counters[i].load(Ordering::Relaxed)
        }))
    }

    fn store(&self, c: &Counters) {
        for (a, v) in self.counters.iter().zip(c.values()) {
            a.store(v, Ordering::Relaxed);
        }
    }
}

/// How the HIL loop runs.
#[derive(Debug, Clone, Copy)]
pub struct HilLoopConfig {
    /// Wall-clock publish rate of the samples (state, aero, power, /tf), Hz.
    pub publish_rate: f64,
}

/// The loop, ready to run on its thread.
pub struct HilLoop {
    rig: Rig,
    link: Box<dyn Link + Send>,
    ports: Ports,
    events: Producer<HilEvent>,
    hil: Arc<HilTelemetry>,
    stop: Arc<AtomicBool>,
    publish_period: Duration,
    last_publish: Instant,
    origin: Instant,
    stats: LoopStats,
    /// Simulated time at the end of the last completed tick, ns (0 before the first).
    tick_end_ns: i64,
    /// A received frame, copied out of the link's buffer (one byte more than a frame, so that
    /// a long one is still seen as long).
    frame_buf: [u8; DRIVE_FRAME_LEN + 1],
}

/// The note of each HIL event on `~/command_status`.
fn notice_statuses(n: &Notices) -> impl Iterator<Item = (Source, Option<Rejection>)> {
    let hil = |event, note| Source::Hil { event, note };
    [
        (n.restarted).then(|| {
            (
                hil(
                    "restart",
                    "restart frame: the wing is back at rest and this frame is tick 0",
                ),
                None,
            )
        }),
        (n.watchdog_tripped).then(|| {
            let note =
                "no valid drive frame within the watchdog time: the drive is in its safe state";
            (hil("watchdog", note), Some(Rejection::Hil(note)))
        }),
        (n.stalled).then(|| {
            let note = "lockstep: no drive frame within the watchdog time; the wing waits";
            (hil("stalled", note), Some(Rejection::Hil(note)))
        }),
        (n.resumed).then(|| {
            (
                hil(
                    "resumed",
                    "valid drive frames again: the board drives the wing",
                ),
                None,
            )
        }),
        (n.over_current).then(|| {
            let note =
                "the actuator's current went over max_current: the drive is cut to its safe state";
            (hil("max_current", note), Some(Rejection::Hil(note)))
        }),
    ]
    .into_iter()
    .flatten()
}

impl HilLoop {
    /// The loop over `rig` and `link`, with the paced loop's ports; returns it with the
    /// consumer of its events.
    pub fn new(
        rig: Rig,
        link: Box<dyn Link + Send>,
        ports: Ports,
        config: HilLoopConfig,
        hil: Arc<HilTelemetry>,
        stop: Arc<AtomicBool>,
    ) -> (Self, Consumer<HilEvent>) {
        let (tx, rx) = RingBuffer::new(EVENT_RING);
        let now = Instant::now();
        let l = Self {
            rig,
            link,
            ports,
            events: tx,
            hil,
            stop,
            publish_period: Duration::from_secs_f64(1.0 / config.publish_rate.max(1e-3)),
            last_publish: now,
            origin: now,
            stats: LoopStats::new(),
            tick_end_ns: 0,
            frame_buf: [0; DRIVE_FRAME_LEN + 1],
        };
        (l, rx)
    }

    /// Seconds since the loop was made (the session's clock).
    fn now(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }

    fn wall_ns(&self) -> i64 {
        self.ports.wall_ns()
    }

    fn push(&mut self, e: HilEvent) {
        if self.events.push(e).is_err() {
            self.hil.events_dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The node's controls waiting at this tick boundary. In lockstep the board paces the
    /// wing: pause and resume are refused (pause the board).
    fn controls(&mut self) {
        while let Some(c) = self.ports.pop_control() {
            self.control(c);
        }
    }

    fn control(&mut self, c: Control) {
        let lockstep = self.rig.mode() == Mode::Lockstep;
        if lockstep && matches!(c.change, Change::Pause | Change::Resume) {
            let step = self.rig.engine().step_index();
            let why = "in lockstep the board's frames pace the wing: pause the board instead";
            self.ports.status(
                self.rig.engine(),
                c.ticket,
                source_of(&c.change),
                Some(Rejection::Hil(why)),
                step,
            );
            return;
        }
        self.ports.apply(self.rig.engine_mut(), c);
        if let Change::Parameter(s) = c.change
            && matches!(s, crate::config::parameters::Setting::Actuator(..))
        {
            self.rig.sync_limits();
        }
    }

    fn notices(&mut self, n: Notices, step: u64) {
        if !n.any() {
            return;
        }
        for (source, error) in notice_statuses(&n) {
            self.ports.status(self.rig.engine(), 0, source, error, step);
        }
    }

    /// A sensor frame made: to the peer, and to the publisher.
    fn sensor(&mut self, frame: SensorFrame) {
        if self.link.send(&frame.encode()).is_err() {
            self.hil.send_errors.fetch_add(1, Ordering::Relaxed);
        }
        let stamp_ns = self.ports.stamp_ns();
        self.push(HilEvent::Sensor { stamp_ns, frame });
    }

    fn sim_ns(seconds: f64) -> i64 {
        (seconds * 1e9).round() as i64
    }

    /// The frame in `frame_buf[..len]` arrived.
    fn take_frame(&mut self, len: usize) {
        let now = self.now();
        let arrival_ns = self.wall_ns();
        let step = self.rig.engine().step_index();
        let bytes = self.frame_buf;
        let bytes = &bytes[..len];
        let (frame, malformed) = match DriveFrame::decode(bytes) {
            Ok(f) => (f, DECODED),
            Err(e) => (DriveFrame::default(), e.code()),
        };
        self.push(HilEvent::Drive(DriveRecord {
            arrival_ns,
            step,
            frame,
            malformed,
        }));
        let lockstep = self.rig.mode() == Mode::Lockstep;
        // In lockstep every message of the tick is stamped with its simulated time.
        let base_ns = if frame.restart() { 0 } else { self.tick_end_ns };
        let step_ns = self.rig.engine().step_seconds() * 1e9;
        let mut steps = 0u32;
        let (rig, ports) = (&mut self.rig, &mut self.ports);
        let (publish_period, last_publish) = (self.publish_period, &mut self.last_publish);
        let h: Handled = rig.on_frame_with(bytes, now, |event, engine| {
            steps += 1;
            if lockstep {
                ports.set_sim_stamp(Some(base_ns + (f64::from(steps) * step_ns).round() as i64));
            }
            ports.step_event(engine, event);
            if last_publish.elapsed() >= publish_period {
                *last_publish = Instant::now();
                ports.push_sample(engine);
            }
        });
        if h.valid {
            self.link.accept_sender();
        }
        if let Some(reply) = h.reply {
            if steps > 0 {
                self.tick_end(reply.time);
            }
            self.sensor(reply);
        }
        self.notices(h.notices, step);
    }

    /// A tick is complete at simulated time `seconds`.
    fn tick_end(&mut self, seconds: f64) {
        self.tick_end_ns = Self::sim_ns(seconds);
        if self.rig.mode() == Mode::Lockstep {
            self.ports.set_sim_stamp(Some(self.tick_end_ns));
        }
        self.hil.sim_ns.store(self.tick_end_ns, Ordering::Relaxed);
        self.hil.ticks.fetch_add(1, Ordering::Relaxed);
    }

    /// Bytes that did not make a packet on a serial line.
    fn framing(&mut self) {
        let record = DriveRecord {
            arrival_ns: self.wall_ns(),
            step: self.rig.engine().step_index(),
            frame: DriveFrame::default(),
            malformed: MALFORMED_FRAMING,
        };
        self.rig.on_framing_error();
        self.push(HilEvent::Drive(record));
    }

    /// Waits up to `timeout` on the link and takes what came; false on a timeout.
    fn receive(&mut self, timeout: Duration) -> std::io::Result<bool> {
        let len = match self.link.recv(timeout)? {
            Incoming::Timeout => return Ok(false),
            Incoming::Framing(_) => {
                self.framing();
                return Ok(true);
            }
            Incoming::Frame(bytes) => {
                let n = bytes.len().min(self.frame_buf.len());
                self.frame_buf[..n].copy_from_slice(&bytes[..n]);
                n
            }
        };
        self.take_frame(len);
        Ok(true)
    }

    fn publish_figures(&mut self) {
        let t = self.ports.telemetry();
        t.set_progress(
            self.rig.engine().step_index(),
            self.hil.sim_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            &self.stats,
        );
        self.hil.store(self.rig.counters());
        self.hil
            .tripped
            .store(self.rig.session().tripped(), Ordering::Relaxed);
        self.hil
            .stalled
            .store(self.rig.session().stalled(), Ordering::Relaxed);
    }

    /// The session's watchdog deadline on the loop's clock, if it is armed.
    fn watchdog_deadline(&self) -> Option<Instant> {
        let d = self.rig.session().deadline()?;
        Some(self.origin + Duration::from_secs_f64(d.max(0.0)))
    }

    /// The watchdog looked at now (at its deadline: the trip or the stall is not left to the
    /// next tick).
    fn watchdog(&mut self) {
        let step = self.rig.engine().step_index();
        let n = self.rig.poll(self.now());
        self.notices(n, step);
    }

    /// Lockstep: the wing waits for each frame; between frames the controls are taken and the
    /// watchdog reports a stalled peer.
    fn run_lockstep(&mut self) -> std::io::Result<()> {
        let watchdog = self.rig.session().config().watchdog;
        let poll = Duration::from_secs_f64((watchdog / 4.0).clamp(1e-4, 1e-3));
        let mut last_figures = Instant::now();
        // No jitter to measure: the board sets the pace.
        while !self.stop.load(Ordering::Relaxed) {
            self.controls();
            let wait = match self.watchdog_deadline() {
                Some(d) => poll.min(d.saturating_duration_since(Instant::now())),
                None => poll,
            };
            let got = self.receive(wait)?;
            let now = Instant::now();
            if !got {
                self.watchdog();
            }
            self.ports.telemetry().ticks.fetch_add(1, Ordering::Relaxed);
            if now - last_figures >= Duration::from_millis(5) {
                last_figures = now;
                self.publish_figures();
            }
        }
        Ok(())
    }

    /// One control tick in wall clock: its steps, the watchdog looked at before each.
    fn wall_tick(&mut self) {
        let now = self.now();
        for _ in 0..self.rig.engine().steps_per_tick() {
            let step = self.rig.engine().step_index();
            let (frame, event, n) = self.rig.step(now);
            self.ports.step_event(self.rig.engine(), event);
            self.notices(n, step);
            if let Some(f) = frame {
                self.tick_end(f.time);
                self.sensor(f);
            }
        }
        if self.last_publish.elapsed() >= self.publish_period {
            self.last_publish = Instant::now();
            self.ports.push_sample(self.rig.engine());
        }
    }

    /// Wall clock: one tick per 1/control_rate of wall time; frames are taken as they arrive.
    fn run_wall_clock(&mut self) -> std::io::Result<()> {
        let rate = self.rig.session().config().control_rate;
        let tick = Duration::from_secs_f64(1.0 / rate);
        // More than 100 ms behind: give the backlog up rather than race through it.
        let max_behind = ((0.1 * rate).ceil() as u64).max(1);
        let mut next = Instant::now() + tick;
        let mut last_tick = Instant::now();
        let mut last_percentiles = last_tick;
        let mut late = false;
        while !self.stop.load(Ordering::Relaxed) {
            self.controls();
            // Frames until the tick is due; a watchdog deadline before it wakes the loop at
            // the deadline, so the drive goes safe then and not at the next tick.
            loop {
                let now = Instant::now();
                if now >= next {
                    break;
                }
                let deadline = self.watchdog_deadline().filter(|d| *d < next);
                if let Some(d) = deadline
                    && now >= d
                {
                    self.watchdog();
                    continue;
                }
                if !self.receive(deadline.unwrap_or(next) - now)? && deadline.is_none() {
                    break;
                }
            }
            let start = Instant::now();
            if start < next {
                continue;
            }
            self.stats.record(start - last_tick, tick, late);
            last_tick = start;
            self.ports.telemetry().ticks.fetch_add(1, Ordering::Relaxed);
            let behind = ((start - next).as_secs_f64() * rate) as u64;
            let ticks = if behind > max_behind {
                self.ports
                    .telemetry()
                    .rebases
                    .fetch_add(1, Ordering::Relaxed);
                next = start;
                1
            } else {
                1 + behind
            };
            for _ in 0..ticks {
                if self.ports.paused() {
                    self.watchdog();
                } else {
                    self.wall_tick();
                }
            }
            next += tick * ticks as u32;
            late = Instant::now() > next;
            self.publish_figures();
            if start - last_percentiles >= Duration::from_millis(500) {
                last_percentiles = start;
                self.ports.telemetry().set_percentiles(&self.stats);
            }
        }
        Ok(())
    }

    /// Runs until `stop` is set or the link fails; returns the rig, the loop statistics and
    /// the link's error, if it failed.
    pub fn run(mut self) -> (Rig, LoopStats, Option<std::io::Error>) {
        let telemetry = self.ports.telemetry().clone();
        telemetry.running.store(true, Ordering::Relaxed);
        // Wake-ups on time: the default 50 µs of timer slack is half a 10 kHz tick.
        // SAFETY: prctl on the calling thread with integer arguments.
        #[cfg(target_os = "linux")]
        unsafe {
            libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong);
        }
        let r = match self.rig.mode() {
            Mode::Lockstep => self.run_lockstep(),
            Mode::WallClock => self.run_wall_clock(),
        };
        self.publish_figures();
        telemetry.set_percentiles(&self.stats);
        telemetry.running.store(false, Ordering::Relaxed);
        if let Err(e) = &r {
            log::error!("hardware-in-the-loop link failed: {e}; the loop stops");
        }
        (self.rig, self.stats, r.err())
    }
}
