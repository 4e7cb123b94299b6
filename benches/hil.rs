//! The HIL link measured (issue 12 §6), between two processes: this binary runs the board and
//! starts itself again as the wing (the node's HIL loop over params/hummingbird-dc.yaml, with a
//! thread draining its rings as the node's publisher does, no DDS). Figures are measured by the
//! board; none is a pass or fail.
//!
//!     cargo bench --bench hil                       # every figure, short runs
//!     cargo bench --bench hil -- lockstep [TICKS]   # UDP round trips per second
//!     cargo bench --bench hil -- wall HZ [SECONDS]  # latency, losses, jitter at HZ
//!     cargo bench --bench hil -- watchdog [TRIALS]  # last frame -> safe drive
//!     cargo bench --bench hil -- serial [TICKS]     # lockstep through a pty
//!     cargo bench --bench hil -- offline [TICKS]    # the same ticks without a link (baseline)
//!
//! Latency is from the board's send of a drive frame to its receipt of the first sensor frame
//! that applied it (its seq), both on the board's monotonic clock: both directions of the link
//! and the wait for the tick's end. Jitter is the sensor stream's inter-arrival time minus the
//! control tick.

use flapwing::config::ParamsFile;
use flapwing::hil::cobs;
use flapwing::hil::frame::{
    DriveFrame, FLAG_ENABLE, FLAG_RESTART, SENSOR_FRAME_LEN, STATUS_WATCHDOG, SensorFrame,
};
use flapwing::hil::link::wait_readable;
use flapwing::hil::runtime::{HilLoop, HilLoopConfig, HilTelemetry};
use flapwing::hil::serial::{SerialLink, open_pty};
use flapwing::hil::{HilConfig, Link, Mode, Rig, UdpLink};
use flapwing::model::{DriveValue, WingModel, WingParameters};
use flapwing::realtime::control::Source;
use flapwing::realtime::pacing::Rate;
use flapwing::realtime::runtime::{Ports, Telemetry};
use flapwing::realtime::{DriveConfig, Engine, EngineConfig};
use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::{AsRawFd, OwnedFd};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn hummingbird(rate: f64) -> (Engine, DriveConfig) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params/hummingbird-dc.yaml");
    let file = ParamsFile::load(&path).expect("params");
    let mut p = WingParameters::default();
    file.apply(&mut p, &mut Default::default(), "hummingbird")
        .expect("valid");
    let drive = DriveConfig {
        actuator: file.actuator("hummingbird").expect("actuator"),
        control_rate: Some(rate),
    };
    let e = Engine::with_drive(WingModel::new(p).unwrap(), EngineConfig::default(), drive)
        .expect("engine");
    (e, drive)
}

/// The wing's process: the HIL loop over `link` until its stdin closes.
fn wing(mode: Mode, rate: f64, link: Box<dyn Link + Send>) {
    let (engine, _) = hummingbird(rate);
    let rig = Rig::new(
        engine,
        HilConfig {
            mode,
            watchdog: 0.020,
            ..Default::default()
        },
    )
    .expect("rig");
    let telemetry = Arc::new(Telemetry::default());
    let (ports, _controls, mut outputs) = Ports::new(rig.engine(), Rate::Max, telemetry);
    let stop = Arc::new(AtomicBool::new(false));
    let (l, mut events) = HilLoop::new(
        rig,
        link,
        ports,
        HilLoopConfig {
            publish_rate: 1000.0,
        },
        Arc::new(HilTelemetry::default()),
        stop.clone(),
    );
    let t = std::thread::spawn(move || l.run());
    // The publisher's share: drain and fit, as the node does (without DDS).
    let drained = stop.clone();
    let publisher = std::thread::spawn(move || {
        while !drained.load(Ordering::Relaxed) {
            let mut any = false;
            while outputs.samples.pop().is_ok() {
                any = true;
            }
            while outputs.wingbeats.pop().is_some() {
                any = true;
            }
            while let Ok(st) = outputs.statuses.pop() {
                any = true;
                // The instant the watchdog put the drive safe, for the board (`watchdog`).
                if matches!(
                    st.source,
                    Source::Hil {
                        event: "watchdog",
                        ..
                    }
                ) {
                    let mut out = std::io::stdout().lock();
                    let _ = writeln!(out, "trip {}", st.stamp_ns);
                    let _ = out.flush();
                }
            }
            while events.pop().is_ok() {
                any = true;
            }
            if !any {
                std::thread::sleep(Duration::from_micros(500));
            }
        }
    });
    let mut line = String::new();
    let _ = std::io::stdin().read_line(&mut line);
    stop.store(true, Ordering::Relaxed);
    let _ = t.join();
    let _ = publisher.join();
}

/// Starts this binary as the wing; returns it and the first line it prints.
fn spawn_wing(args: &[&str]) -> (Child, String) {
    let (child, line, _) = spawn_wing_reading(args);
    (child, line)
}

/// [`spawn_wing`], with the rest of the wing's output (its watchdog trips).
fn spawn_wing_reading(args: &[&str]) -> (Child, String, BufReader<ChildStdout>) {
    let exe = std::env::current_exe().expect("exe");
    let mut child = Command::new(exe)
        .arg("wing")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the wing");
    let mut out = BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    out.read_line(&mut line).expect("the wing's first line");
    (child, line.trim().to_string(), out)
}

/// The wall clock in ns since the Unix epoch (the clock of the wing's stamps).
fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

fn stop_wing(mut child: Child) {
    drop(child.stdin.take());
    let _ = child.wait();
}

fn percentile(xs: &mut [f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    xs[((q * xs.len() as f64).ceil() as usize).clamp(1, xs.len()) - 1]
}

fn volts(k: u64, rate: f64) -> f64 {
    9.0 * (std::f64::consts::TAU * 34.0 * k as f64 / rate).sin()
}

fn drive(seq: u32, tick: u64, u0: f64, flags: u32) -> [u8; 40] {
    DriveFrame {
        seq,
        tick,
        u0,
        u1: 0.0,
        flags,
    }
    .encode()
}

/// The board's UDP socket, connected to the wing.
fn board_socket(wing: SocketAddr, timeout: Duration) -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").expect("bind");
    s.connect(wing).expect("connect");
    s.set_read_timeout(Some(timeout)).expect("timeout");
    s
}

fn lockstep(ticks: u64) {
    let (child, port) = spawn_wing(&["lockstep"]);
    let wing: SocketAddr = port.parse().expect("the wing's address");
    let s = board_socket(wing, Duration::from_millis(100));
    let mut buf = [0u8; 128];
    let mut resent = 0u64;
    let mut ask = |tick: u64, u0: f64, flags: u32| loop {
        s.send(&drive(tick as u32, tick, u0, flags)).expect("send");
        match s.recv(&mut buf) {
            Ok(n) if SensorFrame::decode(&buf[..n]).is_ok_and(|f| f.tick == tick) => return,
            _ => resent += 1,
        }
    };
    ask(0, 0.0, FLAG_ENABLE | FLAG_RESTART);
    let t0 = Instant::now();
    for k in 1..=ticks {
        ask(k, volts(k, 1000.0), FLAG_ENABLE);
    }
    let secs = t0.elapsed().as_secs_f64();
    stop_wing(child);
    let per_s = ticks as f64 / secs;
    println!(
        "lockstep over UDP, two processes: {ticks} ticks in {secs:.3} s: {per_s:.0} ticks/s, {:.1}x real time at 1 kHz, {resent} resent",
        per_s / 1000.0
    );
}

fn serial(ticks: u64) {
    let pty = open_pty().expect("pty");
    let path = pty.path.display().to_string();
    let (child, ready) = spawn_wing(&["serial", &path]);
    assert_eq!(ready, "ready");
    drop(pty.device);
    let fd: OwnedFd = pty.controller;
    let mut link = SerialLink::from_fd(fd);
    let mut ask = |tick: u64, u0: f64, flags: u32| loop {
        link.send(&drive(tick as u32, tick, u0, flags))
            .expect("write");
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(200) {
            if let Ok(flapwing::hil::Incoming::Frame(b)) = link.recv(Duration::from_millis(100))
                && SensorFrame::decode(b).is_ok_and(|f| f.tick == tick)
            {
                return;
            }
        }
    };
    ask(0, 0.0, FLAG_ENABLE | FLAG_RESTART);
    let t0 = Instant::now();
    for k in 1..=ticks {
        ask(k, volts(k, 1000.0), FLAG_ENABLE);
    }
    let secs = t0.elapsed().as_secs_f64();
    stop_wing(child);
    let per_s = ticks as f64 / secs;
    // On a real line at 921600 baud (8N1: 92160 bytes/s) a tick's 42 + 82 COBS bytes cap it.
    let line_cap = 92_160.0 / (cobs_len(40) + cobs_len(SENSOR_FRAME_LEN)) as f64;
    println!(
        "lockstep through a pty (COBS): {ticks} ticks in {secs:.3} s: {per_s:.0} ticks/s, {:.1}x real time at 1 kHz \
         (a pty does not throttle; a real 921600-baud UART would cap it at {line_cap:.0} ticks/s)",
        per_s / 1000.0
    );
}

fn cobs_len(n: usize) -> usize {
    let mut out = [0u8; 256];
    cobs::encode(&vec![1u8; n], &mut out)
}

fn wall(rate: f64, seconds: f64) {
    let (child, port) = spawn_wing(&["wall", &rate.to_string()]);
    let wing: SocketAddr = port.parse().expect("address");
    let s = board_socket(wing, Duration::from_micros(50));
    s.set_nonblocking(true).expect("nonblocking");
    let tick = Duration::from_secs_f64(1.0 / rate);
    let n = (seconds * rate) as u64;
    // The board's send times by seq; latency when the first sensor frame with that seq comes.
    let mut sent_at: Vec<Option<Instant>> = vec![None; n as usize + 2];
    let mut latencies = Vec::with_capacity(n as usize);
    let mut arrivals: Vec<Instant> = Vec::with_capacity(n as usize + 100);
    let mut last_seq_seen = 0u32;
    let mut sensor_frames = 0u64;
    let mut buf = [0u8; 128];
    let t0 = Instant::now();
    let mut next = t0;
    let mut seq = 0u32;
    let deadline = t0 + Duration::from_secs_f64(seconds);
    while Instant::now() < deadline {
        let now = Instant::now();
        if now >= next && (seq as u64) < n {
            seq += 1;
            s.send(&drive(seq, 0, volts(seq as u64, rate), FLAG_ENABLE))
                .expect("send");
            sent_at[seq as usize] = Some(Instant::now());
            next += tick;
        }
        while let Ok(len) = s.recv(&mut buf) {
            let at = Instant::now();
            let Ok(f) = SensorFrame::decode(&buf[..len]) else {
                continue;
            };
            sensor_frames += 1;
            arrivals.push(at);
            // Every seq newly applied since the last frame: its latency.
            for k in last_seq_seen + 1..=f.seq {
                if let Some(t) = sent_at.get(k as usize).copied().flatten() {
                    latencies.push((at - t).as_secs_f64() * 1e6);
                }
            }
            last_seq_seen = last_seq_seen.max(f.seq);
        }
        // Until the next send or the next sensor frame, whichever comes first.
        let wait = next.saturating_duration_since(Instant::now());
        let _ = wait_readable(s.as_raw_fd(), wait);
    }
    stop_wing(child);
    let mut jitter: Vec<f64> = arrivals
        .windows(2)
        .map(|w| ((w[1] - w[0]).as_secs_f64() - tick.as_secs_f64()).abs() * 1e6)
        .collect();
    let expected = (seconds * rate) as u64;
    let lost_drive = u64::from(seq) - latencies.len() as u64;
    let (p50, p99, max) = (
        percentile(&mut latencies, 0.5),
        percentile(&mut latencies, 0.99),
        percentile(&mut latencies, 1.0),
    );
    println!(
        "wall clock at {rate} Hz for {seconds} s: frame in -> sensor out p50 {p50:.0} us p99 {p99:.0} us max {max:.0} us; \
         drive frames sent {seq}, not seen applied {lost_drive}; sensor frames {sensor_frames} of about {expected}; \
         sensor jitter p50 {:.0} us p99 {:.0} us max {:.0} us",
        percentile(&mut jitter, 0.5),
        percentile(&mut jitter, 0.99),
        percentile(&mut jitter, 1.0)
    );
}

fn watchdog(trials: usize) {
    let (child, port, mut trips) = spawn_wing_reading(&["wall", "1000"]);
    let wing: SocketAddr = port.parse().expect("address");
    let s = board_socket(wing, Duration::from_millis(100));
    let mut buf = [0u8; 128];
    let mut line = String::new();
    // Last frame sent -> the wing's trip (the drive safe), and -> the first sensor frame that
    // says so; both from the board's send, both directions of the link in the second.
    let mut applied = Vec::with_capacity(trials);
    let mut reactions = Vec::with_capacity(trials);
    let mut seq = 0u32;
    for _ in 0..trials {
        // Drive for 100 ms at 1 kHz, then go quiet and wait for the watchdog bit.
        let mut last = Instant::now();
        let mut last_ns = wall_ns();
        for _ in 0..100 {
            seq += 1;
            s.send(&drive(seq, 0, 6.0, FLAG_ENABLE)).expect("send");
            last = Instant::now();
            last_ns = wall_ns();
            std::thread::sleep(Duration::from_millis(1));
            while s.set_nonblocking(true).is_ok() && s.recv(&mut buf).is_ok() {}
            let _ = s.set_nonblocking(false);
        }
        loop {
            let Ok(n) = s.recv(&mut buf) else { continue };
            if SensorFrame::decode(&buf[..n]).is_ok_and(|f| f.status & STATUS_WATCHDOG != 0) {
                reactions.push(last.elapsed().as_secs_f64() * 1e3);
                break;
            }
        }
        // A trip before the last frame (the board itself late under load) is not this one.
        let trip_ns = loop {
            line.clear();
            trips.read_line(&mut line).expect("the wing's trip");
            let t: i64 = line
                .trim()
                .strip_prefix("trip ")
                .and_then(|t| t.parse().ok())
                .expect("a trip line");
            if t >= last_ns {
                break t;
            }
        };
        applied.push((trip_ns - last_ns) as f64 * 1e-6);
    }
    stop_wing(child);
    let figures = |xs: &mut [f64]| [0.5, 0.95, 0.99, 1.0].map(|q| percentile(xs, q));
    let [a50, a95, a99, amax] = figures(&mut applied);
    let [p50, p95, p99, max] = figures(&mut reactions);
    println!(
        "watchdog 20 ms at 1 kHz, {trials} trials: last frame -> drive safe in the wing p50 {a50:.2} ms p95 {a95:.2} ms p99 {a99:.2} ms max {amax:.2} ms; \
         -> first sensor frame with the drive safe p50 {p50:.2} ms p95 {p95:.2} ms p99 {p99:.2} ms max {max:.2} ms"
    );
}

/// The same ticks as `lockstep` without a link: the engine held tick by tick (the baseline).
fn offline(ticks: u64) {
    let (mut e, _) = hummingbird(1000.0);
    let t0 = Instant::now();
    for k in 1..=ticks {
        e.set_drive(DriveValue::held(volts(k, 1000.0), 0.0));
        for _ in 0..e.steps_per_tick() {
            e.step_unfitted();
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "offline, no link: {ticks} ticks in {secs:.3} s: {:.0} ticks/s",
        ticks as f64 / secs
    );
}

fn main() {
    // The board wakes on time too (the default 50 µs of timer slack is half a 10 kHz tick).
    // SAFETY: prctl on the calling thread with integer arguments.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong);
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize| args.get(i).map(String::as_str);
    let num = |i: usize, d: f64| arg(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    match arg(0) {
        Some("wing") => {
            let rate = num(2, 1000.0);
            match arg(1) {
                Some("serial") => {
                    let path = arg(2).expect("tty path");
                    let link = SerialLink::open(std::path::Path::new(path), 921_600).expect("tty");
                    println!("ready");
                    let _ = std::io::stdout().flush();
                    wing(Mode::Lockstep, 1000.0, Box::new(link));
                }
                Some(m) => {
                    let link = UdpLink::bind("127.0.0.1:0".parse().unwrap()).expect("bind");
                    println!("{}", link.local_addr().expect("addr"));
                    let _ = std::io::stdout().flush();
                    let mode = if m == "lockstep" {
                        Mode::Lockstep
                    } else {
                        Mode::WallClock
                    };
                    wing(mode, rate, Box::new(link));
                }
                None => eprintln!("wing: which link?"),
            }
        }
        Some("lockstep") => lockstep(num(1, 100_000.0) as u64),
        Some("offline") => offline(num(1, 100_000.0) as u64),
        Some("serial") => serial(num(1, 50_000.0) as u64),
        Some("wall") => wall(num(1, 1000.0), num(2, 60.0)),
        Some("watchdog") => watchdog(num(1, 50.0) as usize),
        // `cargo bench` passes --bench: every figure, short.
        _ => {
            offline(40_000);
            lockstep(40_000);
            serial(20_000);
            wall(1000.0, 5.0);
            wall(10_000.0, 5.0);
            watchdog(20);
        }
    }
}
