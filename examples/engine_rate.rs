//! The fixed-step engine alone, free-running on one core: steps per second and the real-time
//! factor that allows (the ceiling of `flapwing node --rate max`, before any publishing).
//!
//! `cargo run --release --example engine_rate -- [--handoff] [STEPS_PER_BEAT] [SECONDS | BEATSb]`
//!
//! `--handoff` does what the node's loop thread does instead of `Engine::step`: it steps
//! without the wingbeat's Fourier fit and hands each completed wingbeat to a second thread that
//! fits it (`realtime::wingbeat_ring`), waiting when the ring is full as the free-running loop does.
//!
//! `BEATSb` (e.g. `20000b`) runs a fixed amount of work instead, that many drive periods of
//! simulated time, for timing the whole process from outside; it prints the final state so that
//! two builds can be seen to compute the same thing.

use flapwing::model::{WingModel, WingParameters};
use flapwing::realtime::wingbeat_ring::wingbeat_ring;
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

fn main() {
    let mut a: Vec<String> = std::env::args().skip(1).collect();
    let handoff = a.iter().any(|s| s == "--handoff");
    a.retain(|s| s != "--handoff");
    let n: u32 = a
        .first()
        .and_then(|s| s.parse().ok())
        .unwrap_or(EngineConfig::default().steps_per_beat);
    let (secs, beats) = match a.get(1) {
        Some(s) if s.ends_with('b') => (f64::INFINITY, s.trim_end_matches('b').parse().ok()),
        Some(s) => (s.parse().unwrap_or(3.0), None),
        None => (3.0, None),
    };
    let model = WingModel::new(WingParameters::default()).expect("model");
    let config = EngineConfig {
        steps_per_beat: n,
        ..EngineConfig::default()
    };
    let mut e = Engine::new(model, config);
    let (mut tx, mut rx) = wingbeat_ring(1024, n as usize + 2, e.wingbeat_capacity() + 1000);
    let stop = Arc::new(AtomicBool::new(false));
    let publisher = handoff.then(|| {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut fitted = 0u64;
            loop {
                match rx.pop() {
                    Some(_) => fitted += 1,
                    None if stop.load(Ordering::Acquire) => break,
                    None => std::thread::yield_now(),
                }
            }
            fitted
        })
    });
    let t0 = Instant::now();
    let mut wingbeats = 0u64;
    let step_limit = beats.map(|b: u64| b * u64::from(n));
    loop {
        while handoff && !tx.has_room(1000, e.wingbeat_capacity() + 1000) {
            std::thread::yield_now();
        }
        for _ in 0..1000 {
            if handoff {
                if let StepEvent::Wingbeat(w) = e.step_unfitted() {
                    wingbeats += 1;
                    tx.push(0, w, e.completed_samples())
                        .expect("room was checked");
                }
            } else if let StepEvent::Wingbeat(_) = e.step() {
                wingbeats += 1;
            }
            if step_limit == Some(e.step_index()) {
                break;
            }
        }
        if step_limit.is_some_and(|l| e.step_index() >= l) || t0.elapsed().as_secs_f64() >= secs {
            break;
        }
    }
    stop.store(true, Ordering::Release);
    let fitted = publisher.map(|p| p.join().expect("publisher thread"));
    let dt = t0.elapsed().as_secs_f64();
    if let Some(f) = fitted {
        assert_eq!(f, wingbeats, "every wingbeat fitted");
    }
    let steps = e.step_index() as f64;
    let f = 240.0;
    println!(
        "{n} steps/beat: {:.0} steps/s ({:.0} ns/step, {:.1} evaluations/step), {wingbeats} wingbeats, RTF {:.1}",
        steps / dt,
        dt / steps * 1e9,
        e.evaluations() as f64 / steps,
        steps / dt / (f64::from(n) * f)
    );
    if beats.is_some() {
        println!("final state {:?}", e.state());
    }
}
