//! Left side bearings from the embedded TrueType font.
//!
//! plotters' ab_glyph renderer (0.3.7) puts each glyph's bitmap at the pen position, dropping
//! the glyph's left side bearing, which makes letter spacing uneven in PNG output ("coeffi
//! cient"). [`super::text`] therefore draws PNG text one character at a time, shifted by the
//! bearing that ab_glyph reads from the font. SVG text is set by the viewer and needs none of
//! this.

use ab_glyph::{Font, FontRef};
use std::sync::OnceLock;

fn font() -> Option<&'static FontRef<'static>> {
    static F: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    F.get_or_init(|| FontRef::try_from_slice(super::DEJAVU_SANS).ok())
        .as_ref()
}

/// The pixel offset ab_glyph drops for `c` at plotters font size `size` (0 if unknown): the
/// bearing in font units scaled as ab_glyph scales, by ascender − descender.
pub(crate) fn bearing_px(c: char, size: f64) -> f64 {
    let Some(f) = font() else {
        return 0.0;
    };
    let id = f.glyph_id(c);
    let height = f64::from(f.height_unscaled());
    if id.0 == 0 || height <= 0.0 {
        return 0.0;
    }
    (f64::from(f.h_side_bearing_unscaled(id)) * size / height).floor()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_dejavu_metrics() {
        let f = font().expect("font parses");
        assert_eq!(f.height_unscaled(), 2384.0);
        // DejaVu Sans: 'A' is glyph 36 with a bearing of 16 units; 'f' and 'i' are positive.
        assert_eq!(f.glyph_id('A').0, 36);
        assert_eq!(f.h_side_bearing_unscaled(f.glyph_id('A')), 16.0);
        assert!(bearing_px('i', 100.0) > 0.0 && bearing_px('f', 100.0) > 0.0);
        assert_eq!(bearing_px('\u{10FFFF}', 100.0), 0.0);
    }
}
