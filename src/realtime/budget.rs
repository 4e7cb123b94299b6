//! What the real-time loop can integrate: the steps per wall second a case needs at a real-time
//! factor, against the steps per second the loop measured that it can do. Pure: the loop times
//! itself and passes in what it measured ([`StepTimer`] only adds up what it is given).

use super::pacing::Rate;
use super::stepper::substeps_for;
use crate::model::WingModel;
use crate::readable::Readable;
use thiserror::Error;

/// Share of the measured capacity a case may need. The rest is the loop's margin: tick jitter,
/// the wingbeat hand-off and the publisher on a shared core, and the noise of the measurement.
pub const USABLE_SHARE: f64 = 0.5;

/// Steps a measurement must cover before it counts.
pub const MIN_MEASURED_STEPS: u64 = 2000;

/// What the loop measured: wall nanoseconds per step, at this many substeps per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCost {
    pub ns_per_step: f64,
    pub substeps: u32,
}

impl StepCost {
    /// Steps per wall second at this cost.
    pub fn capacity(&self) -> f64 {
        1e9 / self.ns_per_step
    }

    /// The cost of a step of `substeps` substeps: dearer in proportion to more substeps, never
    /// assumed cheaper than measured (a step's fixed work does not shrink).
    pub fn at_substeps(&self, substeps: u32) -> StepCost {
        let ratio = f64::from(substeps.max(1)) / f64::from(self.substeps.max(1));
        StepCost {
            ns_per_step: self.ns_per_step * ratio.max(1.0),
            substeps,
        }
    }
}

/// Steps per wall second that `rate` needs for a wing at `frequency` Hz integrated at
/// `steps_per_beat` steps per wingbeat (None when free-running: no deadline).
pub fn steps_needed(rate: Rate, frequency: f64, steps_per_beat: u32) -> Option<f64> {
    match rate {
        Rate::Factor(r) => Some(r * frequency * f64::from(steps_per_beat)),
        Rate::Max => None,
    }
}

/// Substeps per step that `model` takes at `steps_per_beat` (the engine's stepper's rule).
pub fn substeps(model: &WingModel, steps_per_beat: u32) -> u32 {
    substeps_for(
        1.0 / f64::from(steps_per_beat.max(4)),
        model.stiffest_mode(),
    )
}

/// What every case must fit: the node's real-time factor and steps per wingbeat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pace {
    pub rate: Rate,
    pub steps_per_beat: u32,
}

impl Pace {
    /// [`check`] at this pace.
    pub fn check(&self, model: &WingModel, measured: Option<StepCost>) -> Result<(), OverBudget> {
        check(model, self.rate, self.steps_per_beat, measured)
    }
}

/// A case the loop cannot integrate in real time.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "needs {} steps/s in real time (rate {} × {} Hz × {} steps per wingbeat{}), more than the \
     {} steps/s the real-time loop may use: it measured {} steps/s at most, and keeps {} % of \
     it as margin",
    Readable(*needed),
    Readable(*rate),
    Readable(*frequency),
    steps_per_beat,
    if *substeps > 1 { format!(", {substeps} substeps each") } else { String::new() },
    Readable(capacity * USABLE_SHARE),
    Readable(*capacity),
    Readable(100.0 * (1.0 - USABLE_SHARE))
)]
pub struct OverBudget {
    pub needed: f64,
    pub rate: f64,
    pub frequency: f64,
    pub steps_per_beat: u32,
    pub substeps: u32,
    /// Steps per second the loop can do at this case's substeps.
    pub capacity: f64,
}

/// Checks that `model` at `rate` and `steps_per_beat` fits the loop's `measured` cost (nothing
/// measured yet, or free-running: it fits).
pub fn check(
    model: &WingModel,
    rate: Rate,
    steps_per_beat: u32,
    measured: Option<StepCost>,
) -> Result<(), OverBudget> {
    let frequency = model.frequency();
    let (Some(needed), Some(measured)) = (steps_needed(rate, frequency, steps_per_beat), measured)
    else {
        return Ok(());
    };
    let substeps = substeps(model, steps_per_beat);
    let capacity = measured.at_substeps(substeps).capacity();
    if needed <= USABLE_SHARE * capacity {
        return Ok(());
    }
    Err(OverBudget {
        needed,
        rate: match rate {
            Rate::Factor(r) => r,
            Rate::Max => f64::INFINITY,
        },
        frequency,
        steps_per_beat,
        substeps,
        capacity,
    })
}

/// Batches of steps a measurement keeps (the latest, if more were timed).
const TIMED_BATCHES: usize = 256;

/// Times the loop's batches of steps until a measurement covers [`MIN_MEASURED_STEPS`]; the
/// measurement is the median batch's cost per step, so that a batch the shared machine
/// preempted does not make every step look dearer. Fixed storage: recording never allocates.
#[derive(Debug, Clone, Copy)]
pub struct StepTimer {
    /// Wall ns per step of the latest batches (a ring).
    per_step: [f64; TIMED_BATCHES],
    batches: usize,
    steps: u64,
}

impl Default for StepTimer {
    fn default() -> Self {
        Self {
            per_step: [0.0; TIMED_BATCHES],
            batches: 0,
            steps: 0,
        }
    }
}

impl StepTimer {
    /// A batch of `steps` steps took `ns` nanoseconds of the loop's wall time.
    pub fn record(&mut self, ns: u64, steps: u64) {
        if steps == 0 {
            return;
        }
        self.per_step[self.batches % TIMED_BATCHES] = ns as f64 / steps as f64;
        self.batches += 1;
        self.steps += steps;
    }

    /// Nanoseconds per step, if enough steps were timed (then the timing starts again).
    pub fn take(&mut self) -> Option<f64> {
        if self.steps < MIN_MEASURED_STEPS {
            return None;
        }
        let n = self.batches.min(TIMED_BATCHES);
        let kept = &mut self.per_step[..n];
        let (_, median, _) = kept.select_nth_unstable_by(n / 2, f64::total_cmp);
        let ns = *median;
        self.batches = 0;
        self.steps = 0;
        Some(ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Coefficients, WingParameters};

    fn model(f: f64, c: Coefficients) -> WingModel {
        let mut p = WingParameters::default();
        p.insect.flap_frequency = f;
        p.coefficients = c;
        WingModel::new(p).expect("model")
    }

    const COST: StepCost = StepCost {
        ns_per_step: 350.0,
        substeps: 1,
    };

    #[test]
    fn steps_needed_is_rate_times_frequency_times_steps() {
        assert_eq!(steps_needed(Rate::Factor(1.0), 240.0, 120), Some(28_800.0));
        assert_eq!(steps_needed(Rate::Factor(0.01), 240.0, 120), Some(288.0));
        assert_eq!(steps_needed(Rate::Max, 240.0, 120), None);
    }

    #[test]
    fn a_case_within_half_the_capacity_fits_and_one_beyond_is_refused() {
        let r3 = model(240.0, Coefficients::default());
        // 350 ns per step: 2.86 million steps/s, 1.43 million usable.
        assert_eq!(check(&r3, Rate::Factor(1.0), 120, Some(COST)), Ok(()));
        assert_eq!(check(&r3, Rate::Factor(49.0), 120, Some(COST)), Ok(()));
        let e = check(&r3, Rate::Factor(50.0), 120, Some(COST)).expect_err("over");
        assert_eq!(e.needed, 1_440_000.0);
        assert!(
            e.to_string().starts_with(
                "needs 1.44e6 steps/s in real time (rate 50 × 240 Hz × 120 steps per wingbeat), \
                 more than the 1.42857e6 steps/s the real-time loop may use: it measured \
                 2.85714e6 steps/s at most, and keeps 50 % of it as margin"
            ),
            "{e}"
        );
        // Free-running, or nothing measured yet: no deadline to check against.
        assert_eq!(check(&r3, Rate::Max, 120, Some(COST)), Ok(()));
        assert_eq!(check(&r3, Rate::Factor(1e6), 120, None), Ok(()));
        // A thousand hertz at real time: 120 000 steps/s.
        assert_eq!(
            check(
                &model(1000.0, Coefficients::default()),
                Rate::Factor(1.0),
                120,
                Some(COST)
            ),
            Ok(())
        );
    }

    #[test]
    fn stiffer_springs_cost_their_substeps() {
        // A3's deviation spring (k̂θ = 5e4) takes seven substeps at 100 steps per wingbeat.
        let a3 = Coefficients {
            k_phi: 113.68,
            k_theta: 50_000.0,
            k_psi: 21.5,
            m_max: 21.0,
        };
        let m = model(240.0, a3);
        assert_eq!(substeps(&m, 100), 7);
        // 10 × 240 × 100 = 240 000 steps/s: fits at one substep, not at seven.
        assert_eq!(
            check(
                &model(240.0, Coefficients::default()),
                Rate::Factor(10.0),
                100,
                Some(COST)
            ),
            Ok(())
        );
        let slow = StepCost {
            ns_per_step: 1000.0,
            substeps: 1,
        };
        let e = check(&m, Rate::Factor(10.0), 100, Some(slow)).expect_err("7 substeps");
        assert_eq!(e.substeps, 7);
        assert!((e.capacity - 1e9 / 7000.0).abs() < 1e-6);
        assert!(
            e.to_string()
                .contains("100 steps per wingbeat, 7 substeps each"),
            "{e}"
        );
        // Measured at more substeps than the new case takes: not assumed cheaper.
        let at7 = StepCost {
            ns_per_step: 2000.0,
            substeps: 7,
        };
        assert_eq!(at7.at_substeps(1).ns_per_step, 2000.0);
        assert_eq!(at7.at_substeps(14).ns_per_step, 4000.0);
    }

    #[test]
    fn the_timer_counts_only_enough_steps() {
        let mut t = StepTimer::default();
        t.record(100_000, 500);
        assert_eq!(t.take(), None);
        t.record(0, 0);
        t.record(525_000, 1500);
        // The median of two batches, 200 and 350 ns per step: the upper one.
        assert_eq!(t.take(), Some(350.0));
        assert_eq!(t.take(), None);
    }

    /// A batch the machine preempted (50 times dearer) moves the median, not the measurement.
    #[test]
    fn a_preempted_batch_does_not_count() {
        let mut t = StepTimer::default();
        for k in 0..100 {
            let ns = if k == 37 { 50 * 29 * 350 } else { 29 * 350 };
            t.record(ns, 29);
        }
        assert_eq!(t.take(), Some(350.0));
        // More batches than kept: the latest count.
        for _ in 0..TIMED_BATCHES {
            t.record(29 * 1000, 29);
        }
        for _ in 0..TIMED_BATCHES {
            t.record(29 * 400, 29);
        }
        assert_eq!(t.take(), Some(400.0));
    }
}
