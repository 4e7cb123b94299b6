//! A plot frame: a pixel rectangle with data ranges, the mapping between them, nice ticks and
//! the axes (box, outward ticks, tick labels, axis labels) drawn in one consistent style.

use super::text::{self, HAlign, Style, VAlign};
use super::{Area, Drawn, Format};
use plotters::prelude::*;

/// Tick label size, px.
pub(crate) const TICK_FONT: f64 = 34.0;
/// Axis label size, px.
pub(crate) const LABEL_FONT: f64 = 40.0;
/// Figure title size, px.
pub(crate) const TITLE_FONT: f64 = 46.0;
/// Length of a tick mark, px.
const TICK_LEN: f64 = 12.0;
/// Gap between tick mark and tick label, px.
const TICK_GAP: f64 = 8.0;
/// Gap between tick labels and the axis label, px.
const LABEL_GAP: f64 = 16.0;

/// A rectangle in pixels with the data ranges it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Frame {
    /// Pixel x of data x.
    pub fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left)
    }
    /// Pixel y of data y (up is up).
    pub fn py(&self, y: f64) -> f64 {
        self.bottom - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top)
    }
    /// Data x at pixel x.
    pub fn data_x(&self, px: f64) -> f64 {
        self.x.0 + (px - self.left) / (self.right - self.left) * (self.x.1 - self.x.0)
    }
    /// Data y at pixel y.
    pub fn data_y(&self, py: f64) -> f64 {
        self.y.0 + (self.bottom - py) / (self.bottom - self.top) * (self.y.1 - self.y.0)
    }
    /// Rounded pixel position of a data point.
    pub fn pt(&self, x: f64, y: f64) -> (i32, i32) {
        (self.px(x).round() as i32, self.py(y).round() as i32)
    }
    /// Pixel corners (left, top, right, bottom), rounded.
    pub fn pixels(&self) -> (i32, i32, i32, i32) {
        (
            self.left.round() as i32,
            self.top.round() as i32,
            self.right.round() as i32,
            self.bottom.round() as i32,
        )
    }
    pub fn width(&self) -> f64 {
        self.right - self.left
    }
    pub fn height(&self) -> f64 {
        self.bottom - self.top
    }
}

/// Nice tick step (1, 2, 2.5 or 5 times a power of ten) for about `target` intervals.
pub(crate) fn nice_step(lo: f64, hi: f64, target: usize) -> f64 {
    let raw = (hi - lo).abs() / target.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .find(|&m| m >= r - 1e-9)
        .unwrap_or(10.0);
    m * mag
}

/// Multiples of the nice step inside [lo, hi].
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let step = nice_step(lo, hi, target);
    let eps = 1e-9 * (hi - lo);
    let first = ((lo - eps) / step).ceil();
    let last = ((hi + eps) / step).floor();
    // Guards against ranges too wide for a step (e.g. spanning most of f64).
    if (last - first).is_nan() || last - first > 1000.0 {
        return Vec::new();
    }
    (first as i64..=last as i64)
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < eps { 0.0 } else { v }
        })
        .collect()
}

/// [lo, hi] widened to multiples of the nice step (for axes that end on a tick).
pub(crate) fn nice_bounds(lo: f64, hi: f64, target: usize) -> (f64, f64) {
    let step = nice_step(lo, hi, target);
    let a = (lo / step).floor() * step;
    let b = (hi / step).ceil() * step;
    if b > a { (a, b) } else { (a - step, a + step) }
}

/// Formats tick values with the fewest decimals that show every one exactly, with a true
/// minus sign.
pub(crate) fn tick_labels(ticks: &[f64]) -> Vec<String> {
    let decimals = (0..=6)
        .find(|&d| {
            let f = 10f64.powi(d);
            ticks
                .iter()
                .all(|v| ((v * f).round() - v * f).abs() < 1e-6 * f.max(1.0))
        })
        .unwrap_or(6) as usize;
    ticks
        .iter()
        .map(|v| {
            let s = format!("{v:.decimals$}");
            let neg_zero = s
                .trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.');
            if neg_zero {
                s.trim_start_matches('-').to_string()
            } else {
                s.replace('-', "\u{2212}")
            }
        })
        .collect()
}

/// One axis of a frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Axis {
    /// Marked-up label (None: no label).
    pub label: Option<String>,
    pub ticks: Vec<f64>,
    /// Draw the tick labels.
    pub tick_labels: bool,
}

impl Axis {
    /// Labelled axis with about `target` nice ticks over `range`.
    pub fn new(label: &str, range: (f64, f64), target: usize) -> Self {
        Self {
            label: (!label.is_empty()).then(|| label.to_string()),
            ticks: nice_ticks(range.0, range.1, target),
            tick_labels: true,
        }
    }
    /// Without the axis label (ticks and tick labels kept).
    pub fn unlabelled(mut self) -> Self {
        self.label = None;
        self
    }
}

/// Which side the y axis is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Left,
    Right,
}

/// Draws the frame box, ticks, tick labels and labels. `x`: the bottom axis (None: no ticks).
pub(crate) fn draw_axes<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    f: &Frame,
    x: Option<&Axis>,
    y: &Axis,
    side: Side,
) -> Drawn {
    let line = BLACK.stroke_width(2);
    let (l, t, r, b) = f.pixels();
    area.draw(&PathElement::new(
        vec![(l, t), (r, t), (r, b), (l, b), (l, t)],
        line,
    ))?;
    if let Some(ax) = x {
        let labels = tick_labels(&ax.ticks);
        for (v, s) in ax.ticks.iter().zip(&labels) {
            let px = f.px(*v).round() as i32;
            area.draw(&PathElement::new(
                vec![(px, b), (px, b + TICK_LEN as i32)],
                line,
            ))?;
            if ax.tick_labels {
                let st = Style::new(TICK_FONT).align(HAlign::Center, VAlign::Top);
                text::draw(
                    area,
                    fmt,
                    s,
                    (f64::from(px), f.bottom + TICK_LEN + TICK_GAP),
                    st,
                )?;
            }
        }
        if let Some(label) = &ax.label {
            let y0 = f.bottom + TICK_LEN + TICK_GAP + 0.85 * TICK_FONT + LABEL_GAP;
            let st = Style::new(LABEL_FONT).align(HAlign::Center, VAlign::Top);
            text::draw(area, fmt, label, (0.5 * (f.left + f.right), y0), st)?;
        }
    }
    let labels = tick_labels(&y.ticks);
    let (edge, dir) = match side {
        Side::Left => (f.left, -1.0),
        Side::Right => (f.right, 1.0),
    };
    let mut widest: f64 = 0.0;
    for (v, s) in y.ticks.iter().zip(&labels) {
        let py = f.py(*v).round() as i32;
        let e = edge.round() as i32;
        area.draw(&PathElement::new(
            vec![(e, py), (e + (dir * TICK_LEN) as i32, py)],
            line,
        ))?;
        if y.tick_labels {
            let h = if side == Side::Left {
                HAlign::Right
            } else {
                HAlign::Left
            };
            let st = Style::new(TICK_FONT).align(h, VAlign::Center);
            let ax = edge + dir * (TICK_LEN + TICK_GAP);
            text::draw(area, fmt, s, (ax, f64::from(py)), st)?;
            widest = widest.max(text::width(s, TICK_FONT));
        }
    }
    if let Some(label) = &y.label {
        let off = TICK_LEN + TICK_GAP + widest + LABEL_GAP;
        // Rotated text: "Bottom" puts the descenders towards +x, "Top" the capitals.
        let v = if side == Side::Left {
            VAlign::Bottom
        } else {
            VAlign::Top
        };
        let st = Style::new(LABEL_FONT).align(HAlign::Center, v).rotated();
        text::draw(
            area,
            fmt,
            label,
            (edge + dir * off, 0.5 * (f.top + f.bottom)),
            st,
        )?;
    }
    Ok(())
}

/// Draws a figure title centred at `cx`, capitals' top at `top`.
pub(crate) fn draw_title<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    title: &str,
    cx: f64,
    top: f64,
) -> Drawn {
    if title.is_empty() {
        return Ok(());
    }
    let st = Style::new(TITLE_FONT).align(HAlign::Center, VAlign::Top);
    text::draw(area, fmt, title, (cx, top), st)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_and_labels() {
        assert_eq!(
            nice_ticks(30.0, 2010.0, 8),
            vec![250.0, 500.0, 750.0, 1000.0, 1250.0, 1500.0, 1750.0, 2000.0]
        );
        assert_eq!(
            tick_labels(&[-0.5, 0.0, 0.25]),
            vec!["−0.50", "0.00", "0.25"]
        );
        assert_eq!(tick_labels(&[0.0, 0.5, 1.0]), vec!["0.0", "0.5", "1.0"]);
        assert_eq!(tick_labels(&[200.0, 400.0]), vec!["200", "400"]);
        assert_eq!(nice_bounds(-61.0, 75.0, 6), (-75.0, 75.0));
        assert!(nice_ticks(-1e308, 1e308, 5).is_empty());
    }
}
