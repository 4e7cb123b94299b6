//! One 40-wingbeat case (R3 of Table 3.1) at rtol 1e-6: the whole `simulate` (integration and
//! analysis), the integration alone, and one derivative evaluation. The work counters (steps,
//! evaluations) are printed once so that time per evaluation can be read off.
//!
//! `cargo bench --bench simulate`; the SciPy baseline of the same model is
//! `benches/scipy_baseline.py` (see benches/README.md).

use criterion::{Criterion, criterion_group, criterion_main};
use flapwing::analysis::{self, RunOptions, protocol};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::solver::OdeSystem;
use std::hint::black_box;

fn r3() -> WingModel {
    WingModel::new(WingParameters {
        coefficients: Coefficients {
            k_phi: 33.92,
            k_theta: 1410.0,
            k_psi: 8.0,
            m_max: 21.0,
        },
        ..Default::default()
    })
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let model = r3();
    let opts = RunOptions::default();
    let (summary, traj) = analysis::simulate(&model, &opts);
    eprintln!(
        "R3, rtol {:e}: {} steps, {} rejected, {} derivative evaluations, L = {:.6}",
        opts.rtol,
        traj.stats.accepted,
        traj.stats.rejected,
        traj.stats.evaluations,
        summary.lift_to_weight
    );
    c.bench_function("r3_simulate_40_beats", |b| {
        b.iter(|| analysis::simulate(black_box(&model), black_box(&opts)))
    });
    c.bench_function("r3_integrate_40_beats", |b| {
        b.iter(|| protocol::run(black_box(&model), black_box(&opts)))
    });
    // A representative state from the steady wingbeat.
    let y = traj.samples[traj.samples.len() / 3].1;
    c.bench_function("rhs_evaluation", |b| {
        let mut dy = [0.0; 6];
        b.iter(|| {
            model.rhs(black_box(35.3), black_box(&y), &mut dy);
            black_box(dy)
        })
    });
    c.bench_function("outputs_evaluation", |b| {
        b.iter(|| black_box(model.outputs(black_box(35.3), black_box(&y))))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
