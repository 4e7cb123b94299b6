//! Hardware in the loop (issue 12 §2-3): every rule of the session, the rig's determinism, the
//! UDP link on 127.0.0.1 and the serial link through a pseudo-terminal pair.

use flapwing::hil::frame::{
    FLAG_ENABLE, FLAG_RESTART, STATUS_DIVERGED, STATUS_LIMIT, STATUS_MALFORMED, STATUS_WATCHDOG,
    STATUS_WRONG_TICK,
};
use flapwing::hil::session::{Action, SAFE, TickReadings};
use flapwing::hil::{
    DriveFrame, EncoderConfig, HilConfig, Incoming, Link, Mode, Rig, SensorFrame, SerialLink,
    Session, SessionConfig, UdpLink, cobs, serve_lockstep,
};
use flapwing::model::{DriveValue, WingModel};
use flapwing::realtime::{Engine, EngineConfig};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

mod common;

fn config(mode: Mode) -> SessionConfig {
    SessionConfig {
        mode,
        watchdog: 0.020,
        max_drive: 18.0,
        max_current: 2.0,
        control_rate: 1000.0,
    }
}

fn frame(tick: u64, u0: f64) -> DriveFrame {
    DriveFrame {
        seq: tick as u32 + 100,
        tick,
        u0,
        u1: 0.0,
        flags: FLAG_ENABLE,
    }
}

fn readings(phi: f64) -> TickReadings {
    TickReadings {
        phi,
        current: 0.1,
        ..Default::default()
    }
}

/// A lockstep step: receive the frame for the next tick and finish it.
fn step(s: &mut Session, f: &DriveFrame, now: f64) -> SensorFrame {
    let r = s.receive(&f.encode(), now);
    assert!(matches!(r.action, Action::Step { .. }), "{:?}", r.action);
    s.finish_tick(&readings(f.tick as f64)).0
}

#[test]
fn lockstep_answers_tick_k_repeats_k_minus_1_and_refuses_the_rest() {
    let mut s = Session::new(config(Mode::Lockstep));
    // Before tick 0, a frame for tick 3 is refused with the "no tick yet" reply.
    let r = s.receive(&frame(3, 1.0).encode(), 0.0);
    let Action::Reply(first) = r.action else {
        panic!("{:?}", r.action)
    };
    assert_eq!(first.tick, u64::MAX);
    assert_eq!(first.status, STATUS_WRONG_TICK);
    let r0 = step(&mut s, &frame(0, 1.0), 0.001);
    assert_eq!((r0.tick, r0.seq, r0.status), (0, 100, 0));
    assert_eq!(r0.time, 1e-3);
    let r1 = step(&mut s, &frame(1, 2.0), 0.002);
    // The board lost reply 1: the repeat gets the stored bytes, and nothing steps.
    let again = s.receive(&frame(1, 2.0).encode(), 0.003);
    assert_eq!(again.action, Action::Reply(r1));
    assert_eq!(s.next_tick(), 2);
    assert_eq!(s.counters().repeated, 1);
    // Even a repeat with another value is answered with the stored reply.
    let again = s.receive(&frame(1, -5.0).encode(), 0.003);
    assert_eq!(again.action, Action::Reply(r1));
    // A frame for tick 0 (two behind) or 7 is refused with bit 4 and the last reply.
    for t in [0, 7] {
        let r = s.receive(&frame(t, 1.0).encode(), 0.004);
        let Action::Reply(f) = r.action else { panic!() };
        assert_eq!(f.tick, 1);
        assert_eq!(f.status, STATUS_WRONG_TICK);
        assert_eq!(
            SensorFrame { status: 0, ..f },
            SensorFrame { status: 0, ..r1 }
        );
    }
    assert_eq!(s.counters().wrong_tick, 3);
    // The flag is for that reply only: tick 2 goes on clean.
    let r2 = step(&mut s, &frame(2, 3.0), 0.005);
    assert_eq!((r2.tick, r2.status), (2, 0));
}

#[test]
fn every_frame_that_passes_the_crc_is_answered_in_lockstep() {
    let mut s = Session::new(config(Mode::Lockstep));
    let mut rng = 12345u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut answered = 0;
    for k in 0..2000 {
        let r = next();
        let tick = match r % 4 {
            0 => s.next_tick(),
            1 => s.next_tick().saturating_sub(1),
            2 => r % 50,
            _ => s.next_tick() + 1,
        };
        let u0 = match (r >> 8) % 6 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => 100.0,
            _ => ((r >> 16) % 20) as f64 - 10.0,
        };
        let flags = match (r >> 24) % 8 {
            0 => 0,
            1 => FLAG_ENABLE | FLAG_RESTART,
            _ => FLAG_ENABLE,
        };
        let f = DriveFrame {
            seq: k,
            tick,
            u0,
            u1: 0.0,
            flags,
        };
        match s.receive(&f.encode(), k as f64 * 1e-3).action {
            Action::Step { .. } => {
                s.finish_tick(&readings(0.0));
                answered += 1;
            }
            Action::Reply(_) => answered += 1,
            a => panic!("frame {f:?} not answered: {a:?}"),
        }
    }
    assert_eq!(answered, 2000);
    let c = s.counters();
    assert!(c.not_finite > 0 && c.over_limit > 0 && c.disabled > 0 && c.restarts > 0);
    assert!(c.repeated > 0 && c.wrong_tick > 0 && c.applied > 0);
}

#[test]
fn malformed_frames_are_counted_by_kind_never_applied_and_flagged_next() {
    for mode in [Mode::Lockstep, Mode::WallClock] {
        let mut s = Session::new(config(mode));
        let good = frame(0, 4.0);
        if mode == Mode::Lockstep {
            step(&mut s, &good, 0.0);
        } else {
            s.receive(&good.encode(), 0.0);
        }
        let held = s.drive();
        assert_eq!(held.u0, 4.0);
        let g = frame(1, 5.0).encode();
        let mut magic = g;
        magic[0] = b'X';
        let mut crc = g;
        crc[20] ^= 1;
        let mut long = g.to_vec();
        long.push(0);
        for bad in [&g[..10], &long[..], &magic[..], &crc[..]] {
            let r = s.receive(bad, 0.001);
            assert_eq!(
                r.action,
                Action::Ignore,
                "{mode:?}: not answered: it failed a check"
            );
            assert!(!r.valid);
        }
        let c = s.counters();
        assert_eq!((c.short, c.long, c.bad_magic, c.bad_crc), (1, 1, 1, 1));
        assert_eq!(s.drive(), held, "the last good value holds");
        let next = if mode == Mode::Lockstep {
            step(&mut s, &frame(1, 5.0), 0.002)
        } else {
            s.finish_tick(&readings(0.0)).0
        };
        assert_eq!(next.status & STATUS_MALFORMED, STATUS_MALFORMED);
        let after = if mode == Mode::Lockstep {
            step(&mut s, &frame(2, 5.0), 0.003)
        } else {
            s.finish_tick(&readings(0.0)).0
        };
        assert_eq!(after.status, 0, "since the last reply only");
    }
}

#[test]
fn values_over_the_limit_nan_and_infinity_are_refused_disabled_frames_go_safe() {
    let mut s = Session::new(config(Mode::WallClock));
    s.receive(&frame(0, 6.0).encode(), 0.0);
    for (u0, u1, bit) in [
        (18.5, 0.0, STATUS_LIMIT),
        (-19.0, 0.0, STATUS_LIMIT),
        (1.0, 30.0, STATUS_LIMIT),
        (f64::NAN, 0.0, STATUS_MALFORMED),
        (f64::NEG_INFINITY, 0.0, STATUS_MALFORMED),
        (1.0, f64::NAN, STATUS_MALFORMED),
    ] {
        let f = DriveFrame {
            u0,
            u1,
            ..frame(0, 0.0)
        };
        let r = s.receive(&f.encode(), 0.001);
        assert_eq!(r.action, Action::Ignore);
        assert_eq!(s.drive().u0, 6.0, "the last good value holds");
        assert_eq!(s.finish_tick(&readings(0.0)).0.status, bit, "{u0} {u1}");
    }
    let c = *s.counters();
    assert_eq!((c.over_limit, c.not_finite), (3, 3));
    // Exactly at the limit is taken.
    s.receive(&frame(0, 18.0).encode(), 0.002);
    assert_eq!(s.drive().u0, 18.0);
    // A disabled frame applies the safe state whatever it carries, and feeds the watchdog.
    let off = DriveFrame {
        u0: f64::NAN,
        flags: 0,
        ..frame(0, 0.0)
    };
    let r = s.receive(&off.encode(), 0.003);
    assert_eq!(
        r.action,
        Action::Apply {
            drive: SAFE,
            restart: false
        }
    );
    assert!(r.valid);
    assert_eq!(s.counters().disabled, 1);
    // Lockstep refuses with an answer: the last reply and the bit.
    let mut l = Session::new(config(Mode::Lockstep));
    step(&mut l, &frame(0, 1.0), 0.0);
    let r = l.receive(&frame(1, 100.0).encode(), 0.001);
    let Action::Reply(f) = r.action else { panic!() };
    assert_eq!((f.tick, f.status), (0, STATUS_LIMIT));
    assert_eq!(
        l.next_tick(),
        1,
        "not stepped: the board must resend tick 1"
    );
}

#[test]
fn the_watchdog_trips_to_safe_and_the_next_valid_frame_resumes() {
    let mut s = Session::new(config(Mode::WallClock));
    // Nothing yet: the watchdog is armed by the first valid frame (a refused one does not).
    assert!(!s.poll(0.0).any());
    s.receive(&frame(0, 99.0).encode(), 0.001);
    assert!(!s.poll(1.0).any(), "not armed before the first valid frame");
    assert_eq!(s.finish_tick(&readings(0.0)).0.status, STATUS_LIMIT);
    s.receive(&frame(0, 6.0).encode(), 1.005);
    assert!(!s.poll(1.024).watchdog_tripped, "19 ms after the frame");
    let n = s.poll(1.0251);
    assert!(n.watchdog_tripped);
    assert_eq!(s.drive(), SAFE);
    assert!(!s.poll(1.2).any(), "reported once");
    assert_eq!(s.finish_tick(&readings(0.0)).0.status, STATUS_WATCHDOG);
    assert_eq!(
        s.finish_tick(&readings(0.0)).0.status,
        STATUS_WATCHDOG,
        "while tripped"
    );
    // A refused frame does not resume it.
    s.receive(&frame(0, 99.0).encode(), 1.21);
    assert!(s.tripped());
    let r = s.receive(&frame(0, 3.0).encode(), 1.22);
    assert!(r.notices.resumed);
    assert_eq!(s.drive().u0, 3.0);
    assert_eq!(s.finish_tick(&readings(0.0)).0.status & STATUS_WATCHDOG, 0);
    assert_eq!(s.counters().watchdog_trips, 1);

    // Lockstep: the wing waits; the stall is reported once, and the next frame resumes.
    let mut l = Session::new(config(Mode::Lockstep));
    step(&mut l, &frame(0, 1.0), 0.0);
    assert!(!l.poll(0.019).any());
    assert!(l.poll(0.021).stalled);
    assert!(!l.poll(0.5).any());
    let r = l.receive(&frame(1, 1.0).encode(), 0.6);
    assert!(r.notices.resumed);
    assert!(matches!(r.action, Action::Step { .. }));
    assert_eq!(l.finish_tick(&readings(0.0)).0.status & STATUS_WATCHDOG, 0);
}

#[test]
fn restart_divergence_and_the_current_limit() {
    let mut s = Session::new(config(Mode::Lockstep));
    for k in 0..5 {
        step(&mut s, &frame(k, 1.0), k as f64 * 1e-3);
    }
    // A rebooted board: restart, whatever tick it says; this frame is tick 0.
    let f = DriveFrame {
        flags: FLAG_ENABLE | FLAG_RESTART,
        ..frame(77, 2.0)
    };
    let r = s.receive(&f.encode(), 0.01);
    assert!(r.notices.restarted);
    assert_eq!(
        r.action,
        Action::Step {
            drive: DriveValue::held(2.0, 0.0),
            restart: true
        }
    );
    assert_eq!(s.finish_tick(&readings(0.0)).0.tick, 0);
    // The state diverged in tick 1: bit 3.
    s.receive(&frame(1, 1.0).encode(), 0.011);
    let d = TickReadings {
        diverged: true,
        ..readings(0.0)
    };
    assert_eq!(s.finish_tick(&d).0.status, STATUS_DIVERGED);
    // Over the current limit in tick 2: bit 1, and tick 3 runs with the drive cut.
    s.receive(&frame(2, 1.0).encode(), 0.012);
    let hot = TickReadings {
        current: 2.5,
        ..readings(0.0)
    };
    let (f, n) = s.finish_tick(&hot);
    assert!(n.over_current);
    assert_eq!(f.status, STATUS_LIMIT);
    let r = s.receive(&frame(3, 1.0).encode(), 0.013);
    assert_eq!(
        r.action,
        Action::Step {
            drive: SAFE,
            restart: false
        }
    );
    s.finish_tick(&readings(0.0));
    let r = s.receive(&frame(4, 1.0).encode(), 0.014);
    assert_eq!(
        r.action,
        Action::Step {
            drive: DriveValue::held(1.0, 0.0),
            restart: false
        }
    );
}

/// The hummingbird's engine at 1 kHz ticks.
fn hummingbird(mode: Mode, encoder: EncoderConfig) -> Rig {
    let (p, drive) = common::hummingbird::hummingbird_dc(1000.0);
    let engine =
        Engine::with_drive(WingModel::new(p).unwrap(), EngineConfig::default(), drive).unwrap();
    Rig::new(
        engine,
        HilConfig {
            mode,
            encoder,
            ..Default::default()
        },
    )
    .unwrap()
}

fn waveform_frame(k: u64) -> DriveFrame {
    let t = k as f64 * 1e-3;
    DriveFrame {
        seq: k as u32,
        tick: k,
        u0: 12.0 * (std::f64::consts::TAU * 34.0 * t).cos(),
        u1: 0.0,
        flags: FLAG_ENABLE,
    }
}

#[test]
fn lockstep_is_deterministic_and_is_the_engine_held_tick_by_tick() {
    let run = |enc: EncoderConfig| -> Vec<[u8; 80]> {
        let mut rig = hummingbird(Mode::Lockstep, enc);
        (0..600)
            .map(|k| {
                let h = rig.on_frame(&waveform_frame(k).encode(), k as f64 * 1e-3);
                h.reply.expect("answered").encode()
            })
            .collect()
    };
    let exact = EncoderConfig::default();
    let (a, b) = (run(exact), run(exact));
    assert_eq!(a, b, "two runs with the same frames give the same bytes");
    let noisy = EncoderConfig {
        counts_per_rev: 4096,
        noise: 2e-3,
        delay_ticks: 2,
        seed: 9,
    };
    assert_eq!(run(noisy), run(noisy), "seeded noise repeats too");

    // The same drive held tick by tick on a bare engine.
    let mut rig = hummingbird(Mode::Lockstep, exact);
    let mut e = rig.engine().clone();
    for (k, bytes) in a.iter().enumerate() {
        let f = waveform_frame(k as u64);
        e.set_drive(DriveValue::held(f.u0, 0.0));
        for _ in 0..e.steps_per_tick() {
            e.step_unfitted();
        }
        let s = SensorFrame::decode(bytes).unwrap();
        assert_eq!(s.tick, k as u64);
        assert_eq!(s.phi, e.state()[0]);
        assert_eq!(s.torque, e.last_observation().torque);
        assert_eq!(s.current, e.last_observation().current);
        assert_eq!(s.time, (k as f64 + 1.0) / 1000.0);
    }
    assert!(
        SensorFrame::decode(&a[599]).unwrap().phi.abs() > 0.3,
        "the wing flaps"
    );
    let _ = rig.on_frame(&[], 0.0);
    assert_eq!(rig.counters().short, 1);
}

#[test]
fn wall_clock_applies_frames_at_the_next_step_and_the_watchdog_cuts_the_drive() {
    let mut rig = hummingbird(Mode::WallClock, EncoderConfig::default());
    let per_tick = rig.engine().steps_per_tick();
    let dt = rig.engine().step_seconds();
    let mut t = 0.0;
    let h = rig.on_frame(&frame(0, 9.0).encode(), t);
    assert!(h.valid && h.reply.is_none());
    let mut frames = 0;
    for _ in 0..(10 * per_tick) {
        t += dt;
        let (f, _, _) = rig.step(t);
        if let Some(f) = f {
            frames += 1;
            assert_eq!(f.status, 0);
            assert!(f.torque != 0.0);
        }
    }
    assert_eq!(frames, 10, "one sensor frame per control tick");
    // No frame for 20 ms: the drive goes to 0 V at once and the frames say so.
    let mut tripped_at = None;
    for _ in 0..(30 * per_tick) {
        t += dt;
        let (f, _, n) = rig.step(t);
        if n.watchdog_tripped {
            tripped_at = Some(t);
            assert_eq!(
                rig.engine().drive_signal(),
                &flapwing::realtime::stepper::DriveSignal::Held(SAFE)
            );
        }
        if let (Some(f), Some(_)) = (f, tripped_at) {
            assert_eq!(f.status & STATUS_WATCHDOG, STATUS_WATCHDOG);
        }
    }
    let at = tripped_at.expect("tripped");
    assert!(at >= 0.020 && at < 0.020 + 1e-3 + dt, "{at}");
    let h = rig.on_frame(&frame(0, 4.0).encode(), t);
    assert!(h.notices.resumed);
}

/// A board end over UDP: sends a frame, waits for the reply.
fn udp_board() -> std::net::UdpSocket {
    let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s
}

fn ask(board: &std::net::UdpSocket, to: std::net::SocketAddr, bytes: &[u8]) -> SensorFrame {
    board.send_to(bytes, to).unwrap();
    let mut b = [0u8; 256];
    let (n, _) = board.recv_from(&mut b).unwrap();
    SensorFrame::decode(&b[..n]).unwrap()
}

#[test]
fn the_udp_link_serves_lockstep_on_loopback_and_answers_the_last_valid_sender() {
    let mut link = UdpLink::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = link.local_addr().unwrap();
    assert!(addr.ip().is_loopback());
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let server = std::thread::spawn(move || {
        let mut rig = hummingbird(Mode::Lockstep, EncoderConfig::default());
        serve_lockstep(&mut link, &mut rig, &stop2, |_, _| {}).unwrap();
        *rig.counters()
    });
    let (a, b) = (udp_board(), udp_board());
    for k in 0..200 {
        let r = ask(&a, addr, &waveform_frame(k).encode());
        assert_eq!(r.tick, k);
    }
    // Another sender's malformed datagram is not answered and does not take the replies.
    b.send_to(b"FWD1 nonsense", addr).unwrap();
    let r = ask(&a, addr, &waveform_frame(200).encode());
    assert_eq!((r.tick, r.status), (200, STATUS_MALFORMED));
    // Its valid frame does: the replies now go to it.
    let r = ask(&b, addr, &waveform_frame(201).encode());
    assert_eq!(r.tick, 201);
    stop.store(true, Ordering::Relaxed);
    let c = server.join().unwrap();
    assert_eq!((c.applied, c.short), (202, 1));
}

#[test]
fn the_serial_link_serves_lockstep_through_a_pty_pair() {
    let pty = flapwing::hil::serial::open_pty().unwrap();
    let mut link = SerialLink::open(&pty.path, 921_600).unwrap();
    drop(pty.device);
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let server = std::thread::spawn(move || {
        let mut rig = hummingbird(Mode::Lockstep, EncoderConfig::default());
        serve_lockstep(&mut link, &mut rig, &stop2, |_, _| {}).unwrap();
        *rig.counters()
    });
    // The board's end: the pty controller, COBS both ways.
    let mut board = SerialLink::from_fd(pty.controller);
    let reply = |board: &mut SerialLink| -> SensorFrame {
        match board.recv(Duration::from_secs(5)).unwrap() {
            Incoming::Frame(b) => SensorFrame::decode(b).unwrap(),
            other => panic!("{other:?}"),
        }
    };
    for k in 0..100 {
        board.send(&waveform_frame(k).encode()).unwrap();
        assert_eq!(reply(&mut board).tick, k);
    }
    // Line noise (a zero-free run too long for a frame, then a delimiter) is a framing error,
    // flagged in the next reply.
    let noise = [0x55u8; 200];
    let mut raw = noise.to_vec();
    raw.push(0);
    board.write_all(&raw).unwrap();
    board.send(&waveform_frame(100).encode()).unwrap();
    let r = reply(&mut board);
    assert_eq!((r.tick, r.status), (100, STATUS_MALFORMED));
    stop.store(true, Ordering::Relaxed);
    let c = server.join().unwrap();
    assert_eq!((c.applied, c.framing), (101, 1));
    let _ = cobs::MAX_ENCODED;
}
