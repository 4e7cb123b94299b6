//! The real-time engine's step, one wingbeat (200 steps) per iteration, against the way it was
//! stepped before `realtime::stepper` in the same run: the generic `solver::Rk4` plus a separate
//! step-boundary evaluation for the wingbeat tracker (`lift_and_input_power`, `stroke_rate`).
//! Also the whole `Engine::step` (stepper, divergence check, wingbeat tracker, Fourier fits).
//! Steps per second = elements per second in criterion's report; RTF = that / (200 · 240 Hz).
//!
//! `cargo bench --bench engine`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use flapwing::model::{Coefficients, State, WingModel, WingParameters};
use flapwing::realtime::stepper::WingRk4;
use flapwing::realtime::{Engine, EngineConfig};
use flapwing::solver::Rk4;
use std::hint::black_box;

const STEPS: u32 = 200;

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
fn steady(m: &WingModel) -> (f64, State) {
    let h = 1.0 / f64::from(STEPS);
    let mut rk = Rk4::<6>::new(h);
    let mut y = m.rest_state();
    let mut t = 0.0;
    for _ in 0..40 * STEPS {
        rk.step(m, t, &mut y);
        t += h;
    }
    (t, y)
}

fn engine_step(c: &mut Criterion) {
    let m = b3();
    let h = 1.0 / f64::from(STEPS);
    let (t0, y0) = steady(&m);
    let mut g = c.benchmark_group("engine_step");
    g.throughput(Throughput::Elements(u64::from(STEPS)));
    g.bench_function("baseline: generic Rk4 + boundary evaluation", |b| {
        let mut rk = Rk4::<6>::new(h);
        let (mut t, mut y) = (t0, y0);
        b.iter(|| {
            for _ in 0..STEPS {
                rk.step(&m, t, &mut y);
                t += h;
                black_box(m.lift_and_input_power(t, &y));
                black_box(WingModel::stroke_rate(&y));
            }
        })
    });
    g.bench_function("WingRk4 (first stage kept, shared drive)", |b| {
        let mut rk = WingRk4::new(h);
        let (mut t, mut y) = (t0, y0);
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(rk.step(&m, t, &mut y));
                t += h;
            }
        })
    });
    g.bench_function("Engine::step (with the wingbeat tracker)", |b| {
        let mut e = Engine::new(
            m,
            EngineConfig {
                steps_per_beat: STEPS,
                ..Default::default()
            },
        );
        for _ in 0..40 * STEPS {
            e.step();
        }
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(e.step());
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion's plot backend needs fonts a bare machine may not have.
    config = Criterion::default().without_plots();
    targets = engine_step
}
criterion_main!(benches);
