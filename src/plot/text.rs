//! Text with a little markup, placed identically in PNG and SVG.
//!
//! Markup: `_x` or `_{xy}` is a subscript, `^x` or `^{xy}` a superscript, `\_` and `\^` are
//! literal. A combining accent (U+0300-U+036F, e.g. the hat in "k̂") is drawn centred over the
//! preceding character, which plotters' own text layout cannot do.
//!
//! Sizes are plotters font sizes in px (the ab_glyph scale: ascender to descender of DejaVu
//! Sans). Positions are by baseline, so the two backends, which anchor text differently, agree.

use super::{Area, Drawn, Format, glyphs};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontTransform, RGBColor};

/// (ascender − descender) / em of DejaVu Sans: ab_glyph scales a font of size s so that this
/// height is s px, i.e. an em of s / EM_RATIO px.
const EM_RATIO: f64 = 2384.0 / 2048.0;

/// The font family the embedded font is registered under. The name doubles as the SVG
/// `font-family` list: DejaVu Sans where the viewer has it, else its default sans-serif.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Horizontal alignment of a label at its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical alignment of a label at its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VAlign {
    /// The top of capitals at the anchor.
    Top,
    /// Capitals centred on the anchor.
    Center,
    /// The bottom of descenders at the anchor.
    Bottom,
}

/// How a label is set.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Style {
    pub size: f64,
    pub h: HAlign,
    pub v: VAlign,
    /// Reads bottom to top (a y-axis label).
    pub rotated: bool,
    pub color: RGBColor,
}

impl Style {
    /// Black, left/top aligned, horizontal.
    pub fn new(size: f64) -> Self {
        Self {
            size,
            h: HAlign::Left,
            v: VAlign::Top,
            rotated: false,
            color: BLACK,
        }
    }
    pub fn align(mut self, h: HAlign, v: VAlign) -> Self {
        self.h = h;
        self.v = v;
        self
    }
    pub fn rotated(mut self) -> Self {
        self.rotated = true;
        self
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Script {
    Normal,
    Sub,
    Sup,
}

/// A piece of text set at one size and baseline.
#[derive(Debug, Clone, PartialEq)]
struct Run {
    text: String,
    script: Script,
    /// A spacing accent to centre over the run (a single character).
    accent: Option<char>,
}

/// The spacing form of a combining accent.
fn spacing_accent(c: char) -> Option<char> {
    match c {
        '\u{0302}' => Some('\u{02C6}'),
        '\u{0303}' => Some('\u{02DC}'),
        '\u{0304}' => Some('\u{02C9}'),
        '\u{0307}' => Some('\u{02D9}'),
        '\u{0308}' => Some('\u{00A8}'),
        '\u{0301}' => Some('\u{00B4}'),
        '\u{0300}' => Some('\u{0060}'),
        _ => None,
    }
}

fn is_combining(c: char) -> bool {
    ('\u{0300}'..='\u{036F}').contains(&c)
}

fn push_char(runs: &mut Vec<Run>, script: Script, c: char) {
    if is_combining(c) {
        let Some(acc) = spacing_accent(c) else {
            return;
        };
        // Split the preceding character into a run of its own carrying the accent.
        if let Some(last) = runs.last_mut()
            && last.script == script
            && last.accent.is_none()
            && let Some(base) = last.text.pop()
        {
            if last.text.is_empty() {
                runs.pop();
            }
            runs.push(Run {
                text: base.to_string(),
                script,
                accent: Some(acc),
            });
            runs.push(Run {
                text: String::new(),
                script,
                accent: None,
            });
        }
        return;
    }
    match runs.last_mut() {
        Some(last) if last.script == script && last.accent.is_none() => last.text.push(c),
        _ => runs.push(Run {
            text: c.to_string(),
            script,
            accent: None,
        }),
    }
}

/// Splits marked-up text into runs.
fn parse(s: &str) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    let mut it = s.chars().peekable();
    while let Some(c) = it.next() {
        match c {
            '\\' if matches!(it.peek(), Some('_' | '^' | '\\')) => {
                if let Some(n) = it.next() {
                    push_char(&mut runs, Script::Normal, n);
                }
            }
            '_' | '^' => {
                let script = if c == '_' { Script::Sub } else { Script::Sup };
                if it.peek() == Some(&'{') {
                    it.next();
                    for n in it.by_ref() {
                        if n == '}' {
                            break;
                        }
                        push_char(&mut runs, script, n);
                    }
                } else if let Some(n) = it.next() {
                    push_char(&mut runs, script, n);
                    // Keep a combining accent with its subscript letter.
                    while let Some(&m) = it.peek() {
                        if !is_combining(m) {
                            break;
                        }
                        it.next();
                        push_char(&mut runs, script, m);
                    }
                }
            }
            _ => push_char(&mut runs, Script::Normal, c),
        }
    }
    runs.retain(|r| !r.text.is_empty());
    runs
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

/// Advance width of plain text, px (0 if the font is unavailable).
pub(crate) fn plain_width(text: &str, size: f64) -> f64 {
    font(size)
        .font
        .layout_box(text)
        .map(|((x0, _), (x1, _))| f64::from(x1 - x0))
        .unwrap_or(0.0)
}

fn run_size(r: &Run, size: f64) -> f64 {
    match r.script {
        Script::Normal => size,
        Script::Sub | Script::Sup => 0.7 * size,
    }
}

/// Width of marked-up text, px.
pub(crate) fn width(text: &str, size: f64) -> f64 {
    parse(text)
        .iter()
        .map(|r| plain_width(&r.text, run_size(r, size)))
        .sum()
}

/// Characters that reach the ascender line (an accent over them must sit higher).
fn is_tall(s: &str) -> bool {
    s.chars()
        .any(|c| c.is_uppercase() || "bdfhklt0123456789βδζθλξ".contains(c))
}

/// Draws marked-up `text` at `anchor` (px, in `area`'s coordinates).
pub(crate) fn draw<DB: DrawingBackend>(
    area: &Area<DB>,
    fmt: Format,
    text: &str,
    anchor: (f64, f64),
    st: Style,
) -> Drawn {
    let runs = parse(text);
    let s = st.size;
    let widths: Vec<f64> = runs
        .iter()
        .map(|r| plain_width(&r.text, run_size(r, s)))
        .collect();
    let total: f64 = widths.iter().sum();
    // Local frame: x along the text, y down (towards descenders), origin at the anchor.
    let x0 = match st.h {
        HAlign::Left => 0.0,
        HAlign::Center => -0.5 * total,
        HAlign::Right => -total,
    };
    // DejaVu Sans at plotters size s: cap height 0.626 s, descender 0.203 s.
    let baseline = match st.v {
        VAlign::Top => 0.626 * s,
        VAlign::Center => 0.313 * s,
        VAlign::Bottom => -0.203 * s,
    };
    let to_screen = |lx: f64, ly: f64| -> (i32, i32) {
        let (dx, dy) = if st.rotated { (ly, -lx) } else { (lx, ly) };
        (
            (anchor.0 + dx).round() as i32,
            (anchor.1 + dy).round() as i32,
        )
    };
    let transform = if st.rotated {
        FontTransform::Rotate270
    } else {
        FontTransform::None
    };
    // Where each backend puts the baseline below a top-anchored text position.
    let top_to_baseline = |size: f64| match fmt {
        Format::Png => 0.5 * size,
        Format::Svg => 0.76 * size / EM_RATIO,
    };
    // plotters writes an SVG font-size of size / 1.24; ab_glyph's em is size / EM_RATIO.
    let backend_size = |size: f64| match fmt {
        Format::Png => size,
        Format::Svg => size * 1.24 / EM_RATIO,
    };
    let mut x = x0;
    for (r, w) in runs.iter().zip(&widths) {
        let rs = run_size(r, s);
        let bl = baseline
            + match r.script {
                Script::Normal => 0.0,
                Script::Sub => 0.22 * s,
                Script::Sup => -0.36 * s,
            };
        let style = font(backend_size(rs))
            .color(&st.color)
            .transform(transform.clone())
            .pos(Pos::new(HPos::Left, VPos::Top));
        let top = bl - top_to_baseline(rs);
        match fmt {
            Format::Svg => {
                // SVG collapses leading and trailing blanks: skip them by position instead.
                let body = r.text.trim_start();
                let lead = plain_width(&r.text[..r.text.len() - body.len()], rs);
                let body = body.trim_end();
                if !body.is_empty() {
                    let pos = to_screen(x + lead, top);
                    area.draw(&Text::new(body.to_string(), pos, style))?;
                }
            }
            Format::Png => {
                // One character at a time at its own bearing (see `glyphs`); the pen position
                // of character i is the width up to and including it (kerning kept) less its
                // own advance.
                for (i, c) in r.text.char_indices() {
                    if c.is_whitespace() {
                        continue;
                    }
                    let end = i + c.len_utf8();
                    let pen = plain_width(&r.text[..end], rs) - plain_width(&r.text[i..end], rs);
                    let cx = x + pen + glyphs::bearing_px(c, rs);
                    area.draw(&Text::new(c.to_string(), to_screen(cx, top), style.clone()))?;
                }
            }
        }
        if let Some(acc) = r.accent {
            let raise = if is_tall(&r.text) { 0.17 * rs } else { 0.0 };
            let acc_s = acc.to_string();
            let atop = bl - raise - top_to_baseline(rs);
            let (ax, h) = match fmt {
                Format::Svg => (x + 0.5 * w, HPos::Center),
                Format::Png => {
                    let wa = plain_width(&acc_s, rs);
                    (x + 0.5 * (w - wa) + glyphs::bearing_px(acc, rs), HPos::Left)
                }
            };
            let astyle = font(backend_size(rs))
                .color(&st.color)
                .transform(transform.clone())
                .pos(Pos::new(h, VPos::Top));
            area.draw(&Text::new(acc_s, to_screen(ax, atop), astyle))?;
        }
        x += w;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup() {
        let r = parse("k̂_θ (–)");
        let texts: Vec<(&str, Script, Option<char>)> = r
            .iter()
            .map(|r| (r.text.as_str(), r.script, r.accent))
            .collect();
        assert_eq!(
            texts,
            vec![
                ("k", Script::Normal, Some('\u{02C6}')),
                ("θ", Script::Sub, None),
                (" (–)", Script::Normal, None),
            ]
        );
        let r = parse("C_{F,tran} a\\_b x^2");
        assert_eq!(r[1].text, "F,tran");
        assert_eq!(r[2].text, " a_b x");
        assert_eq!(r[3].script, Script::Sup);
    }
}
