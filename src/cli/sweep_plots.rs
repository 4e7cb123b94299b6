//! The sweep's figures: contour maps of L and PL (thesis Fig. 3.2), of the stroke, rotation and
//! deviation amplitudes (Fig. 3.7, B.1-B.3) and the region map (Fig. 3.3), over the two swept
//! axes.

use anyhow::{Result, bail};
use flapwing::analysis::RunSummary;
use flapwing::plot::contour::{ContourGrid, ContourStyle, contour_map};
use flapwing::plot::regions::{RegionCell, region_map};
use flapwing::study::grid::Grid;
use flapwing::study::regions::thesis_region;
use flapwing::study::sweep::SweepRow;
use std::path::{Path, PathBuf};

fn label(axis: &str) -> String {
    match axis {
        "k_theta" => "Deviation stiffness coefficient k̂θ (–)".into(),
        "k_psi" => "Rotation stiffness coefficient k̂ψ (–)".into(),
        "k_phi" => "Stroke stiffness coefficient k̂φ (–)".into(),
        "m_max" => "Input torque coefficient M̂max (–)".into(),
        other => other.into(),
    }
}

/// Draws every map into `dir`; returns the files written.
pub fn draw(dir: &Path, grid: &Grid, rows: &[SweepRow]) -> Result<Vec<PathBuf>> {
    let axes = grid.swept_axes();
    if axes.len() != 2 {
        bail!("maps need exactly two swept axes");
    }
    let ((xn, x), (yn, y)) = (axes[0], axes[1]);
    if rows.len() != x.len() * y.len() {
        bail!(
            "maps need the whole grid ({} of {} cases)",
            rows.len(),
            x.len() * y.len()
        );
    }
    // Rows are in case order with the first swept axis fastest: already row-major (y, x).
    let field = |f: &dyn Fn(&RunSummary) -> f64| -> ContourGrid {
        ContourGrid {
            x: x.to_vec(),
            y: y.to_vec(),
            z: rows
                .iter()
                .map(|r| r.result.as_ref().ok().map(f).filter(|v| v.is_finite()))
                .collect(),
        }
    };
    let style = |title: &str, z: &str| ContourStyle {
        title: title.into(),
        x_label: label(xn),
        y_label: label(yn),
        z_label: z.into(),
        levels: 10,
    };
    let mut files = Vec::new();
    let maps: [(&str, &str, &str, &dyn Fn(&RunSummary) -> f64); 5] = [
        (
            "fig3_2a_lift_to_weight",
            "Lift-to-weight ratio (Fig. 3.2a)",
            "L (–)",
            &|s| s.lift_to_weight,
        ),
        (
            "fig3_2b_power_loading",
            "Mean power loading (Fig. 3.2b)",
            "PL (s/m)",
            &|s| s.power_loading_s_per_m,
        ),
        (
            "figB_1_stroke_amplitude",
            "Stroke amplitude (Fig. 3.7, B.1)",
            "Φ/2 (deg)",
            &|s| s.stroke_amplitude_deg,
        ),
        (
            "figB_2_rotation_amplitude",
            "Rotation amplitude (Fig. B.2)",
            "ψ amplitude (deg)",
            &|s| s.rotation_amplitude_deg,
        ),
        (
            "figB_3_deviation_amplitude",
            "Deviation amplitude (Fig. B.3)",
            "θ amplitude (deg)",
            &|s| s.deviation_amplitude_deg,
        ),
    ];
    for (stem, title, z, f) in maps {
        files.extend(contour_map(&field(f), &style(title, z), dir.join(stem))?);
    }
    // Region map: the thesis's regions need the (k̂θ, k̂ψ) plane.
    if (xn, yn) == ("k_theta", "k_psi") {
        let cells: Vec<RegionCell> = rows
            .iter()
            .map(|r| RegionCell {
                region: thesis_region(r.coefficients.k_theta, r.coefficients.k_psi),
                pattern: r
                    .result
                    .as_ref()
                    .map(|s| s.pattern)
                    .unwrap_or(flapwing::analysis::Pattern::Erratic),
                lift_to_weight: r
                    .result
                    .as_ref()
                    .ok()
                    .map(|s| s.lift_to_weight)
                    .filter(|v| v.is_finite()),
            })
            .collect();
        files.extend(region_map(
            x,
            y,
            &cells,
            &style("Regions and trajectory patterns (Fig. 3.3)", "L (–)"),
            dir.join("fig3_3_regions"),
        )?);
    }
    Ok(files)
}
