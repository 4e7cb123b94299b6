//! The parameter sweep of thesis §3.2: every case of a grid through the same protocol as
//! `simulate`, in parallel (rayon), results in case order whatever the completion order.
//! Progress is reported through an observer so that the numerics stay free of I/O.

use super::grid::{Grid, Shard};
use crate::analysis::{self, RunOptions, RunSummary};
use crate::model::{Coefficients, ModelError, WingModel, WingParameters};
use rayon::prelude::*;

/// One case of a sweep.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// Position in the whole grid (0-based), so shards can be merged.
    pub index: usize,
    pub coefficients: Coefficients,
    /// The run's summary, or why the case could not be run at all.
    pub result: Result<RunSummary, ModelError>,
}

/// Runs one case with `base`'s morphology and options and the given coefficients.
pub fn run_case(
    base: &WingParameters,
    opts: &RunOptions,
    c: Coefficients,
) -> Result<RunSummary, ModelError> {
    let mut p = *base;
    p.coefficients = c;
    let model = WingModel::new(p)?;
    let traj = analysis::protocol::run(&model, opts);
    Ok(analysis::summary::analyse(&model, &traj, opts))
}

/// Runs the cases of `shard` in parallel on the current rayon pool; `progress` is called once
/// per finished case (from any thread).
pub fn run(
    base: &WingParameters,
    opts: &RunOptions,
    grid: &Grid,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> Vec<SweepRow> {
    let indices: Vec<usize> = shard.indices(grid.len()).collect();
    // One case per rayon job: with rayon's default splitting a worker ends up running a run of
    // ~100 cases alone that the idle one cannot steal from (~1 s of the default sweep).
    indices
        .par_iter()
        .with_max_len(1)
        .map(|&index| {
            let coefficients = grid.case(index);
            let result = run_case(base, opts, coefficients);
            progress();
            SweepRow {
                index,
                coefficients,
                result,
            }
        })
        .collect()
}
