//! Left side bearings from the embedded TrueType font.
//!
//! plotters' ab_glyph renderer (0.3.7) puts each glyph's bitmap at the pen position, dropping
//! the glyph's left side bearing, which makes letter spacing uneven in PNG output ("coeffi
//! cient"). [`super::text`] therefore draws PNG text one character at a time, shifted by the
//! bearing read here from the `hmtx` table (via `cmap` format 4 and `hhea`). SVG text is set by
//! the viewer and needs none of this.

use std::sync::OnceLock;

fn u16_at(d: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*d.get(at)?, *d.get(at + 1)?]))
}

fn i16_at(d: &[u8], at: usize) -> Option<i16> {
    u16_at(d, at).map(|v| v as i16)
}

fn u32_at(d: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *d.get(at)?,
        *d.get(at + 1)?,
        *d.get(at + 2)?,
        *d.get(at + 3)?,
    ]))
}

/// The parts of the font the bearings need.
#[derive(Debug)]
struct Metrics {
    data: &'static [u8],
    cmap4: usize,
    hmtx: usize,
    metrics: u16,
    /// Ascender − descender (hhea), font units: ab_glyph's scale divides by this.
    height: f64,
}

impl Metrics {
    fn parse(data: &'static [u8]) -> Option<Self> {
        let tables = u16_at(data, 4)?;
        let table = |tag: &[u8; 4]| -> Option<usize> {
            (0..usize::from(tables))
                .find_map(|i| {
                    let rec = 12 + 16 * i;
                    (data.get(rec..rec + 4)? == tag).then(|| u32_at(data, rec + 8))?
                })
                .map(|o| o as usize)
        };
        let (cmap, hhea, hmtx) = (table(b"cmap")?, table(b"hhea")?, table(b"hmtx")?);
        let height = f64::from(i16_at(data, hhea + 4)?) - f64::from(i16_at(data, hhea + 6)?);
        let metrics = u16_at(data, hhea + 34)?;
        let subtables = u16_at(data, cmap + 2)?;
        let cmap4 = (0..usize::from(subtables)).find_map(|i| {
            let rec = cmap + 4 + 8 * i;
            let (platform, encoding) = (u16_at(data, rec)?, u16_at(data, rec + 2)?);
            let at = cmap + u32_at(data, rec + 4)? as usize;
            let unicode = (platform == 3 && encoding == 1) || platform == 0;
            (unicode && u16_at(data, at)? == 4).then_some(at)
        })?;
        (height > 0.0).then_some(Self {
            data,
            cmap4,
            hmtx,
            metrics,
            height,
        })
    }

    /// Glyph id of `c` (0 if unmapped).
    fn glyph(&self, c: char) -> Option<u16> {
        let code = u16::try_from(u32::from(c)).ok()?;
        let (d, t) = (self.data, self.cmap4);
        let segs = usize::from(u16_at(d, t + 6)? / 2);
        let ends = t + 14;
        let starts = ends + 2 * segs + 2;
        let deltas = starts + 2 * segs;
        let ranges = deltas + 2 * segs;
        let seg = (0..segs).find(|&s| u16_at(d, ends + 2 * s).is_some_and(|e| e >= code))?;
        let start = u16_at(d, starts + 2 * seg)?;
        if start > code {
            return Some(0);
        }
        let delta = u16_at(d, deltas + 2 * seg)?;
        let range_at = ranges + 2 * seg;
        let range = u16_at(d, range_at)?;
        if range == 0 {
            return Some(code.wrapping_add(delta));
        }
        let g = u16_at(
            d,
            range_at + usize::from(range) + 2 * usize::from(code - start),
        )?;
        Some(if g == 0 { 0 } else { g.wrapping_add(delta) })
    }

    /// Left side bearing of glyph `g`, font units.
    fn lsb(&self, g: u16) -> Option<i16> {
        let n = self.metrics;
        if g < n {
            i16_at(self.data, self.hmtx + 4 * usize::from(g) + 2)
        } else {
            i16_at(
                self.data,
                self.hmtx + 4 * usize::from(n) + 2 * usize::from(g - n),
            )
        }
    }
}

fn metrics() -> Option<&'static Metrics> {
    static M: OnceLock<Option<Metrics>> = OnceLock::new();
    M.get_or_init(|| Metrics::parse(super::DEJAVU_SANS))
        .as_ref()
}

/// The pixel offset ab_glyph drops for `c` at plotters font size `size` (0 if unknown).
pub(crate) fn bearing_px(c: char, size: f64) -> f64 {
    metrics()
        .and_then(|m| {
            let lsb = m.lsb(m.glyph(c)?)?;
            Some((f64::from(lsb) * size / m.height).floor())
        })
        .unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_dejavu_metrics() {
        let m = metrics().expect("font parses");
        assert_eq!(m.height, 2384.0);
        // DejaVu Sans: 'A' is glyph 36 with a bearing of 16 units; 'f' and 'i' are positive.
        assert_eq!(m.glyph('A'), Some(36));
        assert_eq!(m.lsb(36), Some(16));
        assert!(bearing_px('i', 100.0) > 0.0 && bearing_px('f', 100.0) > 0.0);
        assert_eq!(bearing_px('\u{10FFFF}', 100.0), 0.0);
    }
}
