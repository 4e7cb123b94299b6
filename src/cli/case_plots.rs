//! Figures of single runs: wing-section snapshots (thesis Fig. 3.4/4.4) and kinematics against
//! the stroke cycle (Fig. 3.5/4.5) over the last complete stroke cycle of each case.

use anyhow::{Result, bail};
use flapwing::analysis::{SeriesRow, Trajectory, summary};
use flapwing::model::WingModel;
use flapwing::plot::kinematics::{KinematicsStyle, kinematics};
use flapwing::plot::trajectory::{TrajectoryCase, TrajectoryStyle, wing_trajectory};
use std::path::{Path, PathBuf};

/// "k̂_φ = 33.92, k̂_θ = 1410, k̂_ψ = 8, M̂_max = 21" in the figures' markup (`_` subscripts).
pub fn coefficient_label(c: &flapwing::model::Coefficients) -> String {
    format!(
        "k̂_φ = {}, k̂_θ = {}, k̂_ψ = {}, M̂_{{max}} = {}",
        c.k_phi, c.k_theta, c.k_psi, c.m_max
    )
}

/// One labelled run.
pub struct Case<'a> {
    pub label: String,
    pub model: &'a WingModel,
    pub trajectory: &'a Trajectory,
}

/// Writes `<dir>/<prefix>trajectory.{png,svg}` and `<dir>/<prefix>kinematics.{png,svg}`;
/// `title` is appended to the figures' titles (e.g. ": cases R1-R4", or empty).
pub fn draw(dir: &Path, prefix: &str, title: &str, cases: &[Case]) -> Result<Vec<PathBuf>> {
    let cycles: Vec<(String, Vec<SeriesRow>)> = cases
        .iter()
        .map(|c| {
            (
                c.label.clone(),
                summary::last_stroke_cycle(c.model, c.trajectory),
            )
        })
        .collect();
    if let Some((label, _)) = cycles.iter().find(|(_, rows)| rows.is_empty()) {
        bail!("{label}: no complete stroke cycle to draw (fewer than two stroke minima)");
    }
    let traces: Vec<TrajectoryCase> = cycles
        .iter()
        .map(|(label, rows)| TrajectoryCase { label, rows })
        .collect();
    let m = &cases[0].model.params().morphology;
    let mut files = wing_trajectory(
        &traces,
        &TrajectoryStyle {
            title: format!("Wing trajectory over the last stroke cycle{title}"),
            wing_length_m: m.wing_length,
            chord_m: m.mean_chord,
            ..Default::default()
        },
        dir.join(format!("{prefix}trajectory")),
    )?;
    files.extend(kinematics(
        &traces,
        &KinematicsStyle {
            title: format!("Wing kinematics and force coefficient{title}"),
        },
        dir.join(format!("{prefix}kinematics")),
    )?);
    Ok(files)
}
