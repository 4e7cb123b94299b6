//! Periodicity of a run and the trajectory pattern of thesis §4.4: oval (deviation at the stroke
//! frequency), figure-of-eight (deviation at twice the stroke frequency), or erratic (not
//! periodic at the drive period).

use crate::model::State;
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pattern {
    Oval,
    FigureOfEight,
    Erratic,
}

impl Pattern {
    pub fn name(self) -> &'static str {
        match self {
            Self::Oval => "oval",
            Self::FigureOfEight => "figure-of-eight",
            Self::Erratic => "erratic",
        }
    }
}

/// Relative change of the state over `period` drive periods, at the last `beats` period
/// boundaries: max over boundaries and components of |y(n) − y(n − period)| / scale.
/// `scale` holds one positive scale per state component.
pub fn recurrence(period_states: &[State], period: usize, beats: usize, scale: &State) -> f64 {
    let n = period_states.len();
    if n < period + 2 {
        return f64::INFINITY;
    }
    let first = n.saturating_sub(beats).max(period);
    let mut worst: f64 = 0.0;
    for i in first..n {
        for k in 0..scale.len() {
            let d = (period_states[i][k] - period_states[i - period][k]).abs() / scale[k];
            worst = worst.max(d);
        }
    }
    if worst.is_nan() { f64::INFINITY } else { worst }
}

/// Smallest period (in drive periods, up to `max_period`) at which the motion repeats to
/// within `tol`; None if it does not.
pub fn period(
    period_states: &[State],
    beats: usize,
    scale: &State,
    tol: f64,
    max_period: usize,
) -> Option<usize> {
    (1..=max_period).find(|&p| recurrence(period_states, p, beats, scale) < tol)
}

/// The pattern from the period and the deviation's response frequency relative to the stroke's.
pub fn classify(period: Option<usize>, omega_phi: f64, omega_theta: f64) -> Pattern {
    match period {
        Some(1) if omega_theta >= 1.5 * omega_phi => Pattern::FigureOfEight,
        Some(1) => Pattern::Oval,
        _ => Pattern::Erratic,
    }
}
