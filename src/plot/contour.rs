//! Filled contour maps over a rectilinear grid (thesis Fig. 3.2, 3.7, B.1-B.3): the grid is
//! interpolated by cubic convolution onto the pixel raster, shaded in `levels + 1` grey bands
//! (light = small, dark = large, linear in CIE lightness), with iso-lines at the `levels`
//! equally spaced values between the smallest and largest value and a colour bar. Nodes without
//! a value are hatched. A grid with a single row or column is drawn as one rectangle per node.

use super::frame::{self, Axis, Frame, Side};
use super::interp::Grid;
use super::shading::{ColorBar, Field};
use super::{Area, Drawn, Figure, Format, PlotError, check_axis, write_figure};
use plotters::prelude::DrawingBackend;
use std::path::{Path, PathBuf};

/// Pixel size of a contour map (PNG; the SVG has the same user units).
pub const SIZE: (u32, u32) = (2000, 1100);
/// Most iso-levels accepted.
pub const MAX_LEVELS: usize = 200;

/// Values on a rectilinear grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContourGrid {
    /// Node x coordinates, strictly increasing (e.g. k̂θ = 30, 50, ..., 2010).
    pub x: Vec<f64>,
    /// Node y coordinates, strictly increasing (e.g. k̂ψ = 2, 4, ..., 20).
    pub y: Vec<f64>,
    /// Row-major values, `z[iy * x.len() + ix]`; None (or a non-finite value) = no value.
    pub z: Vec<Option<f64>>,
}

/// Titles and labels of a contour map. Labels accept `_x`/`_{..}` subscripts and `^`
/// superscripts; put the unit in the label, e.g. "Power loading (s m^{−1})".
#[derive(Debug, Clone, PartialEq)]
pub struct ContourStyle {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Label of the colour bar.
    pub z_label: String,
    /// Number of iso-lines (0: continuous shading without lines; at most [`MAX_LEVELS`]).
    pub levels: usize,
}

impl Default for ContourStyle {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: "Deviation stiffness coefficient k̂_θ (–)".into(),
            y_label: "Rotation stiffness coefficient k̂_ψ (–)".into(),
            z_label: "Lift-to-weight ratio L (–)".into(),
            levels: 10,
        }
    }
}

impl ContourGrid {
    /// Checks the grid and turns non-finite values into "no value".
    pub(crate) fn validated(&self) -> Result<Grid, PlotError> {
        check_axis("grid x", &self.x)?;
        check_axis("grid y", &self.y)?;
        let expected = self.x.len() * self.y.len();
        if self.z.len() != expected {
            return Err(PlotError::LengthMismatch {
                what: "grid z",
                expected,
                actual: self.z.len(),
            });
        }
        Ok(Grid::new(
            self.x.clone(),
            self.y.clone(),
            self.z.iter().map(|v| v.filter(|v| v.is_finite())).collect(),
        ))
    }
}

/// Pixel layout of a map with colour bar; `extra` px are added at the bottom (for a legend).
pub(crate) struct MapLayout {
    pub size: (u32, u32),
    pub main: Frame,
    pub bar: Frame,
    /// Top of the free strip at the bottom, px.
    pub strip_top: f64,
}

impl MapLayout {
    pub fn new(field: &Field, extra: u32, missing_swatch: bool) -> Self {
        let (w, h) = (SIZE.0, SIZE.1 + extra);
        let (top, bottom) = (120.0, f64::from(SIZE.1) - 170.0);
        let main = Frame {
            left: 210.0,
            top,
            right: 1640.0,
            bottom,
            x: field.extent_x,
            y: field.extent_y,
        };
        let bar = Frame {
            left: 1700.0,
            top,
            right: 1750.0,
            bottom: if missing_swatch {
                bottom - 110.0
            } else {
                bottom
            },
            x: (0.0, 1.0),
            y: (field.bands.lo, field.bands.hi),
        };
        Self {
            size: (w, h),
            main,
            bar,
            strip_top: f64::from(SIZE.1) - 20.0,
        }
    }
}

/// The shaded map with axes, colour bar and title; overlays are drawn by the caller.
pub(crate) fn draw_map<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    field: &Field,
    layout: &MapLayout,
    style: &ContourStyle,
) -> Drawn {
    let f = &layout.main;
    field.draw(area, fmt, f)?;
    let x = Axis::new(&style.x_label, f.x, 8);
    let y = Axis::new(&style.y_label, f.y, 6);
    frame::draw_axes(area, fmt, f, Some(&x), &y, Side::Left)?;
    let bar = ColorBar {
        frame: layout.bar,
        label: &style.z_label,
        missing: field.has_missing(),
    };
    bar.draw(area, fmt, &field.bands)?;
    frame::draw_title(area, fmt, &style.title, 0.5 * (f.left + f.right), 36.0)
}

/// Validates the inputs of a map (`padded`: see [`Field::new`]).
pub(crate) fn field_of(
    grid: &ContourGrid,
    style: &ContourStyle,
    padded: bool,
) -> Result<Field, PlotError> {
    if style.levels > MAX_LEVELS {
        return Err(PlotError::Invalid(format!(
            "{} iso-levels requested, at most {MAX_LEVELS} are drawn",
            style.levels
        )));
    }
    Field::new(grid.validated()?, style.levels, padded)
        .ok_or_else(|| PlotError::Invalid("the grid holds no finite value".into()))
}

struct ContourFigure<'a> {
    field: Field,
    layout: MapLayout,
    style: &'a ContourStyle,
}

impl Figure for ContourFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.layout.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>, fmt: Format) -> Drawn {
        draw_map(root, fmt, &self.field, &self.layout, self.style)
    }
}

/// Draws a filled contour map of `grid` to `<stem>.png` and `<stem>.svg` ([`SIZE`] px) and
/// returns the two paths.
pub fn contour_map(
    grid: &ContourGrid,
    style: &ContourStyle,
    stem: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, PlotError> {
    let field = field_of(grid, style, false)?;
    let layout = MapLayout::new(&field, 0, field.has_missing());
    write_figure(
        &ContourFigure {
            field,
            layout,
            style,
        },
        stem.as_ref(),
    )
}
