//! Figures of single runs: wing-section snapshots (thesis Fig. 3.4/4.4) and kinematics against
//! the stroke cycle (Fig. 3.5/4.5) over the last complete stroke cycle of each case.

use anyhow::{Result, bail};
use flapwing::analysis::{SeriesRow, Trajectory, summary};
use flapwing::model::WingModel;
use flapwing::plot::kinematics::{KinematicsStyle, kinematics};
use flapwing::plot::trajectory::{TrajectoryCase, TrajectoryStyle, wing_trajectory};
use std::path::{Path, PathBuf};

/// "k̂_φ = 33.92, k̂_θ = 1410, k̂_ψ = 8, M̂_max = 21" in the figures' markup (`_` subscripts),
/// each to at most two decimals as the thesis prints them (an optimiser's 106.49255796576776
/// is 106.49).
pub fn coefficient_label(c: &flapwing::model::Coefficients) -> String {
    let d = thesis_digits;
    format!(
        "k̂_φ = {}, k̂_θ = {}, k̂_ψ = {}, M̂_{{max}} = {}",
        d(c.k_phi),
        d(c.k_theta),
        d(c.k_psi),
        d(c.m_max)
    )
}

/// `x` rounded to two decimals, trailing zeros dropped: 1410.0 -> "1410", 1388.60 -> "1388.6".
fn thesis_digits(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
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

#[cfg(test)]
mod tests {
    #[test]
    fn labels_print_the_thesis_digits() {
        let c = flapwing::model::Coefficients {
            k_phi: 106.49255796576776,
            k_theta: 1410.0,
            k_psi: 11.3,
            m_max: 21.0,
        };
        assert_eq!(
            super::coefficient_label(&c),
            "k̂_φ = 106.49, k̂_θ = 1410, k̂_ψ = 11.3, M̂_{max} = 21"
        );
    }
}
