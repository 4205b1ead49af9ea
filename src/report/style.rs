//! The look shared by every figure: canvas size, the embedded font, the colour-blind-safe
//! palette (Okabe–Ito), the viridis colour map, and small layout helpers (axis ranges,
//! polyline sampling).
//!
//! Fonts: plotters' SVG backend writes text as `<text>` elements but needs a font to measure
//! text for layout (label areas, legend boxes, centring). flik embeds DejaVu Sans
//! (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera licence, see `assets/fonts/LICENSE-DejaVu.txt`)
//! through plotters' `ab_glyph` feature, so layout is identical on every machine and nothing
//! depends on fontconfig or installed fonts. The SVG names the family
//! `"DejaVu Sans, Verdana, sans-serif"` so a viewer without DejaVu falls back to a similar
//! wide sans-serif.

use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ReportError;

/// Canvas size in pixels (width, height).
pub const SIZE: (u32, u32) = (800, 500);

/// The family name written into SVG `font-family` and registered with plotters.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font with plotters once per process.
pub fn ensure_font() -> Result<(), ReportError> {
    let ok = *FONT_REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(ReportError::Font)
    }
}

pub const TITLE_PX: f64 = 21.0;
pub const AXIS_DESC_PX: f64 = 16.0;
pub const TICK_PX: f64 = 13.0;
pub const LEGEND_PX: f64 = 14.0;

/// A text style in the embedded font. Sizes are plotters sizes (the SVG's font-size is
/// size/1.24).
pub fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FontFamily::Name(FONT_FAMILY), size * 1.24)).color(&INK)
}

/// The largest size up to `size` (down to 60 % of it) at which `s` is at most `max_px` wide,
/// so long titles and labels shrink instead of running off the canvas.
pub fn fitted(s: &str, size: f64, max_px: u32) -> TextStyle<'static> {
    let mut k = size;
    while k > 0.6 * size {
        match text(k).font.box_size(s) {
            Ok((w, _)) if w <= max_px => break,
            Ok(_) => k -= 0.5,
            Err(_) => break,
        }
    }
    text(k)
}

/// Text anchored at its right edge, vertically centred.
pub fn text_right(size: f64) -> TextStyle<'static> {
    text(size).pos(Pos::new(HPos::Right, VPos::Center))
}

pub const INK: RGBColor = RGBColor(34, 34, 34);
pub const GRID_BOLD: RGBColor = RGBColor(214, 214, 214);
pub const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
pub const AXIS: RGBColor = RGBColor(90, 90, 90);
pub const MISSING: RGBColor = RGBColor(200, 200, 200);

/// Okabe & Ito (2008) colour-blind-safe palette, ordered for contrast on white: blue,
/// vermillion, bluish green, reddish purple, orange, sky blue, black, yellow.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// The i-th series colour (the palette repeats after 8).
pub fn series_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Matplotlib's viridis sampled at 0, 0.1, ..., 1 (perceptually uniform, colour-blind-safe,
/// dark at low values).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x24, 0x75),
    (0x41, 0x44, 0x87),
    (0x35, 0x5f, 0x8d),
    (0x2a, 0x78, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x22, 0xa8, 0x84),
    (0x44, 0xbf, 0x70),
    (0x7a, 0xd1, 0x51),
    (0xbd, 0xdf, 0x26),
    (0xfd, 0xe7, 0x25),
];

/// Viridis at `u` in 0..=1 (clamped), linearly interpolated between the table's stops.
pub fn viridis(u: f64) -> RGBColor {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let h = u * (VIRIDIS.len() - 1) as f64;
    let i = (h.floor() as usize).min(VIRIDIS.len() - 2);
    let f = h - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Min and max of the finite values, or `None`.
pub fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// An axis range covering `extent` with `pad` (fraction of the span) on each side. A
/// degenerate or missing extent still gives a usable, non-empty range.
pub fn padded(extent: Option<(f64, f64)>, pad: f64) -> (f64, f64) {
    match extent {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo <= f64::EPSILON * hi.abs().max(1.0) => {
            let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            (lo - half, hi + half)
        }
        Some((lo, hi)) => {
            let span = hi - lo;
            (lo - pad * span, hi + pad * span)
        }
    }
}

/// Points along a polyline, with `per_segment` samples per segment (for legend placement).
pub fn densify(points: &[(f64, f64)], per_segment: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * per_segment.max(1));
    for w in points.windows(2) {
        for k in 0..per_segment.max(1) {
            let f = k as f64 / per_segment.max(1) as f64;
            out.push((
                w[0].0 + f * (w[1].0 - w[0].0),
                w[0].1 + f * (w[1].1 - w[0].1),
            ));
        }
    }
    if let Some(&last) = points.last() {
        out.push(last);
    }
    out
}
