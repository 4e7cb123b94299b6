//! A scalar field drawn into a frame: the filled bands (interpolated onto the pixel raster, or
//! one rectangle per node when the grid has a single row or column), hatching where there is no
//! value, the iso-lines, and the colour bar.

use super::colormap::Bands;
use super::frame::{self, Axis, Frame, Side};
use super::interp::{Grid, Locus, locate};
use super::isoline::Lattice;
use super::stroke::{self, Stroke};
use super::text::{self, HAlign, Style, VAlign};
use super::{Area, Drawn, Format};
use plotters::prelude::*;

/// Background and line colour of the "no value" hatching.
const HATCH_BACK: RGBColor = RGBColor(255, 255, 255);
const HATCH_LINE: RGBColor = RGBColor(150, 150, 150);
/// Hatch spacing along x, px.
const HATCH_STEP: i32 = 14;
/// Lattice spacing for the iso-lines, px.
const ISO_STEP: f64 = 3.0;

/// A grid ready to shade.
#[derive(Debug, Clone)]
pub(crate) struct Field {
    pub grid: Grid,
    pub bands: Bands,
    /// Data extent of the shading: the outer nodes, or the outer cell edges (in cell mode, or
    /// when padded).
    pub extent_x: (f64, f64),
    pub extent_y: (f64, f64),
    /// Shade the outer half cells too, continuing the edge values outwards.
    padded: bool,
}

/// Cell edges around nodes: midpoints, and half a spacing beyond the ends (a single node gets a
/// width of 10 % of its magnitude, at least 1).
pub(crate) fn cell_edges(v: &[f64]) -> Vec<f64> {
    match v {
        [] => Vec::new(),
        [a] => {
            let h = (0.05 * a.abs()).max(0.5);
            vec![a - h, a + h]
        }
        _ => {
            let n = v.len();
            let mut e = Vec::with_capacity(n + 1);
            e.push(v[0] - 0.5 * (v[1] - v[0]));
            e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
            e
        }
    }
}

impl Field {
    /// A field over a validated grid; None if it holds no value at all. `padded`: extend the
    /// shading by half a cell beyond the outer nodes (so that markers on them lie inside).
    pub fn new(grid: Grid, levels: usize, padded: bool) -> Option<Self> {
        let (lo, hi) = grid.value_range()?;
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            let h = (0.05 * lo.abs()).max(0.5);
            (lo - h, hi + h)
        };
        let span = |v: &[f64]| {
            if grid.nx() >= 2 && grid.ny() >= 2 && !padded {
                (v[0], v[v.len() - 1])
            } else {
                let e = cell_edges(v);
                (e[0], e[e.len() - 1])
            }
        };
        let (extent_x, extent_y) = (span(&grid.x), span(&grid.y));
        Some(Self {
            bands: Bands::new(lo, hi, levels),
            grid,
            extent_x,
            extent_y,
            padded,
        })
    }

    /// Locates `v` on an axis; in a padded field, points up to half a cell beyond the outer
    /// nodes get a fraction outside [0, 1] of the outer interval (the interpolant is continued).
    fn locus(&self, axis: &[f64], v: f64) -> Option<Locus> {
        let n = axis.len();
        if !self.padded || n < 2 {
            return locate(axis, v);
        }
        let (a, b) = (axis[0], axis[n - 1]);
        let (ha, hb) = (axis[1] - a, b - axis[n - 2]);
        if v < a && v >= a - 0.5 * ha {
            Some(Locus {
                i: 0,
                t: (v - a) / ha,
            })
        } else if v > b && v <= b + 0.5 * hb {
            Some(Locus {
                i: n - 2,
                t: 1.0 + (v - b) / hb,
            })
        } else {
            locate(axis, v)
        }
    }

    /// True when drawn as one rectangle per node (a single row or column).
    pub fn cell_mode(&self) -> bool {
        self.grid.nx() < 2 || self.grid.ny() < 2
    }

    /// Whether some node has no value.
    pub fn has_missing(&self) -> bool {
        self.grid.z.iter().any(Option::is_none)
    }

    /// Draws bands, hatching and iso-lines into `f` (whose ranges are the extent).
    pub fn draw<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        if self.cell_mode() {
            self.draw_cells(area, fmt, f)
        } else {
            self.draw_raster(area, fmt, f)?;
            self.draw_missing_cells(area, fmt, f)?;
            self.draw_isolines(area, fmt, f)
        }
    }

    fn draw_cells<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        let (ex, ey) = (cell_edges(&self.grid.x), cell_edges(&self.grid.y));
        for iy in 0..self.grid.ny() {
            for ix in 0..self.grid.nx() {
                let (x0, x1) = (f.px(ex[ix]).round() as i32, f.px(ex[ix + 1]).round() as i32);
                let (y1, y0) = (f.py(ey[iy]).round() as i32, f.py(ey[iy + 1]).round() as i32);
                match self.grid.at(ix, iy) {
                    Some(v) => {
                        let c = self.bands.color(self.bands.band(v));
                        area.draw(&Rectangle::new([(x0, y0), (x1, y1)], c.filled()))?;
                    }
                    None => hatch(area, fmt, (x0, y0, x1, y1))?,
                }
            }
        }
        Ok(())
    }

    /// The bands, one run of equal band per pixel row (every second row in SVG, to keep the
    /// file small); missing values are left for [`Self::draw_missing_cells`].
    fn draw_raster<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        let (l, t, r, b) = f.pixels();
        let step = if fmt == Format::Svg { 2 } else { 1 };
        let cols: Vec<Option<Locus>> = (l..r)
            .map(|px| self.locus(&self.grid.x, f.data_x(f64::from(px) + 0.5)))
            .collect();
        let mut py = t;
        while py < b {
            let y1 = (py + step).min(b);
            let ly = self.locus(&self.grid.y, f.data_y(0.5 * f64::from(py + y1)));
            let mut run: Option<(i32, usize)> = None;
            for (k, lx) in cols.iter().enumerate() {
                let px = l + k as i32;
                let band = match (lx, ly) {
                    (Some(lx), Some(ly)) => self.grid.sample(*lx, ly).map(|v| self.bands.band(v)),
                    _ => None,
                };
                if run.map(|(_, bd)| Some(bd)) != Some(band) {
                    if let Some((x0, bd)) = run {
                        self.fill_run(area, fmt, (x0, py, px, y1), bd)?;
                    }
                    run = band.map(|bd| (px, bd));
                }
            }
            if let Some((x0, bd)) = run {
                self.fill_run(area, fmt, (x0, py, r, y1), bd)?;
            }
            py = y1;
        }
        Ok(())
    }

    fn fill_run<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        fmt: Format,
        (x0, y0, x1, y1): (i32, i32, i32, i32),
        band: usize,
    ) -> Drawn {
        // In SVG, overlap the next run and row by a pixel so anti-aliasing leaves no seams.
        let o = i32::from(fmt == Format::Svg);
        let c = self.bands.color(band);
        area.draw(&Rectangle::new([(x0, y0), (x1 + o, y1 + o)], c.filled()))?;
        Ok(())
    }

    /// Hatches the cell (midpoint to midpoint, clipped to the extent) of every missing node,
    /// merging runs along x.
    fn draw_missing_cells<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        fmt: Format,
        f: &Frame,
    ) -> Drawn {
        let g = &self.grid;
        let clip = |v: &[f64], (lo, hi): (f64, f64)| -> Vec<f64> {
            cell_edges(v).into_iter().map(|e| e.clamp(lo, hi)).collect()
        };
        let (ex, ey) = (clip(&g.x, self.extent_x), clip(&g.y, self.extent_y));
        for iy in 0..g.ny() {
            let mut ix = 0;
            while ix < g.nx() {
                if g.at(ix, iy).is_some() {
                    ix += 1;
                    continue;
                }
                let start = ix;
                while ix < g.nx() && g.at(ix, iy).is_none() {
                    ix += 1;
                }
                let rect = (
                    f.px(ex[start]).round() as i32,
                    f.py(ey[iy + 1]).round() as i32,
                    f.px(ex[ix]).round() as i32,
                    f.py(ey[iy]).round() as i32,
                );
                hatch(area, fmt, rect)?;
            }
        }
        Ok(())
    }

    fn draw_isolines<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, f: &Frame) -> Drawn {
        if self.bands.levels.is_empty() {
            return Ok(());
        }
        let nx = (f.width() / ISO_STEP).ceil() as usize + 1;
        let ny = (f.height() / ISO_STEP).ceil() as usize + 1;
        let fx = |k: f64| f.left + k * f.width() / (nx - 1) as f64;
        let fy = |l: f64| f.bottom - l * f.height() / (ny - 1) as f64;
        let cols: Vec<Option<Locus>> = (0..nx)
            .map(|k| self.locus(&self.grid.x, f.data_x(fx(k as f64))))
            .collect();
        let mut v = Vec::with_capacity(nx * ny);
        for l in 0..ny {
            let ly = self.locus(&self.grid.y, f.data_y(fy(l as f64)));
            for lx in &cols {
                v.push(match (lx, ly) {
                    (Some(lx), Some(ly)) => self.grid.sample(*lx, ly),
                    _ => None,
                });
            }
        }
        let lattice = Lattice { nx, ny, v: &v };
        let clip = f.pixels();
        for (k, level) in self.bands.levels.iter().enumerate() {
            let style = Stroke::solid(self.bands.line_color(k), 2.0);
            for line in lattice.isolines(*level) {
                let pts: Vec<(f64, f64)> = line.iter().map(|(a, b)| (fx(*a), fy(*b))).collect();
                if pts.len() >= 2 {
                    stroke::polyline_clipped(area, fmt, &pts, &style, Some(clip))?;
                }
            }
        }
        Ok(())
    }
}

/// White rectangle with grey diagonal hatching (lines x + y = const, aligned across cells).
pub(crate) fn hatch<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
) -> Drawn {
    let (x0, x1) = (x0.min(x1), x0.max(x1));
    let (y0, y1) = (y0.min(y1), y0.max(y1));
    area.draw(&Rectangle::new([(x0, y0), (x1, y1)], HATCH_BACK.filled()))?;
    let style = Stroke::solid(HATCH_LINE, 2.0);
    let first = (x0 + y0).div_euclid(HATCH_STEP) + 1;
    let last = (x1 + y1).div_euclid(HATCH_STEP);
    for k in first..=last {
        let c = k * HATCH_STEP;
        // Points (x, c − x) with x0 ≤ x ≤ x1 and y0 ≤ c − x ≤ y1.
        let xa = x0.max(c - y1);
        let xb = x1.min(c - y0);
        if xb > xa {
            let (a, b) = (f64::from(xa), f64::from(xb));
            let c = f64::from(c);
            let clip = Some((x0, y0, x1, y1));
            stroke::polyline_clipped(area, fmt, &[(a, c - a), (b, c - b)], &style, clip)?;
        }
    }
    Ok(())
}

/// Colour bar geometry: the bar's frame and whether to add a "no value" swatch below it.
pub(crate) struct ColorBar<'a> {
    pub frame: Frame,
    pub label: &'a str,
    pub missing: bool,
}

impl ColorBar<'_> {
    /// Draws the bands, the iso-levels as ticks across the bar, the value axis on the right and
    /// the swatch.
    pub fn draw<DB: DrawingBackend>(&self, area: &Area<DB>, fmt: Format, bands: &Bands) -> Drawn {
        let f = &self.frame;
        let (l, _, r, _) = f.pixels();
        for i in 0..bands.count() {
            let (a, b) = bands.range(i);
            let (ya, yb) = (f.py(a).round() as i32, f.py(b).round() as i32);
            area.draw(&Rectangle::new(
                [(l, yb), (r, ya + 1)],
                bands.color(i).filled(),
            ))?;
        }
        for (k, level) in bands.levels.iter().enumerate() {
            let y = f.py(*level).round() as i32;
            area.draw(&PathElement::new(
                vec![(l, y), (r, y)],
                bands.line_color(k).stroke_width(2),
            ))?;
        }
        let y = Axis::new(self.label, f.y, 6);
        frame::draw_axes(area, fmt, f, None, &y, Side::Right)?;
        if self.missing {
            let top = (f.bottom + 40.0).round() as i32;
            let side = (f.right - f.left).round() as i32;
            hatch(area, fmt, (l, top, r, top + side))?;
            area.draw(&Rectangle::new(
                [(l, top), (r, top + side)],
                BLACK.stroke_width(2),
            ))?;
            let st = Style::new(frame::TICK_FONT).align(HAlign::Left, VAlign::Center);
            text::draw(
                area,
                fmt,
                "no value",
                (f.right + 14.0, f64::from(top) + 0.5 * f64::from(side)),
                st,
            )?;
        }
        Ok(())
    }
}
