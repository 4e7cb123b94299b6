//! A one-row legend: symbol and label per entry, centred in a strip, outside the data.

use super::frame::TICK_FONT;
use super::stroke::{self, Stroke};
use super::text::{self, HAlign, Style, VAlign};
use super::{Area, Drawn, Format};
use plotters::prelude::*;

/// Legend text size, px.
pub(crate) const LEGEND_FONT: f64 = TICK_FONT;
/// Width of a line or patch sample, px.
const SAMPLE: f64 = 64.0;
const GAP: f64 = 14.0;
const SPACING: f64 = 56.0;

/// The cased line of the region boundaries: a dark casing under a white line.
pub(crate) const CASING: [Stroke; 2] = [
    Stroke {
        color: RGBColor(0, 0, 0),
        width: 8.0,
        dash: None,
    },
    Stroke {
        color: RGBColor(255, 255, 255),
        width: 4.0,
        dash: None,
    },
];

/// Marker shapes (the trajectory patterns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    /// Open circle.
    Circle,
    /// Filled triangle.
    Triangle,
    /// Cross.
    Cross,
}

/// What an entry shows.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Symbol {
    /// A line sample.
    Line(Stroke),
    /// A line with a dot at its right end (chord with leading edge).
    Chord(RGBColor),
    /// A filled rectangle with an outline.
    Patch(RGBColor),
    /// A marker of radius `r`.
    Marker(Marker, f64),
    /// A light line with a dark casing (the region boundaries).
    Cased,
}

/// A legend entry.
#[derive(Debug, Clone)]
pub(crate) struct Entry {
    pub symbol: Symbol,
    pub label: String,
}

fn symbol_width(s: &Symbol) -> f64 {
    match s {
        Symbol::Marker(_, r) => 2.0 * r + 8.0,
        Symbol::Patch(_) => 0.6 * SAMPLE,
        _ => SAMPLE,
    }
}

/// Draws a pattern marker centred at `c`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    m: Marker,
    c: (i32, i32),
    r: f64,
) -> Drawn {
    let ri = r.round().max(2.0) as i32;
    match m {
        Marker::Circle => {
            area.draw(&Circle::new(c, ri, WHITE.filled()))?;
            area.draw(&Circle::new(c, ri, BLACK.stroke_width(2)))?;
        }
        Marker::Triangle => {
            let h = r * 1.15;
            let pts = vec![
                (c.0, (f64::from(c.1) - h).round() as i32),
                (
                    (f64::from(c.0) + h).round() as i32,
                    (f64::from(c.1) + 0.8 * h).round() as i32,
                ),
                (
                    (f64::from(c.0) - h).round() as i32,
                    (f64::from(c.1) + 0.8 * h).round() as i32,
                ),
            ];
            area.draw(&Polygon::new(pts.clone(), RGBColor(230, 159, 0).filled()))?;
            let mut closed = pts.clone();
            closed.push(pts[0]);
            area.draw(&PathElement::new(closed, BLACK.stroke_width(2)))?;
        }
        Marker::Cross => {
            let (x, y, d) = (f64::from(c.0), f64::from(c.1), 0.85 * r);
            for (w, col) in [(6.0, WHITE), (3.0, RGBColor(200, 0, 0))] {
                let st = Stroke::solid(col, w);
                stroke::polyline(area, fmt, &[(x - d, y - d), (x + d, y + d)], &st)?;
                stroke::polyline(area, fmt, &[(x - d, y + d), (x + d, y - d)], &st)?;
            }
        }
    }
    Ok(())
}

fn draw_symbol<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    s: &Symbol,
    x: f64,
    cy: f64,
) -> Drawn {
    let y = cy.round() as i32;
    let (x0, x1) = (x.round() as i32, (x + symbol_width(s)).round() as i32);
    match *s {
        Symbol::Line(st) => {
            let xe = x + symbol_width(s);
            stroke::polyline(area, fmt, &[(x, cy), (xe, cy)], &st)?;
        }
        Symbol::Chord(color) => {
            let xe = x + symbol_width(s) - 6.0;
            stroke::polyline(area, fmt, &[(x, cy), (xe, cy)], &Stroke::solid(color, 3.0))?;
            area.draw(&Circle::new((x1 - 6, y), 6, color.filled()))?;
        }
        Symbol::Patch(color) => {
            let h = 14;
            area.draw(&Rectangle::new([(x0, y - h), (x1, y + h)], color.filled()))?;
            area.draw(&Rectangle::new(
                [(x0, y - h), (x1, y + h)],
                RGBColor(90, 90, 90).stroke_width(1),
            ))?;
        }
        Symbol::Marker(m, r) => {
            draw_marker(
                area,
                fmt,
                m,
                ((x + 0.5 * symbol_width(s)).round() as i32, y),
                r,
            )?;
        }
        Symbol::Cased => {
            let pts = [(x, cy), (x + symbol_width(s), cy)];
            for st in CASING {
                stroke::polyline(area, fmt, &pts, &st)?;
            }
        }
    }
    Ok(())
}

/// Width of the whole row, px.
pub(crate) fn row_width(entries: &[Entry]) -> f64 {
    let w: f64 = entries
        .iter()
        .map(|e| symbol_width(&e.symbol) + GAP + text::width(&e.label, LEGEND_FONT))
        .sum();
    w + SPACING * entries.len().saturating_sub(1) as f64
}

/// Draws the entries in one row centred on `(cx, cy)`.
pub(crate) fn draw_row<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    entries: &[Entry],
    (cx, cy): (f64, f64),
) -> Drawn {
    let mut x = cx - 0.5 * row_width(entries);
    for e in entries {
        draw_symbol(area, fmt, &e.symbol, x, cy)?;
        x += symbol_width(&e.symbol) + GAP;
        let st = Style::new(LEGEND_FONT).align(HAlign::Left, VAlign::Center);
        text::draw(area, fmt, &e.label, (x, cy), st)?;
        x += text::width(&e.label, LEGEND_FONT) + SPACING;
    }
    Ok(())
}
