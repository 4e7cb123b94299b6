//! The sweep's figures (thesis Fig. 3.2, 3.3, 3.7, B.1-B.3): filled in once `flapwing::plot` exists.

use anyhow::Result;
use flapwing::study::grid::Grid;
use flapwing::study::sweep::SweepRow;
use std::path::{Path, PathBuf};

pub fn draw(_dir: &Path, _grid: &Grid, _rows: &[SweepRow]) -> Result<Vec<PathBuf>> {
    anyhow::bail!("plotting is not available yet")
}
