//! Wing cross-section snapshots over one stroke cycle (thesis Fig. 3.4, 4.4).
//!
//! The section is taken at span r = `span_fraction` · R (default 0.7 R). Its leading edge is
//! R_bw·(0, r, 0) and its trailing edge R_bw·(0, r, −c) with R_bw = R_Z(φ) R_X(θ) R_Y(ψ) (2.1)
//! and c = `chord_m`. Points are projected onto the cylinder of radius r about the stroke axis
//! Z, unrolled: horizontal = r · atan2(−X, Y) (arc length along the stroke, = rφ for the leading
//! edge), vertical = Z. Every 0.025 of the stroke cycle the chord is drawn (downstroke τ < 0.5
//! blue, upstroke red) with a dot at the leading edge; a thin grey line is the leading-edge path
//! over the whole cycle. One panel per case, stacked, on a common equal-aspect scale in mm.

use super::colormap::{DOWNSTROKE, UPSTROKE};
use super::frame::{self, Axis, Frame, LABEL_FONT, Side};
use super::legend::{self, Entry, Symbol};
use super::stroke::{self, Stroke};
use super::text::{self, HAlign, Style, VAlign};
use super::{Area, Drawn, Figure, Format, PlotError, write_figure};
use crate::analysis::SeriesRow;
use crate::model::Morphology;
use crate::model::kinematics::body_from_wing;
use nalgebra::Vector3;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Figure width, px.
pub const WIDTH: u32 = 2000;
const TITLE_H: f64 = 100.0;
/// Panel: label strip, plot, tick labels.
const PANEL_LABEL_H: f64 = 60.0;
const PLOT_H: f64 = 460.0;
const TICKS_H: f64 = 70.0;
const XLABEL_H: f64 = 70.0;
const LEGEND_H: f64 = 90.0;
const LEFT: f64 = 200.0;
const RIGHT: f64 = 60.0;
/// The leading-edge path.
const PATH: Stroke = Stroke {
    color: RGBColor(130, 130, 130),
    width: 2.0,
    dash: None,
};
/// Snapshot spacing in stroke cycles.
const SNAPSHOT_STEP: f64 = 0.025;

/// Pixel size of a trajectory figure with `cases` panels.
pub fn size(cases: usize) -> (u32, u32) {
    let h = TITLE_H + cases as f64 * (PANEL_LABEL_H + PLOT_H + TICKS_H) + XLABEL_H + LEGEND_H;
    (WIDTH, h.round() as u32)
}

/// One case: a label for its panel and the rows of one stroke cycle (τ in [0, 1)).
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryCase<'a> {
    pub label: &'a str,
    pub rows: &'a [SeriesRow],
}

/// Geometry and title of a trajectory figure.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryStyle {
    pub title: String,
    /// Wing length R, m.
    pub wing_length_m: f64,
    /// Chord of the drawn section, m (default: the mean chord c̄).
    pub chord_m: f64,
    /// Span station of the section as a fraction of R, in (0, 1].
    pub span_fraction: f64,
}

impl Default for TrajectoryStyle {
    /// Table 2.1's wing (R = 3 mm, c̄ = 0.97 mm), section at 0.7 R.
    fn default() -> Self {
        let m = Morphology::default();
        Self {
            title: String::new(),
            wing_length_m: m.wing_length,
            chord_m: m.mean_chord,
            span_fraction: 0.7,
        }
    }
}

/// A row projected: stroke cycle, leading edge and trailing edge (mm).
#[derive(Debug, Clone, Copy)]
struct Section {
    tau: f64,
    le: (f64, f64),
    te: (f64, f64),
}

struct Panel<'a> {
    label: &'a str,
    /// Sorted by τ.
    sections: Vec<Section>,
}

impl Panel<'_> {
    /// Indices of the sections nearest τ = 0, 0.025, ... (at most half a step away).
    fn snapshots(&self) -> Vec<usize> {
        let n = (1.0 / SNAPSHOT_STEP).round() as usize;
        let mut out: Vec<usize> = Vec::with_capacity(n);
        for k in 0..n {
            let tau = k as f64 * SNAPSHOT_STEP;
            let dist = |s: &Section| {
                let d = (s.tau - tau).rem_euclid(1.0);
                d.min(1.0 - d)
            };
            let best = self
                .sections
                .iter()
                .enumerate()
                .min_by(|a, b| dist(a.1).total_cmp(&dist(b.1)));
            if let Some((i, s)) = best
                && dist(s) <= 0.5 * SNAPSHOT_STEP + 1e-9
                && out.last() != Some(&i)
            {
                out.push(i);
            }
        }
        out
    }
}

fn project(p: &Vector3<f64>, r: f64) -> (f64, f64) {
    (1e3 * r * (-p.x).atan2(p.y), 1e3 * p.z)
}

fn sections(rows: &[SeriesRow], r: f64, c: f64) -> Vec<Section> {
    let mut v: Vec<Section> = rows
        .iter()
        .filter(|row| {
            let a = &row.outputs.angles;
            row.stroke_cycle.is_finite()
                && a.phi.is_finite()
                && a.theta.is_finite()
                && a.psi.is_finite()
        })
        .map(|row| {
            let rot = body_from_wing(&row.outputs.angles);
            Section {
                tau: row.stroke_cycle.rem_euclid(1.0),
                le: project(&(rot * Vector3::new(0.0, r, 0.0)), r),
                te: project(&(rot * Vector3::new(0.0, r, -c)), r),
            }
        })
        .collect();
    v.sort_by(|a, b| a.tau.total_cmp(&b.tau));
    v
}

struct TrajectoryFigure<'a> {
    panels: Vec<Panel<'a>>,
    style: &'a TrajectoryStyle,
    x: (f64, f64),
    y: (f64, f64),
}

impl TrajectoryFigure<'_> {
    fn frame(&self, k: usize) -> Frame {
        let top = TITLE_H + k as f64 * (PANEL_LABEL_H + PLOT_H + TICKS_H) + PANEL_LABEL_H;
        Frame {
            left: LEFT,
            top,
            right: f64::from(WIDTH) - RIGHT,
            bottom: top + PLOT_H,
            x: self.x,
            y: self.y,
        }
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        fmt: Format,
        k: usize,
        last: bool,
    ) -> Drawn {
        let f = self.frame(k);
        let p = &self.panels[k];
        let pt = |(a, b): (f64, f64)| (f.px(a), f.py(b));
        // Leading-edge path, closed over the cycle.
        let mut path: Vec<(f64, f64)> = p.sections.iter().map(|s| pt(s.le)).collect();
        if let Some(&first) = path.first() {
            path.push(first);
        }
        stroke::polyline(area, fmt, &path, &PATH)?;
        for i in p.snapshots() {
            let s = &p.sections[i];
            let color = if s.tau < 0.5 { DOWNSTROKE } else { UPSTROKE };
            stroke::polyline(area, fmt, &[pt(s.le), pt(s.te)], &Stroke::solid(color, 3.0))?;
            area.draw(&Circle::new(f.pt(s.le.0, s.le.1), 6, color.filled()))?;
        }
        let step = frame::nice_step(f.x.0, f.x.1, 10);
        let ticks = |(a, b): (f64, f64)| -> Vec<f64> {
            let (first, last) = ((a / step).ceil(), (b / step).floor());
            if (last - first).is_nan() || last - first > 1000.0 {
                return Vec::new();
            }
            (first as i64..=last as i64)
                .map(|j| j as f64 * step)
                .collect()
        };
        let x = Axis {
            label: last.then(|| "Arc length along the stroke, s = rφ (mm)".to_string()),
            ticks: ticks(f.x),
            tick_labels: true,
        };
        let mut y = Axis::new("Z (mm)", f.y, 4);
        let same = ticks(f.y);
        if same.len() >= 3 {
            y.ticks = same;
        }
        frame::draw_axes(area, fmt, &f, Some(&x), &y, Side::Left)?;
        let letter = (b'a' + (k % 26) as u8) as char;
        let st = Style::new(LABEL_FONT).align(HAlign::Left, VAlign::Bottom);
        text::draw(
            area,
            fmt,
            &format!("({letter}) {}", p.label),
            (f.left, f.top - 12.0),
            st,
        )
    }
}

impl Figure for TrajectoryFigure<'_> {
    fn size(&self) -> (u32, u32) {
        size(self.panels.len())
    }
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>, fmt: Format) -> Drawn {
        let n = self.panels.len();
        for k in 0..n {
            self.draw_panel(root, fmt, k, k + 1 == n)?;
        }
        let f = self.frame(0);
        let cx = 0.5 * (f.left + f.right);
        frame::draw_title(root, fmt, &self.style.title, cx, 36.0)?;
        let entries = vec![
            Entry {
                symbol: Symbol::Chord(DOWNSTROKE),
                label: "downstroke (τ < 0.5)".into(),
            },
            Entry {
                symbol: Symbol::Chord(UPSTROKE),
                label: "upstroke (τ ≥ 0.5)".into(),
            },
            Entry {
                symbol: Symbol::Line(PATH),
                label: "leading-edge path".into(),
            },
        ];
        let (_, h) = self.size();
        let note = format!(
            "Section at r = {:.2} R, chord {:.2} mm, every {} τ; dot: leading edge",
            self.style.span_fraction,
            1e3 * self.style.chord_m,
            SNAPSHOT_STEP
        );
        let cy = f64::from(h) - 0.5 * LEGEND_H - 8.0;
        legend::draw_row(root, fmt, &entries, (cx, cy - 22.0))?;
        let st = Style::new(legend::LEGEND_FONT * 0.85).align(HAlign::Center, VAlign::Center);
        text::draw(root, fmt, &note, (cx, cy + 26.0), st)
    }
}

/// Draws the cross-section snapshots of each case (one panel per case) to `<stem>.png` and
/// `<stem>.svg` ([`size`] px) and returns the two paths.
pub fn wing_trajectory(
    cases: &[TrajectoryCase],
    style: &TrajectoryStyle,
    stem: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, PlotError> {
    if cases.is_empty() {
        return Err(PlotError::Empty("cases"));
    }
    let (big_r, c, frac) = (style.wing_length_m, style.chord_m, style.span_fraction);
    if !(big_r.is_finite() && big_r > 0.0 && c.is_finite() && c > 0.0) {
        return Err(PlotError::Invalid(format!(
            "wing length {big_r} m and chord {c} m must be positive"
        )));
    }
    if !(frac > 0.0 && frac <= 1.0) {
        return Err(PlotError::Invalid(format!(
            "span fraction {frac} must be in (0, 1]"
        )));
    }
    let r = frac * big_r;
    let mut panels = Vec::with_capacity(cases.len());
    for case in cases {
        if case.rows.is_empty() {
            return Err(PlotError::Empty("rows of a trajectory case"));
        }
        let sections = sections(case.rows, r, c);
        if sections.is_empty() {
            return Err(PlotError::Invalid(format!(
                "case \"{}\" has no row with finite angles",
                case.label
            )));
        }
        panels.push(Panel {
            label: case.label,
            sections,
        });
    }
    let (x, y) = equal_aspect_ranges(&panels);
    write_figure(
        &TrajectoryFigure {
            panels,
            style,
            x,
            y,
        },
        stem.as_ref(),
    )
}

/// Common data ranges of all panels, padded and widened so that 1 mm is the same number of
/// pixels along both axes.
fn equal_aspect_ranges(panels: &[Panel]) -> ((f64, f64), (f64, f64)) {
    let mut bx = (f64::INFINITY, f64::NEG_INFINITY);
    let mut by = bx;
    for s in panels.iter().flat_map(|p| &p.sections) {
        for (a, b) in [s.le, s.te] {
            bx = (bx.0.min(a), bx.1.max(a));
            by = (by.0.min(b), by.1.max(b));
        }
    }
    let pad = |(a, b): (f64, f64)| {
        let h = (0.06 * (b - a)).max(0.05);
        (a - h, b + h)
    };
    let (bx, by) = (pad(bx), pad(by));
    let w = f64::from(WIDTH) - LEFT - RIGHT;
    let scale = (w / (bx.1 - bx.0)).min(PLOT_H / (by.1 - by.0));
    let widen = |(a, b): (f64, f64), px: f64| {
        let c = 0.5 * (a + b);
        let h = 0.5 * px / scale;
        (c - h, c + h)
    };
    (widen(bx, w), widen(by, PLOT_H))
}
