//! Anti-aliased, optionally dashed polylines.
//!
//! plotters' bitmap backend draws wide lines as unsmoothed polygons, one per segment, which
//! leaves sampled curves visibly jagged. In PNG the lines are therefore rasterised here: each
//! pixel's coverage is its distance to the polyline against half the width (round caps and
//! joins), blended once per pixel. In SVG they are plain `<polyline>`s, smoothed by the viewer.

use super::{Area, Drawn, Format};
use plotters::prelude::*;
use std::collections::HashMap;

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stroke {
    pub color: RGBColor,
    /// Width, px.
    pub width: f64,
    /// (dash, gap) lengths, px; None = solid.
    pub dash: Option<(f64, f64)>,
}

impl Stroke {
    /// A solid line.
    pub fn solid(color: RGBColor, width: f64) -> Self {
        Self {
            color,
            width,
            dash: None,
        }
    }
}

/// Splits a polyline into its dashes.
fn dashes(pts: &[(f64, f64)], (on, off): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let (on, off) = (on.max(0.5), off.max(0.0));
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut drawing = true;
    let mut left = on;
    if let Some(&p) = pts.first() {
        cur.push(p);
    }
    for w in pts.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut len = (b.0 - a.0).hypot(b.1 - a.1);
        while len > left {
            let t = left / len;
            let m = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            if drawing {
                if cur.last() != Some(&m) {
                    cur.push(m);
                }
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![m];
            }
            drawing = !drawing;
            len -= left;
            left = if drawing { on } else { off };
            a = m;
        }
        left -= len;
        if drawing && cur.last() != Some(&b) {
            cur.push(b);
        }
    }
    if drawing && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Coverage of the pixels near one segment, merged into `cov` by maximum.
fn cover_segment(cov: &mut HashMap<(i32, i32), f32>, a: (f64, f64), b: (f64, f64), half: f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let reach = half + 1.0;
    let mut visit = |px: i32, py: i32| {
        let (cx, cy) = (f64::from(px) + 0.5, f64::from(py) + 0.5);
        let t = if len2 > 0.0 {
            (((cx - a.0) * dx + (cy - a.1) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (ex, ey) = (cx - a.0 - t * dx, cy - a.1 - t * dy);
        let d2 = ex * ex + ey * ey;
        if d2 >= (half + 0.5) * (half + 0.5) {
            return;
        }
        let c = (half + 0.5 - d2.sqrt()).clamp(0.0, 1.0) as f32;
        if c > 0.0 {
            let e = cov.entry((px, py)).or_insert(0.0);
            *e = e.max(c);
        }
    };
    // Walk along the major axis, scanning a window across it.
    let steep = dy.abs() > dx.abs();
    let (u0, u1) = if steep {
        (a.1.min(b.1), a.1.max(b.1))
    } else {
        (a.0.min(b.0), a.0.max(b.0))
    };
    let slope = if steep {
        if dy != 0.0 { dx / dy } else { 0.0 }
    } else if dx != 0.0 {
        dy / dx
    } else {
        0.0
    };
    let window = reach * (1.0 + slope * slope).sqrt() + 1.0;
    let (s0, s1) = ((u0 - reach).floor() as i32, (u1 + reach).ceil() as i32);
    for s in s0..=s1 {
        let u = (f64::from(s) + 0.5).clamp(u0, u1);
        let v = if steep {
            a.0 + (u - a.1) * slope
        } else {
            a.1 + (u - a.0) * slope
        };
        let (w0, w1) = ((v - window).floor() as i32, (v + window).ceil() as i32);
        for w in w0..=w1 {
            if steep { visit(w, s) } else { visit(s, w) }
        }
    }
}

/// Pixels x in [x0, x1), y in [y0, y1): the only ones a stroke may touch in PNG.
pub(crate) type Clip = (i32, i32, i32, i32);

fn raster<DB: DrawingBackend>(
    area: &Area<DB>,
    pts: &[(f64, f64)],
    s: &Stroke,
    clip: Option<Clip>,
) -> Drawn {
    let mut cov: HashMap<(i32, i32), f32> = HashMap::new();
    let half = 0.5 * s.width;
    if pts.len() == 1 {
        cover_segment(&mut cov, pts[0], pts[0], half);
    }
    for w in pts.windows(2) {
        cover_segment(&mut cov, w[0], w[1], half);
    }
    let (w, h) = area.dim_in_pixel();
    let (x0, y0, x1, y1) = clip.unwrap_or((0, 0, w as i32, h as i32));
    let (x0, y0) = (x0.max(0), y0.max(0));
    let (x1, y1) = (x1.min(w as i32), y1.min(h as i32));
    let mut pixels: Vec<((i32, i32), f32)> = cov.into_iter().collect();
    pixels.sort_unstable_by_key(|(p, _)| *p);
    for ((x, y), c) in pixels {
        if x >= x0 && y >= y0 && x < x1 && y < y1 {
            area.draw_pixel((x, y), &s.color.mix(f64::from(c)))?;
        }
    }
    Ok(())
}

/// Strokes the polyline `pts` (px).
pub(crate) fn polyline<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    pts: &[(f64, f64)],
    s: &Stroke,
) -> Drawn {
    polyline_clipped(area, fmt, pts, s, None)
}

/// Strokes the polyline `pts` (px); in PNG nothing outside `clip` is touched (the round caps
/// would overshoot a frame the line ends on; SVG lines have butt caps).
pub(crate) fn polyline_clipped<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    pts: &[(f64, f64)],
    s: &Stroke,
    clip: Option<Clip>,
) -> Drawn {
    let finite: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let pieces = match s.dash {
        Some(d) => dashes(&finite, d),
        None => vec![finite],
    };
    for piece in pieces.iter().filter(|p| !p.is_empty()) {
        match fmt {
            Format::Png => raster(area, piece, s, clip)?,
            Format::Svg => {
                let ipts: Vec<(i32, i32)> = piece
                    .iter()
                    .map(|p| (p.0.round() as i32, p.1.round() as i32))
                    .collect();
                let width = s.width.round().max(1.0) as u32;
                area.draw(&PathElement::new(ipts, s.color.stroke_width(width)))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_alternate() {
        let d = dashes(&[(0.0, 0.0), (10.0, 0.0), (25.0, 0.0)], (4.0, 2.0));
        assert_eq!(d.len(), 5);
        assert_eq!(d[0], vec![(0.0, 0.0), (4.0, 0.0)]);
        assert_eq!(d[1], vec![(6.0, 0.0), (10.0, 0.0)]);
        assert_eq!(d[4], vec![(24.0, 0.0), (25.0, 0.0)]);
    }

    #[test]
    fn coverage_is_full_on_the_line_and_fades() {
        let mut cov = HashMap::new();
        cover_segment(&mut cov, (0.0, 10.5), (40.0, 10.5), 1.5);
        assert_eq!(cov[&(20, 10)], 1.0);
        assert_eq!(cov[&(20, 11)], 1.0);
        assert!(cov.get(&(20, 13)).is_none_or(|c| *c < 0.01));
    }
}
