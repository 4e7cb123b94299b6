//! The region map of thesis Fig. 3.3: the lift-to-weight contour map as background, the
//! boundaries of the four regions (cell-wise, each node owning the cell between the midpoints
//! to its neighbours) as white lines with a black casing, a label per region, and one marker per
//! case for its trajectory pattern (open circle: oval, orange triangle: figure-of-eight, red
//! cross: erratic). The map extends half a cell beyond the outer nodes (the interpolant
//! continued outwards), so that every case's cell and marker lies inside the frame.

use super::contour::{self, ContourGrid, ContourStyle, MapLayout};
use super::frame::Frame;
use super::isoline::chain;
use super::legend::{self, Entry, Marker, Symbol};
use super::shading::{Field, cell_edges};
use super::stroke;
use super::text::{self, HAlign, Style, VAlign};
use super::{Area, Drawn, Figure, Format, PlotError, write_figure};
use crate::analysis::Pattern;
use plotters::prelude::*;
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// Extra height below the map for the legend, px: the figure is 2000 × 1180 px.
const LEGEND_STRIP: u32 = 80;
/// Pixel size of a region map.
pub const SIZE: (u32, u32) = (contour::SIZE.0, contour::SIZE.1 + LEGEND_STRIP);

/// One case of the parameter grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionCell {
    /// Thesis region (1-4), None if the case belongs to none.
    pub region: Option<u8>,
    /// Trajectory pattern of the case.
    pub pattern: Pattern,
    /// Lift-to-weight ratio, None if not available (e.g. diverged).
    pub lift_to_weight: Option<f64>,
}

fn marker_of(p: Pattern) -> Marker {
    match p {
        Pattern::Oval => Marker::Circle,
        Pattern::FigureOfEight => Marker::Triangle,
        Pattern::Erratic => Marker::Cross,
    }
}

struct RegionFigure<'a> {
    field: Field,
    layout: MapLayout,
    style: &'a ContourStyle,
    cells: &'a [RegionCell],
}

impl RegionFigure<'_> {
    fn nx(&self) -> usize {
        self.field.grid.nx()
    }

    fn region(&self, ix: usize, iy: usize) -> Option<u8> {
        self.cells.get(iy * self.nx() + ix).and_then(|c| c.region)
    }

    /// Cell edges clipped to the shaded extent.
    fn edges(&self) -> (Vec<f64>, Vec<f64>) {
        let clip = |v: &[f64], (a, b): (f64, f64)| -> Vec<f64> {
            cell_edges(v).into_iter().map(|e| e.clamp(a, b)).collect()
        };
        (
            clip(&self.field.grid.x, self.field.extent_x),
            clip(&self.field.grid.y, self.field.extent_y),
        )
    }

    /// Boundary segments between cells of different regions, as lattice corners (ix, iy).
    fn boundary(&self) -> Vec<((usize, usize), (usize, usize))> {
        let (nx, ny) = (self.nx(), self.field.grid.ny());
        let mut set = HashSet::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let r = self.region(ix, iy);
                if ix + 1 < nx && self.region(ix + 1, iy) != r {
                    set.insert(((ix + 1, iy), (ix + 1, iy + 1)));
                }
                if iy + 1 < ny && self.region(ix, iy + 1) != r {
                    set.insert(((ix, iy + 1), (ix + 1, iy + 1)));
                }
            }
        }
        let mut v: Vec<_> = set.into_iter().collect();
        v.sort_unstable();
        v
    }

    fn draw_boundaries<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        fmt: Format,
        f: &Frame,
    ) -> Drawn {
        let (ex, ey) = self.edges();
        let lines = chain(&self.boundary());
        let (l, t, r, b) = f.pixels();
        let clip = (l + 1, t + 1, r, b);
        for st in legend::CASING {
            for line in &lines {
                let pts: Vec<(f64, f64)> = line
                    .iter()
                    .map(|&(i, j)| (f.px(ex[i]), f.py(ey[j])))
                    .collect();
                stroke::polyline_clipped(area, fmt, &pts, &st, Some(clip))?;
            }
        }
        Ok(())
    }

    fn marker_radius(&self, f: &Frame) -> f64 {
        let step = |v: &[f64], scale: f64| {
            v.windows(2)
                .map(|w| (w[1] - w[0]) * scale)
                .fold(f64::INFINITY, f64::min)
        };
        let g = &self.field.grid;
        let sx = f.width() / (f.x.1 - f.x.0);
        let sy = f.height() / (f.y.1 - f.y.0);
        (0.42 * step(&g.x, sx).min(step(&g.y, sy))).clamp(3.0, 12.0)
    }

    fn draw_markers<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        let r = self.marker_radius(f);
        let g = &self.field.grid;
        for (k, c) in self.cells.iter().enumerate() {
            let (ix, iy) = (k % self.nx(), k / self.nx());
            legend::draw_marker(area, fmt, marker_of(c.pattern), f.pt(g.x[ix], g.y[iy]), r)?;
        }
        Ok(())
    }

    /// "Region n" in a box at the region's cell nearest its centroid.
    fn draw_labels<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        let g = &self.field.grid;
        let mut members: BTreeMap<u8, Vec<(f64, f64)>> = BTreeMap::new();
        for (k, c) in self.cells.iter().enumerate() {
            if let Some(r) = c.region {
                let (ix, iy) = (k % self.nx(), k / self.nx());
                members
                    .entry(r)
                    .or_default()
                    .push((f.px(g.x[ix]), f.py(g.y[iy])));
            }
        }
        let size = legend::LEGEND_FONT;
        for (r, pts) in members {
            let n = pts.len() as f64;
            let (mx, my) = pts
                .iter()
                .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
            let Some(&(cx, cy)) = pts.iter().min_by(|a, b| {
                let d = |p: &(f64, f64)| (p.0 - mx).powi(2) + (p.1 - my).powi(2);
                d(a).total_cmp(&d(b))
            }) else {
                continue;
            };
            let label = format!("Region {r}");
            let (hw, hh) = (0.5 * text::width(&label, size) + 10.0, 0.5 * size);
            let cx = cx.clamp(
                f.left + hw + 4.0,
                (f.right - hw - 4.0).max(f.left + hw + 4.0),
            );
            let cy = cy.clamp(
                f.top + hh + 4.0,
                (f.bottom - hh - 4.0).max(f.top + hh + 4.0),
            );
            let rect = [
                ((cx - hw).round() as i32, (cy - hh).round() as i32),
                ((cx + hw).round() as i32, (cy + hh).round() as i32),
            ];
            area.draw(&Rectangle::new(rect, WHITE.mix(0.9).filled()))?;
            area.draw(&Rectangle::new(rect, BLACK.stroke_width(2)))?;
            let st = Style::new(size).align(HAlign::Center, VAlign::Center);
            text::draw(area, fmt, &label, (cx, cy), st)?;
        }
        Ok(())
    }
}

impl Figure for RegionFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.layout.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>, fmt: Format) -> Drawn {
        let f = self.layout.main;
        contour::draw_map(root, fmt, &self.field, &self.layout, self.style)?;
        self.draw_boundaries(root, fmt, &f)?;
        self.draw_markers(root, fmt, &f)?;
        self.draw_labels(root, fmt, &f)?;
        let r = self.marker_radius(&f).max(8.0);
        let entries = [
            (Symbol::Marker(Marker::Circle, r), "oval"),
            (Symbol::Marker(Marker::Triangle, r), "figure-of-eight"),
            (Symbol::Marker(Marker::Cross, r), "erratic"),
            (Symbol::Cased, "region boundary"),
        ]
        .map(|(symbol, label)| Entry {
            symbol,
            label: label.into(),
        });
        let cy = self.layout.strip_top + 0.5 * f64::from(LEGEND_STRIP) + 10.0;
        legend::draw_row(root, fmt, &entries, (0.5 * (f.left + f.right), cy))
    }
}

/// Draws the region map of the cases `cells` (row-major over `x` × `y`, like
/// [`ContourGrid::z`]) to `<stem>.png` and `<stem>.svg` ([`SIZE`] px). The background is the
/// contour map of `lift_to_weight` drawn with `style` (its `z_label` labels the colour bar).
pub fn region_map(
    x: &[f64],
    y: &[f64],
    cells: &[RegionCell],
    style: &ContourStyle,
    stem: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, PlotError> {
    let grid = ContourGrid {
        x: x.to_vec(),
        y: y.to_vec(),
        z: cells.iter().map(|c| c.lift_to_weight).collect(),
    };
    if cells.is_empty() {
        return Err(PlotError::Empty("cells"));
    }
    let field = contour::field_of(&grid, style, true)?;
    let layout = MapLayout::new(&field, LEGEND_STRIP, field.has_missing());
    write_figure(
        &RegionFigure {
            field,
            layout,
            style,
            cells,
        },
        stem.as_ref(),
    )
}
