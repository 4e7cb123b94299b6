//! A recording of the node's shape with a board in the loop, for the rerun tests: a real rig
//! (`hil::Rig`, the hummingbird's DC motor at a 1 kHz control rate) fed a drive frame a tick as
//! the node's HIL loop feeds it, without a link or a clock: every drive frame received
//! (`~/drive`, with its arrival step), every sensor frame made (`~/sensors`), a sample every
//! `every` steps, each wingbeat summary as it completes, the statuses of resets and watchdog
//! trips, and the `flapwing` metadata record with its `hil` key, so that `replay --to-node`
//! reproduces it exactly; and ways to spoil it.

// Also loaded by tests that include tests/common (and by examples/hil_recording.rs, which has none).
#[allow(clippy::duplicate_mod)]
#[path = "../common/hummingbird.rs"]
mod hummingbird;

use flapwing::bag::RUN_METADATA;
use flapwing::bag::writer::{BagOptions, BagWriter, Compression, cdr_bytes};
use flapwing::hil::frame::{DECODED, DriveFrame, FLAG_ENABLE, FLAG_RESTART, MALFORMED_SHORT};
use flapwing::hil::runtime::DriveRecord;
use flapwing::hil::{HilConfig, Mode, Rig, convert as hconv};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs as m;
use flapwing::msgs::convert::{self, Frames};
use flapwing::msgs::run_info::{RunInfo, run_metadata};
use flapwing::msgs::streams::Stream;
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::io::{Seek, Write};

/// 2027-01-01T00:00:00Z.
const T0: i64 = 1_798_761_600_000_000_000;

/// What to write, and what to spoil.
#[derive(Debug, Clone)]
pub struct HilLike {
    /// Control ticks (1 ms each), a drive frame each.
    pub ticks: u64,
    pub mode: Mode,
    /// A sample every this many steps.
    pub every: u64,
    /// Ticks whose frame comes after one that did not decode (at the same step).
    pub malformed: Vec<u64>,
    /// Wall clock: ticks without a frame (the drive held).
    pub silent: Vec<u64>,
    /// Wall clock: ticks at whose start the watchdog trips (a `hil` status recorded).
    pub trips: Vec<u64>,
    /// Ticks at whose start the wing is reset (a `reset` status recorded).
    pub resets: Vec<u64>,
    /// Drive frames recorded one after the other swapped (out of step order: each logged at the
    /// other's time), by frame number.
    pub swap: Option<usize>,
    /// Chunks closed every this many ticks.
    pub chunk_every: u64,
    pub compression: Compression,
}

impl Default for HilLike {
    fn default() -> Self {
        Self {
            ticks: 1500,
            mode: Mode::Lockstep,
            every: 20,
            malformed: Vec::new(),
            silent: Vec::new(),
            trips: Vec::new(),
            resets: Vec::new(),
            swap: None,
            chunk_every: 50,
            compression: Compression::Zstd,
        }
    }
}

fn sine(k: u64) -> f64 {
    10.0 * (std::f64::consts::TAU * 34.0 * k as f64 * 1e-3).sin()
}

/// The rig the recording is made with, and its configuration as the metadata gives it.
fn rig(mode: Mode) -> (Rig, WingParameters, EngineConfig, String) {
    let (params, drive) = hummingbird::hummingbird_dc(1000.0);
    let config = HilConfig {
        mode,
        ..Default::default()
    };
    let engine_config = EngineConfig::default();
    let engine = Engine::with_drive(WingModel::new(params).expect("model"), engine_config, drive)
        .expect("engine");
    let hil = serde_json::json!({ "link": "udp://127.0.0.1:0", "config": config, "drive": drive });
    let rig = Rig::new(engine, config).expect("rig");
    (rig, params, engine_config, hil.to_string())
}

/// The recording's topics, in `Writer::ids` order.
const STREAMS: [Stream; 7] = [
    Stream::State,
    Stream::Aero,
    Stream::Power,
    Stream::Wingbeat,
    Stream::CommandStatus,
    Stream::Drive,
    Stream::Sensors,
];
const STATE: usize = 0;
const WINGBEAT: usize = 3;
const STATUS: usize = 4;
const DRIVE: usize = 5;
const SENSORS: usize = 6;

struct Writer<W: Write + Seek> {
    bag: BagWriter<W>,
    ids: Vec<flapwing::bag::writer::TopicId>,
    frames: Frames,
    step_ns: f64,
    written: usize,
    /// A drive frame held back to be written after the next (`swap`).
    held: Option<(i64, Vec<u8>)>,
    drives: usize,
    swap: Option<usize>,
}

impl<W: Write + Seek> Writer<W> {
    fn write(&mut self, k: usize, t: i64, data: &[u8]) {
        self.bag
            .write(self.ids[k], t as u64, t as u64, data)
            .expect("write");
        self.written += 1;
    }

    /// The simulated instant of a step, as a wall-clock stamp.
    fn stamp(&self, step: u64) -> i64 {
        T0 + (step as f64 * self.step_ns).round() as i64
    }

    fn drive(&mut self, r: &DriveRecord) {
        let data = cdr_bytes(&hconv::drive_sample(r)).expect("cdr");
        let n = self.drives;
        self.drives += 1;
        if self.swap == Some(n) {
            self.held = Some((r.arrival_ns, data));
            return;
        }
        // The reader gives log-time order: the two swap their log times too.
        match self.held.take() {
            Some((t, d)) => {
                self.write(DRIVE, t, &data);
                self.write(DRIVE, r.arrival_ns, &d);
            }
            None => self.write(DRIVE, r.arrival_ns, &data),
        }
    }

    fn sensor(&mut self, f: &flapwing::hil::SensorFrame, t: i64) {
        let msg = hconv::sensor_msg(f, t, &self.frames.body);
        self.write(SENSORS, t, &cdr_bytes(&msg).expect("cdr"));
    }

    fn status(&mut self, st: &m::CommandStatus, t: i64) {
        self.write(STATUS, t, &cdr_bytes(st).expect("cdr"));
    }

    /// What the node publishes of a step: the wingbeat it completed, the sample every `every`.
    fn step(
        &mut self,
        e: StepEvent<flapwing::realtime::CompletedWingbeat>,
        engine: &Engine,
        every: u64,
    ) {
        let t = self.stamp(engine.step_index());
        if let StepEvent::Wingbeat(c) = e {
            let w = c.summarize(engine.completed_samples());
            let msg = convert::wingbeat(&w, t, &self.frames);
            self.write(WINGBEAT, t, &cdr_bytes(&msg).expect("cdr"));
        }
        if engine.step_index().is_multiple_of(every) {
            let s = engine.sample();
            let f = &self.frames;
            let msgs = [
                cdr_bytes(&convert::wing_state(&s, t, f)).expect("cdr"),
                cdr_bytes(&convert::wing_aero(&s, t, f)).expect("cdr"),
                cdr_bytes(&convert::wing_power(&s, t, f)).expect("cdr"),
            ];
            for (k, data) in msgs.iter().enumerate() {
                self.write(STATE + k, t, data);
            }
        }
    }
}

/// Writes the recording; the number of messages written.
pub fn write<W: Write + Seek>(w: W, o: &HilLike) -> usize {
    let (mut rig, params, config, hil) = rig(o.mode);
    let options = BagOptions {
        compression: o.compression,
        ..BagOptions::default()
    };
    let mut bag = BagWriter::new(w, options).expect("writer");
    let info = RunInfo {
        source: "node",
        node: "/flapwing",
        params: &params,
        engine: Some(&config),
        extra: vec![("hil", hil)],
    };
    bag.write_metadata(RUN_METADATA, run_metadata(&info))
        .expect("metadata");
    let ids = STREAMS
        .iter()
        .map(|s| {
            bag.add_topic(&s.topic("/flapwing"), s.type_name(), s.qos())
                .expect("topic")
        })
        .collect();
    let spt = u64::from(rig.engine().steps_per_tick());
    let mut w = Writer {
        bag,
        ids,
        frames: Frames::new("flapwing"),
        step_ns: rig.engine().step_seconds() * 1e9,
        written: 0,
        held: None,
        drives: 0,
        swap: o.swap,
    };
    let lockstep = o.mode == Mode::Lockstep;
    for k in 0..o.ticks {
        let tick_start = rig.engine().step_index();
        let t = w.stamp(tick_start);
        if o.resets.contains(&k) {
            rig.engine_mut().reset();
            let st = m::CommandStatus {
                header: convert::header(t, ""),
                accepted: true,
                source: "reset".into(),
                applied_at_step: tick_start,
                coefficients: rig.engine().coefficients().into(),
                ..Default::default()
            };
            w.status(&st, t);
        }
        // Wall clock: the frame arrives some steps into its tick, the trip at the tick's start.
        let arrival = if lockstep { 0 } else { k % spt };
        let mut frames = Vec::new();
        if o.malformed.contains(&k) {
            frames.push((arrival, None));
        }
        if !o.silent.contains(&k) {
            let flags = FLAG_ENABLE | if k == 0 { FLAG_RESTART } else { 0 };
            let f = DriveFrame {
                seq: k as u32,
                tick: if lockstep { k } else { 0 },
                u0: sine(k),
                u1: 0.0,
                flags,
            };
            frames.push((arrival, Some(f)));
        }
        let mut frames = frames.into_iter().enumerate().peekable();
        for j in 0..spt {
            let step = rig.engine().step_index();
            if !lockstep && j == 0 && o.trips.contains(&k) {
                let ts = w.stamp(step) + 9;
                rig.trip();
                let st = m::CommandStatus {
                    header: convert::header(ts, ""),
                    accepted: false,
                    source: "hil".into(),
                    field: "watchdog".into(),
                    reason: "no valid frame: the drive is in its safe state".into(),
                    applied_at_step: step,
                    coefficients: rig.engine().coefficients().into(),
                };
                // A trip at a step comes after the frames stamped before it.
                while let Some((n, (_, f))) = frames.next_if(|(_, (a, _))| *a == j) {
                    arrive(&mut w, &mut rig, step, n, f, o.every);
                }
                w.status(&st, ts);
            }
            while let Some((n, (_, f))) = frames.next_if(|(_, (a, _))| *a == j) {
                arrive(&mut w, &mut rig, step, n, f, o.every);
            }
            if lockstep {
                break;
            }
            let (frame, e, _) = rig.advance();
            w.step(e, rig.engine(), o.every);
            if let Some(f) = frame {
                let t = w.stamp(rig.engine().step_index());
                w.sensor(&f, t);
            }
        }
        if (k + 1).is_multiple_of(o.chunk_every) {
            w.bag.flush().expect("flush");
        }
    }
    w.bag.finish().expect("finish");
    w.written
}

/// A frame arrives at `step` (the `n`th of its step): recorded, then fed to the rig (None: one
/// that did not decode).
fn arrive<W: Write + Seek>(
    w: &mut Writer<W>,
    rig: &mut Rig,
    step: u64,
    n: usize,
    frame: Option<DriveFrame>,
    every: u64,
) {
    let r = DriveRecord {
        arrival_ns: w.stamp(step) + 1 + n as i64,
        step,
        frame: frame.unwrap_or_default(),
        malformed: if frame.is_some() {
            DECODED
        } else {
            MALFORMED_SHORT
        },
    };
    w.drive(&r);
    if frame.is_none() {
        rig.on_malformed(r.malformed);
        return;
    }
    let now = r.arrival_ns as f64 * 1e-9;
    let h = rig.on_frame_with(&r.frame.encode(), now, |e, engine| w.step(e, engine, every));
    if let Some(reply) = h.reply {
        let t = w.stamp(rig.engine().step_index());
        w.sensor(&reply, t);
    }
}

/// The recording in memory.
pub fn bytes(o: &HilLike) -> Vec<u8> {
    let mut c = std::io::Cursor::new(Vec::new());
    write(&mut c, o);
    c.into_inner()
}
