//! The node's HIL loop thread (`hil::runtime::HilLoop`) against a board over UDP on 127.0.0.1,
//! without DDS: what it hands the publisher is turned into a recorded run, exactly as the node
//! records it, and `replay --to-node`'s rerun must reproduce it bit for bit. Every wait is
//! bounded by what arrives, never by the wall clock's speed.

use flapwing::bag::rerun::{self, RecordedHil, RecordedRun};
use flapwing::config::parameters::{self, Value};
use flapwing::hil::convert;
use flapwing::hil::frame::{
    DriveFrame, FLAG_ENABLE, FLAG_RESTART, STATUS_LIMIT, STATUS_MALFORMED, STATUS_WATCHDOG,
    STATUS_WRONG_TICK, SensorFrame,
};
use flapwing::hil::runtime::{HilEvent, HilLoop, HilLoopConfig, HilTelemetry};
use flapwing::hil::{HilConfig, Mode, Rig, UdpLink};
use flapwing::model::{WingModel, WingParameters};
use flapwing::msgs::convert as mconv;
use flapwing::realtime::control::{Change, Control};
use flapwing::realtime::pacing::Rate;
use flapwing::realtime::runtime::{LoopOutputs, Ports, Telemetry};
use flapwing::realtime::{Engine, EngineConfig};
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod common;

/// A HIL loop on its thread over a fresh UDP port, with everything it hands out.
struct Running {
    wing: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<(Rig, std::io::Error)>,
    outputs: LoopOutputs,
    events: rtrb::Consumer<HilEvent>,
    controls: rtrb::Producer<Control>,
    /// Statuses taken while the loop runs.
    statuses: Vec<flapwing::msgs::CommandStatus>,
    parameter_events: Vec<flapwing::msgs::ParameterEvent>,
    params: WingParameters,
    engine: EngineConfig,
    hil: RecordedHil,
}

fn start(mode: Mode) -> Running {
    let (params, drive) = common::hummingbird::hummingbird_dc(1000.0);
    let config = HilConfig {
        mode,
        watchdog: 0.020,
        ..Default::default()
    };
    let engine_config = EngineConfig::default();
    let engine = Engine::with_drive(WingModel::new(params).unwrap(), engine_config, drive).unwrap();
    let rig = Rig::new(engine, config).unwrap();
    let link = UdpLink::bind("127.0.0.1:0".parse().unwrap()).expect("bind");
    let wing = link.local_addr().unwrap();
    let telemetry = Arc::new(Telemetry::default());
    let (ports, controls, outputs) = Ports::new(rig.engine(), Rate::Max, telemetry);
    let stop = Arc::new(AtomicBool::new(false));
    let (l, events) = HilLoop::new(
        rig,
        Box::new(link),
        ports,
        HilLoopConfig {
            publish_rate: 2000.0,
        },
        Arc::new(HilTelemetry::default()),
        stop.clone(),
    );
    let thread = std::thread::spawn(move || {
        let (rig, _, err) = l.run();
        (
            rig,
            err.unwrap_or_else(|| std::io::Error::other("stopped cleanly")),
        )
    });
    Running {
        wing,
        stop,
        thread,
        outputs,
        events,
        controls,
        statuses: Vec::new(),
        parameter_events: Vec::new(),
        params,
        engine: engine_config,
        hil: RecordedHil {
            link: format!("udp://{wing}"),
            config,
            drive,
        },
    }
}

impl Running {
    /// Sets an actuator parameter as the node's parameter callbacks do (recording its event),
    /// and waits (bounded) until the loop has answered.
    fn set_parameter(&mut self, name: &str, value: f64) -> flapwing::msgs::CommandStatus {
        let v = Value::Double(value);
        let change = Change::Parameter(parameters::setting(name, &v).expect("a setting"));
        self.parameter_events
            .push(mconv::parameter_event(0, "/flapwing", name, &v));
        let ticket = self.statuses.len() as u64 + 1;
        assert!(self.controls.push(Control { ticket, change }).is_ok());
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(60) {
            if let Ok(st) = self.outputs.statuses.pop() {
                let msg = mconv::command_status(&st);
                self.statuses.push(msg.clone());
                if st.ticket == ticket {
                    return msg;
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        panic!("the loop did not answer the change of {name}");
    }

    /// Stops the loop and records what it handed out, as the node's recorder would.
    fn finish(mut self) -> RecordedRun {
        self.stop.store(true, Ordering::Relaxed);
        let (_rig, why) = self.thread.join().expect("loop thread");
        assert_eq!(why.to_string(), "stopped cleanly");
        let frames = mconv::Frames::new("flapwing");
        let mut run = RecordedRun {
            params: self.params,
            engine: self.engine,
            hil: Some(self.hil),
            statuses: std::mem::take(&mut self.statuses),
            parameter_events: std::mem::take(&mut self.parameter_events),
            ..Default::default()
        };
        while let Ok(s) = self.outputs.samples.pop() {
            run.states
                .push(mconv::wing_state(&s.value, s.stamp_ns, &frames));
            run.aero
                .push(mconv::wing_aero(&s.value, s.stamp_ns, &frames));
            run.power
                .push(mconv::wing_power(&s.value, s.stamp_ns, &frames));
        }
        while let Some(w) = self.outputs.wingbeats.pop() {
            run.wingbeats
                .push(mconv::wingbeat(&w.value, w.stamp_ns, &frames));
        }
        while let Ok(st) = self.outputs.statuses.pop() {
            run.statuses.push(mconv::command_status(&st));
        }
        while let Ok(e) = self.events.pop() {
            match e {
                HilEvent::Drive(r) => run.drives.push(convert::drive_sample(&r)),
                HilEvent::Sensor { stamp_ns, frame } => {
                    run.sensors
                        .push(convert::sensor_msg(&frame, stamp_ns, &frames.body))
                }
            }
        }
        run
    }
}

/// The board's socket, and its exchange: a frame out, the reply for it back (resent when a
/// reply is lost; bounded).
struct Board {
    socket: UdpSocket,
    wing: SocketAddr,
}

impl Board {
    fn new(wing: SocketAddr) -> Self {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        Self { socket, wing }
    }

    fn send(&self, bytes: &[u8]) {
        self.socket.send_to(bytes, self.wing).unwrap();
    }

    fn recv(&self) -> Option<SensorFrame> {
        let mut buf = [0u8; 256];
        let n = self.socket.recv(&mut buf).ok()?;
        Some(SensorFrame::decode(&buf[..n]).expect("a sensor frame"))
    }

    /// Sends `bytes` until the reply `wanted` takes comes (at most 50 times). Other replies
    /// are late answers to a frame sent again (a busy machine): read past, not taken for this
    /// frame's.
    fn ask(&self, bytes: &[u8], wanted: impl Fn(&SensorFrame) -> bool) -> SensorFrame {
        for _ in 0..50 {
            self.send(bytes);
            while let Some(s) = self.recv() {
                if wanted(&s) {
                    return s;
                }
            }
        }
        panic!("no reply from the loop");
    }
}

fn volts(seq: u32, tick: u64, u0: f64, flags: u32) -> DriveFrame {
    DriveFrame {
        seq,
        tick,
        u0,
        u1: 0.0,
        flags,
    }
}

fn sine(k: u64) -> f64 {
    10.0 * (std::f64::consts::TAU * 34.0 * k as f64 * 1e-3).sin()
}

fn assert_rerun_identical(run: &RecordedRun) {
    let r = rerun::rerun(run).expect("rerun");
    for t in &r.topics {
        assert_eq!(
            (t.compared, t.identical),
            (t.recorded, t.recorded),
            "{}: {:?}",
            t.type_name,
            t.first_mismatch
        );
    }
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert!(r.reproduced(0.0));
}

#[test]
fn lockstep_over_udp_answers_every_rule_and_reruns_bit_for_bit() {
    let l = start(Mode::Lockstep);
    let board = Board::new(l.wing);
    let mut replies = Vec::new();
    let first = board.ask(
        &volts(0, 0, 0.0, FLAG_ENABLE | FLAG_RESTART).encode(),
        |s| s.tick == 0,
    );
    assert_eq!(first.tick, 0);
    replies.push(first);
    for k in 1..1500u64 {
        let f = volts(k as u32, k, sine(k), FLAG_ENABLE).encode();
        let s = board.ask(&f, |s| s.tick == k);
        replies.push(s);
        match k {
            // The reply lost: the same frame again is answered with the same bytes.
            300 => assert_eq!(board.ask(&f, |s| s.tick == k).encode(), s.encode()),
            // A frame for a tick ahead: refused, the last reply with bit 4.
            400 => {
                let r = board.ask(&volts(0, k + 5, 1.0, FLAG_ENABLE).encode(), |s| {
                    s.status == STATUS_WRONG_TICK
                });
                assert_eq!((r.tick, r.status), (k, STATUS_WRONG_TICK));
            }
            // Over max_drive (18 V) and NaN: refused with the last reply.
            500 => {
                let r = board.ask(&volts(0, k + 1, 50.0, FLAG_ENABLE).encode(), |s| {
                    s.status == STATUS_LIMIT
                });
                assert_eq!((r.tick, r.status), (k, STATUS_LIMIT));
                let r = board.ask(&volts(0, k + 1, f64::NAN, FLAG_ENABLE).encode(), |s| {
                    s.status == STATUS_MALFORMED
                });
                assert_eq!((r.tick, r.status), (k, STATUS_MALFORMED));
            }
            // Garbage is not answered; the next reply says it was seen.
            600 => board.send(b"not a frame"),
            601 => assert_eq!(s.status, STATUS_MALFORMED),
            _ => {}
        }
    }
    let run = l.finish();
    // Every drive frame that came (the repeats, refusals and garbage too) and every reply sent.
    assert!(run.drives.len() >= 1500 + 5, "{}", run.drives.len());
    assert_eq!(run.drives.iter().filter(|d| d.malformed != 0).count(), 1);
    assert!(run.sensors.len() >= 1500 + 4);
    // What the board got is what was recorded as sent, in order (the recording also holds the
    // refusals' answers the board's checks above got).
    let recorded: Vec<[u8; 80]> = run
        .sensors
        .iter()
        .map(|s| convert::sensor_frame(s).encode())
        .collect();
    let mut at = recorded.iter();
    for r in &replies {
        assert!(
            at.any(|b| *b == r.encode()),
            "reply for tick {} not recorded",
            r.tick
        );
    }
    // Lockstep stamps are simulated time: tick k's frame at (k + 1) ms.
    let s = run
        .sensors
        .iter()
        .find(|s| s.tick == 999)
        .expect("tick 999");
    assert_eq!((s.header.stamp.sec, s.header.stamp.nanosec), (1, 0));
    assert!(run.states.len() > 10 && run.wingbeats.len() > 10);
    assert_rerun_identical(&run);
}

#[test]
fn wall_clock_trips_the_watchdog_resumes_and_reruns_bit_for_bit() {
    let l = start(Mode::WallClock);
    let board = Board::new(l.wing);
    board.socket.set_nonblocking(true).unwrap();
    // What the wing sent since the last look (the socket does not wait).
    let drain = |board: &Board, bits: &mut u32| {
        while let Some(s) = board.recv() {
            *bits |= s.status;
        }
    };
    let mut seq = 0u32;
    let mut bits = 0;
    let mut drive = |board: &Board, n: usize, bits: &mut u32| {
        for _ in 0..n {
            seq += 1;
            board.send(&volts(seq, 0, sine(u64::from(seq)), FLAG_ENABLE).encode());
            std::thread::sleep(Duration::from_millis(1));
            drain(board, bits);
        }
    };
    drive(&board, 300, &mut bits);
    // Quiet until a sensor frame says the watchdog tripped (bounded: 60 s).
    let t0 = Instant::now();
    bits = 0;
    while bits & STATUS_WATCHDOG == 0 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(1));
        drain(&board, &mut bits);
    }
    assert_ne!(
        bits & STATUS_WATCHDOG,
        0,
        "no sensor frame with the watchdog bit"
    );
    board.send(b"\x00short");
    bits = 0;
    drive(&board, 300, &mut bits);
    assert_ne!(
        bits & STATUS_MALFORMED,
        0,
        "the short frame was not flagged"
    );
    let run = l.finish();
    let hil: Vec<&str> = run
        .statuses
        .iter()
        .filter(|s| s.source == "hil")
        .map(|s| s.field.as_str())
        .collect();
    assert!(hil.starts_with(&["watchdog", "resumed"]), "{hil:?}");
    let trip = run.statuses.iter().find(|s| s.field == "watchdog").unwrap();
    assert!(!trip.accepted && trip.reason.contains("safe state"));
    // After the trip the drive is 0 V until the next valid frame: the sensor frames say so.
    let bits: Vec<u32> = run.sensors.iter().map(|s| s.status).collect();
    assert!(bits.contains(&STATUS_WATCHDOG));
    assert!(bits.iter().any(|b| b & STATUS_MALFORMED != 0));
    assert_rerun_identical(&run);
}

#[test]
fn an_actuator_parameter_changes_the_limit_between_frames_and_reruns() {
    let mut l = start(Mode::Lockstep);
    let board = Board::new(l.wing);
    board.ask(
        &volts(0, 0, 0.0, FLAG_ENABLE | FLAG_RESTART).encode(),
        |s| s.tick == 0,
    );
    let mut k = 1u64;
    let mut tick = |board: &Board, u0: f64| {
        // Taken (tick k) or refused (the last reply, with a status bit).
        let s = board.ask(&volts(k as u32, k, u0, FLAG_ENABLE).encode(), |s| {
            s.tick == k || s.status != 0
        });
        if s.tick == k {
            k += 1;
        }
        s
    };
    for _ in 0..200 {
        tick(&board, 8.0);
    }
    // max_drive 18 V -> 5 V: 8 V is refused from the next frame on, 4 V is taken.
    let st = l.set_parameter("max_drive", 5.0);
    assert!(st.accepted, "{st:?}");
    let r = tick(&board, 8.0);
    assert_eq!(r.status, STATUS_LIMIT);
    let before = r.tick;
    let r = tick(&board, 4.0);
    assert_eq!((r.tick, r.status), (before + 1, 0));
    // A value outside its range is refused by the check, before it reaches the loop.
    assert!(parameters::setting("max_drive", &Value::Double(-1.0)).is_err());
    // The motor's resistance: taken, and the rerun gets there too.
    assert!(l.set_parameter("motor_resistance", 8.0).accepted);
    for _ in 0..200 {
        tick(&board, 4.0);
    }
    let run = l.finish();
    assert_rerun_identical(&run);
}

/// `flapwing node --hil ...` refuses what it cannot run before it starts anything (no DDS: each
/// of these fails before the node's participant would be made).
#[test]
fn bad_hil_flags_are_refused_before_the_node_starts() {
    use common::{assert_rejected, flapwing};
    let hb = concat!(env!("CARGO_MANIFEST_DIR"), "/params/hummingbird-dc.yaml");
    let node = |extra: &[&str]| {
        let mut a = vec!["node", "--duration", "0"];
        a.extend_from_slice(extra);
        flapwing(&a)
    };
    assert_rejected(
        &node(&["--hil", "tcp://127.0.0.1:1"]),
        &["--hil", "unknown link"],
    );
    assert_rejected(&node(&["--hil", "udp://host:1"]), &["not an IP address"]);
    assert_rejected(
        &node(&["--hil", "udp://127.0.0.1:0"]),
        &["external actuator", "actuator"],
    );
    assert_rejected(
        &node(&["--params", hb, "--hil", "udp", "--control-rate", "0"]),
        &["--control-rate"],
    );
    assert_rejected(
        &node(&["--params", hb, "--hil", "udp", "--watchdog-ms", "-1"]),
        &["--watchdog-ms"],
    );
    assert_rejected(&node(&["--lockstep"]), &["need --hil"]);
    assert_rejected(
        &node(&["--params", hb, "--hil", "udp", "--rate", "max"]),
        &["--rate"],
    );
    assert_rejected(
        &node(&["--params", hb, "--hil", "udp", "--actuator", "jet"]),
        &["--actuator", "jet"],
    );
    assert_rejected(
        &node(&["--params", hb, "--hil", "serial:///dev/ttyS0?baud=12345"]),
        &["baud"],
    );
    // An address already bound: the link is opened before anything else, and says which.
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = format!("udp://{}", taken.local_addr().unwrap());
    assert_rejected(
        &node(&["--params", hb, "--hil", &addr]),
        &["cannot open the hardware-in-the-loop link", &addr],
    );
}
