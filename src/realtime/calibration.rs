//! The loop's step cost before the loop runs: a copy of the engine is timed, so that the start
//! and the first parameter changes are checked against the real-time budget before the loop
//! has measured itself ([`Telemetry::step_cost`](super::runtime::Telemetry::step_cost)).

use crate::realtime::Engine;
use crate::realtime::budget::{MIN_MEASURED_STEPS, StepCost};
use std::time::Instant;

/// Timings taken; the fastest counts (the others met a busy machine).
const RUNS: usize = 3;

/// Wall ns per step of `engine`'s case: the best of three runs of [`MIN_MEASURED_STEPS`] steps
/// on a copy (the engine itself is not touched).
pub fn calibrate(engine: &Engine) -> StepCost {
    let mut copy = engine.clone();
    // The first steps warm the caches and the stepper's kept stage.
    for _ in 0..64 {
        copy.step_unfitted();
    }
    let best = (0..RUNS)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..MIN_MEASURED_STEPS {
                copy.step_unfitted();
            }
            t0.elapsed().as_nanos() as f64 / MIN_MEASURED_STEPS as f64
        })
        .fold(f64::INFINITY, f64::min);
    StepCost {
        ns_per_step: best.max(1.0),
        substeps: engine.substeps(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{WingModel, WingParameters};
    use crate::realtime::EngineConfig;

    #[test]
    fn calibration_leaves_the_engine_alone_and_measures_a_cost() {
        let model = WingModel::new(WingParameters::default()).expect("model");
        let engine = Engine::new(model, EngineConfig::default());
        let c = calibrate(&engine);
        assert_eq!(engine.step_index(), 0);
        assert!(c.ns_per_step.is_finite() && c.ns_per_step >= 1.0, "{c:?}");
        assert_eq!(c.substeps, engine.substeps());
    }
}
