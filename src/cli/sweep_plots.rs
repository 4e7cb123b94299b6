//! The sweep's figures: contour maps of L and PL (thesis Fig. 3.2), of the stroke, rotation and
//! deviation amplitudes (Fig. 3.7, B.1-B.3) and the region map (Fig. 3.3), over the two swept
//! axes. Drawn from the results of a run, or from a (merged) sweep CSV.

use anyhow::{Result, bail};
use flapwing::analysis::Pattern;
use flapwing::model::Coefficients;
use flapwing::plot::contour::{ContourGrid, ContourStyle, contour_map};
use flapwing::plot::regions::{RegionCell, region_map};
use flapwing::study::regions::thesis_region;
use flapwing::study::sweep::SweepRow;
use flapwing::study::table::{SweepTable, split_line};
use std::path::{Path, PathBuf};

/// One contour map: file stem, title, colour-bar label and the value it shows.
type MapSpec<'a> = (&'a str, &'a str, &'a str, &'a dyn Fn(&Cell) -> Option<f64>);

/// What the maps need of one case.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    pub coefficients: Coefficients,
    pub lift_to_weight: Option<f64>,
    pub power_loading: Option<f64>,
    pub stroke_amplitude: Option<f64>,
    pub rotation_amplitude: Option<f64>,
    pub deviation_amplitude: Option<f64>,
    pub pattern: Pattern,
}

impl From<&SweepRow> for Cell {
    fn from(r: &SweepRow) -> Self {
        let s = r.result.as_ref().ok();
        let f = |g: fn(&flapwing::analysis::RunSummary) -> f64| s.map(g).filter(|v| v.is_finite());
        Cell {
            coefficients: r.coefficients,
            lift_to_weight: f(|s| s.lift_to_weight),
            power_loading: f(|s| s.power_loading_s_per_m),
            stroke_amplitude: f(|s| s.stroke_amplitude_deg),
            rotation_amplitude: f(|s| s.rotation_amplitude_deg),
            deviation_amplitude: f(|s| s.deviation_amplitude_deg),
            pattern: s.map(|s| s.pattern).unwrap_or(Pattern::Erratic),
        }
    }
}

/// Cells from a sweep table (e.g. after `flapwing merge`).
pub fn cells_from_table(t: &SweepTable) -> Result<Vec<Cell>> {
    let header = split_line(&t.header);
    let col = |name: &str| -> Result<usize> {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| anyhow::anyhow!("sweep file has no `{name}` column"))
    };
    let idx = [
        col("coefficients.k_phi")?,
        col("coefficients.k_theta")?,
        col("coefficients.k_psi")?,
        col("coefficients.m_max")?,
        col("lift_to_weight")?,
        col("power_loading_s_per_m")?,
        col("stroke_amplitude_deg")?,
        col("rotation_amplitude_deg")?,
        col("deviation_amplitude_deg")?,
        col("pattern")?,
    ];
    t.rows
        .iter()
        .map(|(i, line)| {
            let f = split_line(line);
            let num = |k: usize| {
                f.get(idx[k])
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
            };
            let need =
                |k: usize| num(k).ok_or_else(|| anyhow::anyhow!("case {i}: bad coefficient"));
            Ok(Cell {
                coefficients: Coefficients {
                    k_phi: need(0)?,
                    k_theta: need(1)?,
                    k_psi: need(2)?,
                    m_max: need(3)?,
                },
                lift_to_weight: num(4),
                power_loading: num(5),
                stroke_amplitude: num(6),
                rotation_amplitude: num(7),
                deviation_amplitude: num(8),
                pattern: match f.get(idx[9]).map(String::as_str) {
                    Some("oval") => Pattern::Oval,
                    Some("figure-of-eight") => Pattern::FigureOfEight,
                    _ => Pattern::Erratic,
                },
            })
        })
        .collect()
}

fn label(axis: &str) -> String {
    match axis {
        "k_theta" => "Deviation stiffness coefficient k̂_θ (–)".into(),
        "k_psi" => "Rotation stiffness coefficient k̂_ψ (–)".into(),
        "k_phi" => "Stroke stiffness coefficient k̂_φ (–)".into(),
        "m_max" => "Input torque coefficient M̂_{max} (–)".into(),
        other => other.into(),
    }
}

fn coordinate(c: &Coefficients, axis: &str) -> f64 {
    match axis {
        "k_theta" => c.k_theta,
        "k_psi" => c.k_psi,
        "k_phi" => c.k_phi,
        _ => c.m_max,
    }
}

/// Draws every map into `dir`; returns the files written. The cells must fill a product grid
/// over exactly two varying coefficients.
pub fn draw(dir: &Path, cells: &[Cell]) -> Result<Vec<PathBuf>> {
    let axes = ["k_theta", "k_psi", "k_phi", "m_max"];
    let values = |axis: &str| -> Vec<f64> {
        let mut v: Vec<f64> = cells
            .iter()
            .map(|c| coordinate(&c.coefficients, axis))
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let swept: Vec<(&str, Vec<f64>)> = axes
        .iter()
        .map(|a| (*a, values(a)))
        .filter(|(_, v)| v.len() > 1)
        .collect();
    if swept.len() != 2 {
        bail!(
            "maps need exactly two swept coefficients (got {})",
            swept.len()
        );
    }
    let ((xn, x), (yn, y)) = (&swept[0], &swept[1]);
    if cells.len() != x.len() * y.len() {
        bail!(
            "maps need the whole grid ({} of {} cases)",
            cells.len(),
            x.len() * y.len()
        );
    }
    // Place each cell by its coordinates (row-major: y outer, x inner).
    let mut grid: Vec<Option<&Cell>> = vec![None; cells.len()];
    for c in cells {
        let ix = x.partition_point(|v| *v < coordinate(&c.coefficients, xn));
        let iy = y.partition_point(|v| *v < coordinate(&c.coefficients, yn));
        grid[iy * x.len() + ix] = Some(c);
    }
    let field = |f: &dyn Fn(&Cell) -> Option<f64>| ContourGrid {
        x: x.clone(),
        y: y.clone(),
        z: grid.iter().map(|c| c.and_then(f)).collect(),
    };
    let style = |title: &str, z: &str| ContourStyle {
        title: title.into(),
        x_label: label(xn),
        y_label: label(yn),
        z_label: z.into(),
        levels: 10,
    };
    let mut files = Vec::new();
    let maps: [MapSpec; 5] = [
        (
            "fig3_2a_lift_to_weight",
            "Lift-to-weight ratio (Fig. 3.2a)",
            "L (–)",
            &|c| c.lift_to_weight,
        ),
        (
            "fig3_2b_power_loading",
            "Mean power loading (Fig. 3.2b)",
            "PL (s/m)",
            &|c| c.power_loading,
        ),
        (
            "figB_1_stroke_amplitude",
            "Stroke amplitude (Fig. 3.7, B.1)",
            "φ amplitude (deg)",
            &|c| c.stroke_amplitude,
        ),
        (
            "figB_2_rotation_amplitude",
            "Rotation amplitude (Fig. B.2)",
            "ψ amplitude (deg)",
            &|c| c.rotation_amplitude,
        ),
        (
            "figB_3_deviation_amplitude",
            "Deviation amplitude (Fig. B.3)",
            "θ amplitude (deg)",
            &|c| c.deviation_amplitude,
        ),
    ];
    for (stem, title, z, f) in maps {
        files.extend(contour_map(&field(f), &style(title, z), dir.join(stem))?);
    }
    // The thesis's regions live in the (k̂θ, k̂ψ) plane.
    if (*xn, *yn) == ("k_theta", "k_psi") {
        let cells: Vec<RegionCell> = grid
            .iter()
            .map(|c| RegionCell {
                region: c.and_then(|c| thesis_region(c.coefficients.k_theta, c.coefficients.k_psi)),
                pattern: c.map(|c| c.pattern).unwrap_or(Pattern::Erratic),
                lift_to_weight: c.and_then(|c| c.lift_to_weight),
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
