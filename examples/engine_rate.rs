//! The fixed-step engine alone, free-running on one core: steps per second and the real-time
//! factor that allows (the ceiling of `flapwing node --rate max`, before any publishing).
//! `cargo run --release --example engine_rate -- [STEPS_PER_BEAT] [SECONDS]`

use flapwing::model::{WingModel, WingParameters};
use flapwing::realtime::{Engine, EngineConfig, StepEvent};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: u32 = a.first().and_then(|s| s.parse().ok()).unwrap_or(200);
    let secs: f64 = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let model = WingModel::new(WingParameters::default()).expect("model");
    let config = EngineConfig {
        steps_per_beat: n,
        ..EngineConfig::default()
    };
    let mut e = Engine::new(model, config);
    let t0 = Instant::now();
    let mut beats = 0u64;
    while t0.elapsed().as_secs_f64() < secs {
        for _ in 0..1000 {
            if let StepEvent::Wingbeat(_) = e.step() {
                beats += 1;
            }
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    let steps = e.step_index() as f64;
    let f = 240.0;
    println!(
        "{n} steps/beat: {:.0} steps/s ({:.0} ns/step, {:.1} evaluations/step), {beats} wingbeats, RTF {:.1}",
        steps / dt,
        dt / steps * 1e9,
        e.evaluations() as f64 / steps,
        steps / dt / (f64::from(n) * f)
    );
}
