//! Colours: the grey ramp of the contour maps ("dark shades indicate large values", as in the
//! thesis), the discrete bands between iso-levels, and a colour-blind-safe line palette.

use plotters::style::RGBColor;

/// CIE L* of the lowest and highest value: the ramp is linear in lightness, hence perceptually
/// uniform, and prints the same in black and white.
const L_LOW: f64 = 97.0;
const L_HIGH: f64 = 14.0;

/// sRGB grey of CIE lightness `l` (0-100).
fn grey_of_lightness(l: f64) -> RGBColor {
    let y = if l > 8.0 {
        ((l + 16.0) / 116.0).powi(3)
    } else {
        l / 903.3
    };
    let c = if y <= 0.003_130_8 {
        12.92 * y
    } else {
        1.055 * y.powf(1.0 / 2.4) - 0.055
    };
    let v = (c.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBColor(v, v, v)
}

/// Lightness at position `t` in [0, 1] of the ramp (0 = lowest value).
fn lightness(t: f64) -> f64 {
    L_LOW + (L_HIGH - L_LOW) * t.clamp(0.0, 1.0)
}

/// The value bands of a filled contour map: `n` iso-levels equally spaced strictly inside
/// [lo, hi] split it into n + 1 bands; with n = 0 the shading is continuous (64 steps) and
/// there are no iso-lines.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bands {
    pub lo: f64,
    pub hi: f64,
    /// Iso-line values (empty for continuous shading).
    pub levels: Vec<f64>,
    /// Band edges, lo..=hi (len = bands + 1).
    edges: Vec<f64>,
}

impl Bands {
    /// Bands over [lo, hi] (hi > lo, both finite) with `n` iso-levels.
    pub fn new(lo: f64, hi: f64, n: usize) -> Self {
        let (count, levels) = if n == 0 { (64, false) } else { (n + 1, true) };
        let edges: Vec<f64> = (0..=count)
            .map(|k| lo + (hi - lo) * k as f64 / count as f64)
            .collect();
        let levels = if levels {
            edges[1..count].to_vec()
        } else {
            Vec::new()
        };
        Self {
            lo,
            hi,
            levels,
            edges,
        }
    }

    /// Number of bands.
    pub fn count(&self) -> usize {
        self.edges.len() - 1
    }

    /// The band holding `v` (values outside [lo, hi] go to the end bands).
    pub fn band(&self, v: f64) -> usize {
        let n = self.count();
        let t = (v - self.lo) / (self.hi - self.lo) * n as f64;
        if t.is_nan() {
            0
        } else {
            (t.floor().max(0.0) as usize).min(n - 1)
        }
    }

    /// Lower and upper edge of band `i`.
    pub fn range(&self, i: usize) -> (f64, f64) {
        (self.edges[i], self.edges[i + 1])
    }

    /// Ramp position of band `i`: the lowest band is the lightest, the highest the darkest.
    fn position(&self, i: usize) -> f64 {
        let n = self.count();
        if n <= 1 {
            0.5
        } else {
            i as f64 / (n - 1) as f64
        }
    }

    /// Fill colour of band `i`.
    pub fn color(&self, i: usize) -> RGBColor {
        grey_of_lightness(lightness(self.position(i)))
    }

    /// Colour of the iso-line between band `k` and `k + 1`: dark on light shades, light on dark.
    pub fn line_color(&self, k: usize) -> RGBColor {
        let l = 0.5 * (lightness(self.position(k)) + lightness(self.position(k + 1)));
        if l > 45.0 {
            RGBColor(25, 25, 25)
        } else {
            RGBColor(235, 235, 235)
        }
    }
}

/// Okabe-Ito colours, safe for colour-blind readers: one per case.
pub(crate) const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Downstroke and upstroke colours of the trajectory snapshots.
pub(crate) const DOWNSTROKE: RGBColor = RGBColor(20, 80, 200);
pub(crate) const UPSTROKE: RGBColor = RGBColor(200, 30, 30);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_runs_light_to_dark() {
        let b = Bands::new(0.0, 1.0, 9);
        assert_eq!(b.count(), 10);
        assert_eq!(b.levels.len(), 9);
        assert_eq!(b.band(0.0), 0);
        assert_eq!(b.band(1.0), 9);
        assert_eq!(b.band(0.55), 5);
        let (c0, c9) = (b.color(0), b.color(9));
        assert!(c0.0 > 240 && c9.0 < 50, "{c0:?} {c9:?}");
    }
}
