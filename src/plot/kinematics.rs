//! The kinematics over one stroke cycle (thesis Fig. 3.5, 4.5): four stacked panels against the
//! stroke cycle τ, (a) stroke φ, (b) rotation ψ, (c) deviation θ in degrees and (d) the
//! aerodynamic force coefficient C_F (`WingOutputs::force_coefficient`). The upstroke
//! (τ ≥ 0.5) is shaded grey; each case is one line (Okabe-Ito colours, with different dashes so
//! that the figure also reads in black and white).

use super::colormap::PALETTE;
use super::frame::{self, Axis, Frame, LABEL_FONT, Side};
use super::legend::{self, Entry, Symbol};
use super::stroke::{self, Stroke};
use super::text::{self, HAlign, Style, VAlign};
use super::trajectory::TrajectoryCase;
use super::{Area, Drawn, Figure, Format, PlotError, write_figure};
use crate::analysis::SeriesRow;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const WIDTH: f64 = 1800.0;
const TITLE_H: f64 = 100.0;
const LEGEND_H: f64 = 80.0;
const PANEL_LABEL_H: f64 = 56.0;
const PLOT_H: f64 = 330.0;
const TICKS_H: f64 = 64.0;
const XLABEL_H: f64 = 80.0;
const LEFT: f64 = 210.0;
const RIGHT: f64 = 50.0;
const PANELS: usize = 4;
/// Upstroke shading.
const UPSTROKE_SHADE: RGBColor = RGBColor(225, 225, 225);
/// Dash patterns (dash, gap) px, by case.
const DASHES: [Option<(f64, f64)>; 4] = [
    None,
    Some((22.0, 10.0)),
    Some((6.0, 8.0)),
    Some((34.0, 8.0)),
];

/// The line of case `k`.
fn line_style(k: usize) -> Stroke {
    Stroke {
        color: PALETTE[k % PALETTE.len()],
        width: 3.0,
        dash: DASHES[k % DASHES.len()],
    }
}

/// Pixel size of a kinematics figure.
pub const SIZE: (u32, u32) = (
    WIDTH as u32,
    (TITLE_H + LEGEND_H + PANELS as f64 * (PANEL_LABEL_H + PLOT_H + TICKS_H) + XLABEL_H) as u32,
);

/// Title of a kinematics figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KinematicsStyle {
    pub title: String,
}

/// The four quantities, their panel titles and axis labels.
const QUANTITIES: [(&str, &str); PANELS] = [
    ("Stroke angle", "φ (deg)"),
    ("Rotation angle", "ψ (deg)"),
    ("Deviation angle", "θ (deg)"),
    ("Aerodynamic force coefficient", "C_F (–)"),
];

fn value(row: &SeriesRow, q: usize) -> f64 {
    let a = &row.outputs.angles;
    match q {
        0 => a.phi.to_degrees(),
        1 => a.psi.to_degrees(),
        2 => a.theta.to_degrees(),
        _ => row.outputs.force_coefficient,
    }
}

/// A case's points (τ, value) per quantity, sorted by τ.
struct Series<'a> {
    label: &'a str,
    points: [Vec<(f64, f64)>; PANELS],
}

fn series<'a>(case: &TrajectoryCase<'a>) -> Series<'a> {
    let mut rows: Vec<&SeriesRow> = case
        .rows
        .iter()
        .filter(|r| r.stroke_cycle.is_finite())
        .collect();
    rows.sort_by(|a, b| a.stroke_cycle.total_cmp(&b.stroke_cycle));
    let points = std::array::from_fn(|q| {
        rows.iter()
            .map(|r| (r.stroke_cycle.rem_euclid(1.0), value(r, q)))
            .filter(|(_, v)| v.is_finite())
            .collect()
    });
    Series {
        label: case.label,
        points,
    }
}

struct KinematicsFigure<'a> {
    cases: Vec<Series<'a>>,
    style: &'a KinematicsStyle,
    /// y range per panel.
    ranges: [(f64, f64); PANELS],
}

impl KinematicsFigure<'_> {
    fn frame(&self, q: usize) -> Frame {
        let top =
            TITLE_H + LEGEND_H + q as f64 * (PANEL_LABEL_H + PLOT_H + TICKS_H) + PANEL_LABEL_H;
        Frame {
            left: LEFT,
            top,
            right: WIDTH - RIGHT,
            bottom: top + PLOT_H,
            x: (0.0, 1.0),
            y: self.ranges[q],
        }
    }

    fn draw_panel<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, q: usize) -> Drawn {
        let f = self.frame(q);
        let (_, t, r, b) = f.pixels();
        let mid = f.px(0.5).round() as i32;
        area.draw(&Rectangle::new([(mid, t), (r, b)], UPSTROKE_SHADE.filled()))?;
        for (k, case) in self.cases.iter().enumerate() {
            let pts: Vec<(f64, f64)> = case.points[q]
                .iter()
                .map(|&(a, v)| (f.px(a), f.py(v)))
                .collect();
            stroke::polyline(area, fmt, &pts, &line_style(k))?;
        }
        let (title, label) = QUANTITIES[q];
        let last = q + 1 == PANELS;
        let mut x = Axis::new("Stroke cycle τ (–)", f.x, 10);
        if !last {
            x = x.unlabelled();
        }
        let y = Axis::new(label, f.y, 5);
        frame::draw_axes(area, fmt, &f, Some(&x), &y, Side::Left)?;
        let letter = (b'a' + q as u8) as char;
        let st = Style::new(LABEL_FONT).align(HAlign::Left, VAlign::Bottom);
        text::draw(
            area,
            fmt,
            &format!("({letter}) {title}"),
            (f.left, f.top - 12.0),
            st,
        )
    }
}

impl Figure for KinematicsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>, fmt: Format) -> Drawn {
        for q in 0..PANELS {
            self.draw_panel(root, fmt, q)?;
        }
        let f = self.frame(0);
        let cx = 0.5 * (f.left + f.right);
        frame::draw_title(root, fmt, &self.style.title, cx, 36.0)?;
        let mut entries: Vec<Entry> = self
            .cases
            .iter()
            .enumerate()
            .map(|(k, c)| Entry {
                symbol: Symbol::Line(line_style(k)),
                label: c.label.to_string(),
            })
            .collect();
        entries.push(Entry {
            symbol: Symbol::Patch(UPSTROKE_SHADE),
            label: "upstroke".into(),
        });
        legend::draw_row(root, fmt, &entries, (cx, TITLE_H + 0.5 * LEGEND_H - 10.0))
    }
}

/// Draws φ, ψ, θ and C_F against the stroke cycle for each case to `<stem>.png` and
/// `<stem>.svg` ([`SIZE`] px) and returns the two paths.
pub fn kinematics(
    cases: &[TrajectoryCase],
    style: &KinematicsStyle,
    stem: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, PlotError> {
    if cases.is_empty() {
        return Err(PlotError::Empty("cases"));
    }
    let mut all = Vec::with_capacity(cases.len());
    for case in cases {
        if case.rows.is_empty() {
            return Err(PlotError::Empty("rows of a kinematics case"));
        }
        all.push(series(case));
    }
    let mut ranges = [(0.0, 1.0); PANELS];
    for (q, range) in ranges.iter_mut().enumerate() {
        let (lo, hi) = all
            .iter()
            .flat_map(|s| &s.points[q])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, v)| {
                (a.min(v), b.max(v))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(PlotError::Invalid(format!(
                "no finite value of {}",
                QUANTITIES[q].0.to_lowercase()
            )));
        }
        *range = frame::nice_bounds(lo, hi, 5);
    }
    write_figure(
        &KinematicsFigure {
            cases: all,
            style,
            ranges,
        },
        stem.as_ref(),
    )
}
