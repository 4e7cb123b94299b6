//! The fixed-step engine alone, free-running on one core: steps per second and the real-time
//! factor that allows (the ceiling of `flapwing node --rate max`, before any publishing).
//!
//! `cargo run --release --example engine_rate -- [STEPS_PER_BEAT] [SECONDS | BEATSb]`
//!
//! `BEATSb` (e.g. `20000b`) runs a fixed amount of work instead, that many drive periods of
//! simulated time, for timing the whole process from outside; it prints the final state so that
//! two builds can be seen to compute the same thing.

use flapwing::model::{WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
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
    let t0 = Instant::now();
    let mut wingbeats = 0u64;
    let step_limit = beats.map(|b: u64| b * u64::from(n));
    loop {
        for _ in 0..1000 {
            if let StepEvent::Wingbeat(_) = e.step() {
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
    let dt = t0.elapsed().as_secs_f64();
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
