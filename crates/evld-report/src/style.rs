//! One look for every figure: the bundled font, sizes, palette and colour scales.

use plotters::style::{FontStyle, RGBColor, register_font};
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, see fonts/LICENSE-DejaVu.txt), compiled in so that
/// text renders on a machine without system fonts.
pub(crate) const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
/// The font's file name beside a report page.
pub(crate) const FONT_FILE: &str = "DejaVuSans.ttf";
/// The font's licence, which travels with it.
pub(crate) const FONT_LICENSE: &[u8] = include_bytes!("../fonts/LICENSE-DejaVu.txt");
/// The licence's file name beside a report page.
pub(crate) const FONT_LICENSE_FILE: &str = "LICENSE-DejaVu.txt";

/// The family name figures use: the bundled font's own, so that an SVG names it (and its
/// `@font-face`, [`SVG_STYLE`], loads it from beside the SVG) and sets as the PNG does.
pub const FAMILY: &str = "DejaVu Sans";

/// Each SVG's style: the bundled font from the file beside it, for a reader without it, and
/// round line joins (a sharp turn in a thick line ends at the point, not in a miter spike).
pub const SVG_STYLE: &str = "<defs><style>@font-face{font-family:'DejaVu Sans';src:url('DejaVuSans.ttf') format('truetype')}polyline,path,line{stroke-linejoin:round;stroke-linecap:round}</style></defs>";

/// Figure size [px].
pub const SIZE: (u32, u32) = (1600, 1000);
/// Title font size [px].
pub const TITLE: u32 = 42;
/// Axis-description font size [px].
pub const AXIS: u32 = 37;
/// Tick-label font size [px], the smallest text in a figure. Plotters' size is the line
/// height; the em (the SVG's `font-size`) is this / 1.24 = 26.6 px: 8 pt when the 1600 px
/// figure is pasted 16 cm wide.
pub const LABEL: u32 = 33;
/// The width [px] of a number's text at `size` (plotters' size, the line height; the em is
/// size / 1.24) by DejaVu Sans' advances: digits, the minus and the rest 0.636 em, the point
/// 0.32 em.
pub fn number_width_px(text: &str, size: u32) -> f64 {
    let ems: f64 = text.chars().map(|c| if c == '.' { 0.32 } else { 0.636 }).sum();
    ems * f64::from(size) / 1.24
}
/// The smallest `font-size` a figure's SVG may carry [px] (tests hold every text to it).
pub const MIN_FONT_SIZE_PX: f64 = 26.0;

/// Reference lines of secondary weight (the parity plot's ±5 % lines).
pub const GREY: RGBColor = RGBColor(140, 140, 140);

/// Series colours (a colour-blind-safe cycle).
pub const SERIES: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];
/// Limit and reference lines.
pub const LIMIT: RGBColor = RGBColor(40, 40, 40);
/// Flagged steps.
pub const FLAG: RGBColor = RGBColor(200, 30, 30);

static REGISTER: Once = Once::new();

/// Register the bundled font (idempotent).
pub fn ensure_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font: a failure here would be a build defect, and
        // plotters then falls back to drawing no text rather than failing.
        let _ = register_font(FAMILY, FontStyle::Normal, FONT);
        let _ = register_font(FAMILY, FontStyle::Bold, FONT);
    });
}

/// A colour scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Viridis (sequential), for losses and efficiencies.
    Sequential,
    /// Blue–white–red (diverging, symmetric about 0), for residuals and errors.
    Diverging,
}

const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];
const DIVERGING: [(u8, u8, u8); 5] =
    [(33, 102, 172), (146, 197, 222), (247, 247, 247), (244, 165, 130), (178, 24, 43)];

fn interpolate(stops: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Viridis at `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    interpolate(&VIRIDIS, t)
}

impl Scale {
    /// Colour of `value` on the range `[low, high]`.
    pub fn color(self, value: f64, low: f64, high: f64) -> RGBColor {
        let t = if high > low { (value - low) / (high - low) } else { 0.5 };
        match self {
            Self::Sequential => interpolate(&VIRIDIS, t),
            Self::Diverging => interpolate(&DIVERGING, t),
        }
    }

    /// The range to show for `values`: min..max, or symmetric ±max|v| for a diverging scale.
    pub fn range(self, values: impl Iterator<Item = f64>) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        match self {
            Self::Sequential => {
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo - 0.5, hi + 0.5)
                }
            }
            Self::Diverging => {
                let m = lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE);
                (-m, m)
            }
        }
    }
}
