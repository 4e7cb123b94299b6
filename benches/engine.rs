//! The real-time engine, one wingbeat per iteration, at equal or better accuracy than before
//! (docs/model.md §15), against the way it was stepped before `realtime::stepper` in the same
//! run: the generic `solver::Rk4` at the old default of 200 steps per wingbeat plus a separate
//! step-boundary evaluation for the wingbeat tracker (`lift_and_input_power`, `stroke_rate`).
//! Then `WingRk4::plain` at 200 (the first stage kept, nothing else), `WingRk4` at the default
//! 120 (split at the lift switch, substeps, stage quadrature, series trigonometry), and the whole
//! `Engine::step` at 120 (with the divergence check, the wingbeat tracker and its Fourier fits),
//! and what the node's loop thread does instead: `Engine::step_unfitted` with the hand-off of
//! each completed wingbeat to a publisher thread that fits it (`realtime::wingbeat_ring`).
//! Wingbeats per second = elements per second in criterion's report; RTF = that / 240 Hz.
//!
//! `cargo bench --bench engine`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use flapwing::model::{Coefficients, State, WingModel, WingParameters};
use flapwing::realtime::stepper::WingRk4;
use flapwing::realtime::{Engine, EngineConfig};
use flapwing::solver::Rk4;
use std::hint::black_box;

/// The old default: plain RK4 at 200 steps per wingbeat.
const OLD_STEPS: u32 = 200;
/// The default now (`EngineConfig::default()`): the engine's stepper at 120.
const STEPS: u32 = 120;
fn b3() -> WingModel {
    let c = Coefficients {
        k_phi: 120.24,
        k_theta: 1388.6,
        k_psi: 11.31,
        m_max: 21.0,
    };
    WingModel::new(WingParameters {
        coefficients: c,
        ..Default::default()
    })
    .expect("model")
}

/// A state on the steady wingbeat (40 wingbeats from rest), so every branch is the usual one.
fn steady(m: &WingModel, steps: u32) -> (f64, State) {
    let h = 1.0 / f64::from(steps);
    let mut rk = Rk4::<6>::new(h);
    let mut y = m.rest_state();
    let mut t = 0.0;
    for _ in 0..40 * steps {
        rk.step(m, t, &mut y);
        t += h;
    }
    (t, y)
}

fn engine_step(c: &mut Criterion) {
    let m = b3();
    let mut g = c.benchmark_group("engine_wingbeat");
    g.throughput(Throughput::Elements(1));
    g.bench_function("baseline: generic Rk4 at 200 + boundary evaluation", |b| {
        let h = 1.0 / f64::from(OLD_STEPS);
        let (mut t, mut y) = steady(&m, OLD_STEPS);
        let mut rk = Rk4::<6>::new(h);
        b.iter(|| {
            for _ in 0..OLD_STEPS {
                rk.step(&m, t, &mut y);
                t += h;
                black_box(m.lift_and_input_power(t, &y));
                black_box(WingModel::stroke_rate(&y));
            }
        })
    });
    g.bench_function("WingRk4::plain at 200 (first stage kept)", |b| {
        let h = 1.0 / f64::from(OLD_STEPS);
        let (mut t, mut y) = steady(&m, OLD_STEPS);
        let mut rk = WingRk4::plain(h);
        b.iter(|| {
            for _ in 0..OLD_STEPS {
                black_box(rk.step(&m, t, &mut y));
                t += h;
            }
        })
    });
    g.bench_function("WingRk4 at 120 (the engine's stepper)", |b| {
        let h = 1.0 / f64::from(STEPS);
        let (mut t, mut y) = steady(&m, STEPS);
        let mut rk = WingRk4::new(h, &m);
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(rk.step(&m, t, &mut y));
                t += h;
            }
        })
    });
    g.bench_function("Engine::step at 120 (with the wingbeat tracker)", |b| {
        let mut e = Engine::new(m, EngineConfig::default());
        assert_eq!(e.config().steps_per_beat, STEPS);
        for _ in 0..40 * STEPS {
            e.step();
        }
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(e.step());
            }
        })
    });
    g.bench_function(
        "Engine::step_unfitted at 120 + hand-off (the node's loop thread; fits on another)",
        |b| {
            use flapwing::realtime::StepEvent;
            use flapwing::realtime::wingbeat_ring::wingbeat_ring;
            use std::sync::Arc;
            use std::sync::atomic::{AtomicBool, Ordering};
            let mut e = Engine::new(b3(), EngineConfig::default());
            for _ in 0..40 * STEPS {
                e.step();
            }
            let (mut tx, mut rx) = wingbeat_ring(1024, STEPS as usize + 2, 1024);
            let stop = Arc::new(AtomicBool::new(false));
            let stop_rx = stop.clone();
            let publisher = std::thread::spawn(move || {
                while !stop_rx.load(Ordering::Relaxed) {
                    if rx.pop().is_none() {
                        std::thread::yield_now();
                    }
                }
            });
            b.iter(|| {
                for _ in 0..STEPS {
                    if let StepEvent::Wingbeat(w) = e.step_unfitted() {
                        // A full ring (the publisher behind) drops it, as the node counts.
                        let _ = black_box(tx.push(0, w, e.completed_samples()));
                    }
                }
            });
            stop.store(true, Ordering::Relaxed);
            let _ = publisher.join();
        },
    );
    g.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion's plot backend needs fonts a bare machine may not have.
    config = Criterion::default().without_plots();
    targets = engine_step
}
criterion_main!(benches);
