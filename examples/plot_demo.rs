//! Renders one figure of each type into a directory:
//! `cargo run --release --example plot_demo -- OUT_DIR` (default `plots`).
//!
//! The trajectory and kinematics figures use the last complete stroke cycle of two simulated
//! cases (R3, the default parameters, and B3); the contour and region maps use a synthetic
//! 100 × 10 grid over (k̂θ, k̂ψ) (an analytic function, not simulation results).

use flapwing::analysis::summary::{self, SeriesRow};
use flapwing::analysis::{Pattern, RunOptions, simulate};
use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::plot::{
    ContourGrid, ContourStyle, KinematicsStyle, RegionCell, TrajectoryCase, TrajectoryStyle,
    contour_map, kinematics, region_map, wing_trajectory,
};
use std::path::PathBuf;
use std::time::Instant;

/// Rows of the last complete stroke cycle of one simulated case.
fn last_cycle(coefficients: Coefficients) -> anyhow::Result<Vec<SeriesRow>> {
    let params = WingParameters {
        coefficients,
        ..Default::default()
    };
    let model = WingModel::new(params)?;
    let opts = RunOptions {
        keep_transient: false,
        ..Default::default()
    };
    let (_, traj) = simulate(&model, &opts);
    let rows = summary::series(&model, &traj);
    let last = rows.iter().map(|r| r.wingbeat).max().unwrap_or(0);
    let cycle: Vec<SeriesRow> = rows
        .into_iter()
        .filter(|r| r.wingbeat + 1 == last)
        .collect();
    let (lo, hi) = cycle
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.stroke_cycle), b.max(r.stroke_cycle))
        });
    anyhow::ensure!(
        lo < 0.01 && hi > 0.99,
        "the last complete cycle spans tau = {lo:.3}..{hi:.3}, not 0..1"
    );
    Ok(cycle)
}

/// Synthetic lift-to-weight over (k̂θ, k̂ψ), with a "diverged" corner without values.
fn synthetic_lift(kt: f64, kp: f64) -> Option<f64> {
    if kt < 200.0 && kp > 14.0 {
        return None;
    }
    let ridge = (-((kp - 4.0 - 0.004 * kt) / 4.0).powi(2)).exp();
    Some(0.3 + 1.2 * ridge * (1.0 - (-kt / 500.0).exp()) + 0.1 * (kt / 300.0).sin())
}

fn region_of(kt: f64, kp: f64) -> Option<u8> {
    match (kt, kp) {
        (kt, kp) if kt < 200.0 && kp > 14.0 => None,
        (kt, _) if kt < 450.0 => Some(1),
        (kt, kp) if kt < 1150.0 && kp <= 10.0 => Some(2),
        (_, kp) if kp <= 12.0 => Some(3),
        _ => Some(4),
    }
}

fn main() -> anyhow::Result<()> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "plots".into()));

    let x: Vec<f64> = (0..100).map(|i| 30.0 + 20.0 * f64::from(i)).collect();
    let y: Vec<f64> = (1..=10).map(|j| 2.0 * f64::from(j)).collect();
    let z: Vec<Option<f64>> = y
        .iter()
        .flat_map(|&kp| x.iter().map(move |&kt| synthetic_lift(kt, kp)))
        .collect();
    let grid = ContourGrid {
        x: x.clone(),
        y: y.clone(),
        z,
    };
    let style = ContourStyle {
        title: "Lift-to-weight ratio (synthetic data)".into(),
        ..Default::default()
    };
    let t0 = Instant::now();
    let files = contour_map(&grid, &style, out.join("contour_lift"))?;
    println!("contour map: {:?} in {:.0?}", files, t0.elapsed());

    let cells: Vec<RegionCell> = y
        .iter()
        .flat_map(|&kp| x.iter().map(move |&kt| (kt, kp)))
        .map(|(kt, kp)| {
            let region = region_of(kt, kp);
            let lift = synthetic_lift(kt, kp);
            let pattern = match region {
                None | Some(4) => Pattern::Erratic,
                Some(2) => Pattern::FigureOfEight,
                _ => Pattern::Oval,
            };
            RegionCell {
                region,
                pattern,
                lift_to_weight: lift,
            }
        })
        .collect();
    let style = ContourStyle {
        title: "Regions and trajectory patterns (synthetic data)".into(),
        ..Default::default()
    };
    let t0 = Instant::now();
    let files = region_map(&x, &y, &cells, &style, out.join("regions"))?;
    println!("region map: {:?} in {:.0?}", files, t0.elapsed());

    let r3 = last_cycle(Coefficients::default())?;
    let b3 = last_cycle(Coefficients {
        k_phi: 120.24,
        k_theta: 1388.6,
        k_psi: 11.31,
        m_max: 21.0,
    })?;
    let cases = [
        TrajectoryCase {
            label: "Case R3 (k̂_φ = 33.92, k̂_θ = 1410, k̂_ψ = 8)",
            rows: &r3,
        },
        TrajectoryCase {
            label: "Case B3 (k̂_φ = 120.24, k̂_θ = 1388.6, k̂_ψ = 11.31)",
            rows: &b3,
        },
    ];
    let t0 = Instant::now();
    let style = TrajectoryStyle {
        title: "Wing section trajectory over one stroke cycle".into(),
        ..Default::default()
    };
    let files = wing_trajectory(&cases, &style, out.join("trajectory"))?;
    println!("trajectory: {:?} in {:.0?}", files, t0.elapsed());

    let short = [
        TrajectoryCase {
            label: "R3",
            rows: &r3,
        },
        TrajectoryCase {
            label: "B3",
            rows: &b3,
        },
    ];
    let t0 = Instant::now();
    let style = KinematicsStyle {
        title: "Kinematics over one stroke cycle".into(),
    };
    let files = kinematics(&short, &style, out.join("kinematics"))?;
    println!("kinematics: {:?} in {:.0?}", files, t0.elapsed());
    Ok(())
}
