//! Publication figures of the thesis, written as PNG and SVG side by side.
//!
//! Four figure types, each one call:
//! - [`contour::contour_map`]: a filled contour map over (k̂θ, k̂ψ) (thesis Fig. 3.2, 3.7, B.1-B.3);
//! - [`regions::region_map`]: the lift-to-weight map with the four regions and the trajectory
//!   pattern of every case (Fig. 3.3);
//! - [`trajectory::wing_trajectory`]: wing cross-section snapshots over one stroke cycle
//!   (Fig. 3.4, 4.4);
//! - [`kinematics::kinematics`]: φ, ψ, θ and C_F against the stroke cycle (Fig. 3.5, 4.5).
//!
//! Every function takes an output *stem* (`out/fig3_2_lift`), creates its parent directories,
//! writes `<stem>.png` and `<stem>.svg` and returns both paths. Input is validated before anything
//! is written; bad input is a [`PlotError`], never a panic. Text is set in DejaVu Sans, embedded
//! in the library (`assets/fonts`), so no system font is needed.
//!
//! Internals: `text` (labels with sub/superscripts and accents), `frame` (axes and ticks),
//! `colormap`, `interp` (grid interpolation), `isoline` (marching squares), `shading`
//! (filled fields and colour bars), `legend`, `stroke` (anti-aliased lines), `glyphs`
//! (font bearings).

pub mod contour;
pub mod kinematics;
pub mod regions;
pub mod trajectory;

mod colormap;
mod frame;
mod glyphs;
mod interp;
mod isoline;
mod legend;
mod shading;
mod stroke;
mod text;

pub use contour::{ContourGrid, ContourStyle, contour_map};
pub use kinematics::{KinematicsStyle, kinematics};
pub use regions::{RegionCell, region_map};
pub use trajectory::{TrajectoryCase, TrajectoryStyle, wing_trajectory};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::ffi::OsString;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use thiserror::Error;

/// Why a figure could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// A required input has no elements.
    #[error("{0} is empty")]
    Empty(&'static str),
    /// Two inputs that must agree in length do not.
    #[error("{what} has {actual} values, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        actual: usize,
    },
    /// Input that cannot be drawn (non-finite or unordered coordinates, bad style values...).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// The output stem has no file name.
    #[error("output stem {} has no file name", .0.display())]
    BadStem(PathBuf),
    /// The output directory could not be created.
    #[error("cannot create directory {}: {source}", path.display())]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Drawing or writing one of the files failed.
    #[error("cannot write {}: {message}", path.display())]
    Render { path: PathBuf, message: String },
    /// The embedded font could not be registered with plotters.
    #[error("the embedded DejaVu Sans font could not be loaded")]
    Font,
}

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters, once per process: under the family the figures
/// use and as "sans-serif" (plotters' default).
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        [text::FAMILY, "sans-serif"].into_iter().all(|name| {
            plotters::style::register_font(name, FontStyle::Normal, DEJAVU_SANS).is_ok()
        })
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// The file format being drawn: text placement differs slightly between the two backends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Svg,
}

/// A drawing area in pixel coordinates.
pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// A drawing failure inside a figure (the path is added by [`write_figure`]).
#[derive(Debug)]
pub(crate) struct RenderError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for RenderError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Self(e.to_string())
    }
}

/// Result of drawing.
pub(crate) type Drawn = Result<(), RenderError>;

/// A validated, ready-to-draw figure of fixed pixel size.
pub(crate) trait Figure {
    /// Width and height, px (the SVG uses the same numbers as user units).
    fn size(&self) -> (u32, u32);
    /// Draws everything onto `root`, which is already cleared to white.
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>, fmt: Format) -> Drawn;
}

/// `<stem>.png` and `<stem>.svg` (the extension is appended, so dots in the stem are kept).
fn output_paths(stem: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
    if stem.file_name().is_none() {
        return Err(PlotError::BadStem(stem.to_path_buf()));
    }
    let with = |ext: &str| {
        let mut s = OsString::from(stem.as_os_str());
        s.push(ext);
        PathBuf::from(s)
    };
    Ok((with(".png"), with(".svg")))
}

/// Draws `fig` into `path`, turning drawing errors and panics inside plotters into errors.
fn render<DB: DrawingBackend, F: Figure>(
    fig: &F,
    path: &Path,
    fmt: Format,
    backend: DB,
) -> Result<(), PlotError> {
    let err = |message: String| PlotError::Render {
        path: path.to_path_buf(),
        message,
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| -> Drawn {
        let root = backend.into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root, fmt)?;
        root.present()?;
        Ok(())
    }));
    match outcome {
        Ok(Ok(())) => Ok(()),
        Ok(Err(RenderError(m))) => Err(err(m)),
        Err(_) => Err(err("the renderer panicked".into())),
    }
}

/// Writes `fig` as `<stem>.png` and `<stem>.svg`, creating the parent directories.
pub(crate) fn write_figure<F: Figure>(fig: &F, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let (png, svg) = output_paths(stem)?;
    if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::CreateDir {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let size = fig.size();
    render(fig, &png, Format::Png, BitMapBackend::new(&png, size))?;
    render(fig, &svg, Format::Svg, SVGBackend::new(&svg, size))?;
    Ok(vec![png, svg])
}

/// Checks that every value is finite and the sequence strictly increases.
pub(crate) fn check_axis(name: &'static str, v: &[f64]) -> Result<(), PlotError> {
    if v.is_empty() {
        return Err(PlotError::Empty(name));
    }
    if let Some(bad) = v.iter().find(|a| !a.is_finite()) {
        return Err(PlotError::Invalid(format!("{name} contains {bad}")));
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(PlotError::Invalid(format!(
            "{name} must be strictly increasing"
        )));
    }
    Ok(())
}
