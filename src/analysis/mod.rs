//! From a model to the figures of a run: the protocol of thesis §3.1 ([`protocol`]), when its
//! motion repeats ([`steady`]), the stroke cycle ([`wingbeat`]), the Fourier fit ([`fourier`]),
//! the pattern ([`pattern`]) and the summary ([`summary`]). Pure, like the model.

pub mod actuated;
pub mod fourier;
pub mod pattern;
pub mod protocol;
pub mod steady;
pub mod summary;
pub mod wingbeat;

pub use pattern::Pattern;
pub use protocol::{Averaging, Outcome, RunOptions, Trajectory};
pub use summary::{RunSummary, SeriesRow};

use crate::model::WingModel;

/// Runs the protocol and analyses it: the one call behind `flapwing simulate`.
pub fn simulate(model: &WingModel, opts: &RunOptions) -> (RunSummary, Trajectory) {
    let traj = protocol::run(model, opts);
    let summary = summary::analyse(model, &traj, opts);
    (summary, traj)
}
