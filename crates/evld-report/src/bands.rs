//! The bands of an iso-line map: round levels (denser towards an efficiency peak, symmetric
//! about 0 for differences) with their colours, and the colour bar that shows them, each band
//! as tall as its share of the value range.

use crate::charts::{DrawResult, err};
use crate::style::{FAMILY, LABEL, LIMIT, Scale, viridis};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Band edges and their colours: band `k` is `edges[k] ≤ v < edges[k + 1]` (the last band
/// includes its top), drawn in `colors[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// Increasing edges; the first and last are the data's extremes.
    pub edges: Vec<f64>,
    /// One colour a band.
    pub colors: Vec<RGBColor>,
}

impl Bands {
    /// Efficiency bands [%] from `lo` to `hi` (the data's extremes) at round levels, denser
    /// towards the peak: every 10 % more than 30 below it, 5 % within 30, 2 % within 10 and
    /// 1 % within 4 (80, 85, 90, 92, 94, 95, 96 … as a datasheet draws them).
    pub fn efficiency(lo: f64, hi: f64) -> Self {
        let mut levels: Vec<f64> = (1..100)
            .filter(|&k| {
                let gap = hi - f64::from(k);
                let step = if gap > 30.0 {
                    10
                } else if gap > 10.0 {
                    5
                } else if gap > 4.0 {
                    2
                } else {
                    1
                };
                k % step == 0
            })
            .map(f64::from)
            .filter(|&v| v > lo && v < hi)
            .collect();
        if levels.len() < 3 {
            levels = round_levels(lo, hi, 6);
        }
        Self::sequential_with(lo, hi, levels)
    }

    /// Bands at round steps (about `count`) from `lo` to `hi`, coloured in order (viridis).
    pub fn sequential(lo: f64, hi: f64, count: usize) -> Self {
        Self::sequential_with(lo, hi, round_levels(lo, hi, count))
    }

    fn sequential_with(lo: f64, hi: f64, levels: Vec<f64>) -> Self {
        let mut edges = vec![lo];
        edges.extend(levels);
        edges.push(if hi > lo { hi } else { lo + 1.0 });
        let n = edges.len() - 1;
        let colors = (0..n).map(|k| viridis((k as f64 + 0.5) / n as f64)).collect();
        Self { edges, colors }
    }

    /// Bands symmetric about 0 from −`magnitude` to +`magnitude` (the largest difference:
    /// the bar's ends are the data's) on the diverging scale centred at 0, for differences.
    /// The step is about `typical` (an RMSE: a band a typical error) at 1, 2 or 5 × 10ⁿ, at
    /// most a third of `magnitude` (six bands at least) and at least a twelfth (24 at most).
    pub fn diverging(magnitude: f64, typical: f64) -> Self {
        let m = if magnitude.is_finite() && magnitude > 0.0 { magnitude } else { 1.0 };
        let typical = if typical.is_finite() && typical > 0.0 { typical } else { m / 4.0 };
        let mut step = nice_step_down(typical.clamp(m / 12.0, m / 3.0));
        if 2.0 * m / step > 26.0 {
            step = nice_step(m / 12.0);
        }
        let mut edges = vec![-m];
        let top = (m / step - 1e-9).floor() as i64;
        edges.extend((-top..=top).map(|k| k as f64 * step).filter(|v| v.abs() < m - 1e-9 * m));
        edges.push(m);
        let colors = edges.windows(2).map(|w| Scale::Diverging.color(0.5 * (w[0] + w[1]), -m, m)).collect();
        Self { edges, colors }
    }

    /// The same bands (colours kept) restricted to `lo..hi`, a figure's own range within
    /// the shared one: its bar then runs from its lowest to its highest value.
    #[must_use]
    pub fn clipped(&self, lo: f64, hi: f64) -> Self {
        let last = self.edges.len() - 1;
        let (lo, hi) = (lo.max(self.edges[0]), hi.min(self.edges[last]));
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            return self.clone();
        }
        let mut edges = vec![lo];
        let mut colors = Vec::new();
        for k in 0..self.colors.len() {
            let (a, b) = (self.edges[k], self.edges[k + 1]);
            if b <= lo || a >= hi {
                continue;
            }
            if a > lo {
                edges.push(a);
            }
            colors.push(self.colors[k]);
        }
        edges.push(hi);
        Self { edges, colors }
    }

    /// The colour of the band holding `v` (the ends included; `None` beyond them).
    pub fn color_of(&self, v: f64) -> Option<RGBColor> {
        let last = self.edges.len() - 1;
        if !(v >= self.edges[0] && v <= self.edges[last]) {
            return None;
        }
        let k = self.edges[1..last].iter().take_while(|&&e| v >= e).count();
        Some(self.colors[k])
    }

    /// The interior edges: the levels of the contour lines.
    pub fn levels(&self) -> &[f64] {
        &self.edges[1..self.edges.len() - 1]
    }
}

/// Round levels strictly between `lo` and `hi`, about `count` bands' worth.
fn round_levels(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    if hi <= lo {
        return Vec::new();
    }
    let step = nice_step((hi - lo) / count.max(1) as f64);
    let first = (lo / step).floor() as i64 + 1;
    let last = (hi / step).ceil() as i64;
    (first..=last).map(|k| k as f64 * step).filter(|&v| v > lo && v < hi).collect()
}

/// 1, 2 or 5 × 10ⁿ at or above `x`.
pub fn nice_step(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&s| s >= x * (1.0 - 1e-12)).unwrap_or(10.0 * p)
}

/// 1, 2 or 5 × 10ⁿ at or below `x`.
pub fn nice_step_down(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [10.0, 5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|&s| s <= x * (1.0 + 1e-12)).unwrap_or(p)
}

/// A level as a label: as many decimals as it has (92, 92.5, 0.25).
pub fn level_text(v: f64) -> String {
    for decimals in 0..4 {
        let text = format!("{v:.decimals$}");
        if (text.parse::<f64>().unwrap_or(f64::NAN) - v).abs() <= 1e-9 * v.abs().max(1.0) {
            return if text == "-0" { "0".to_owned() } else { text };
        }
    }
    format!("{v:.4}")
}

/// A data extreme as the end of a colour bar: three significant digits, at most one decimal
/// from 10 up (5.19, 96.3, 0.00724).
pub fn end_text(v: f64) -> String {
    let a = v.abs();
    let text = if !(f64::MIN_POSITIVE..100.0).contains(&a) {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        let decimals = (2.0 - a.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    };
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".to_owned() } else { text }
}

/// The width of `bands`' colour bar [px]: [`crate::charts::BAR_PX`], or more when its
/// widest label (an end's three significant digits, `-0.00563`) would run into the quantity
/// written along the bar.
pub fn bar_px(bands: &Bands) -> u32 {
    let (lo, hi) = (bands.edges[0], bands.edges[bands.edges.len() - 1]);
    let texts = [end_text(lo), end_text(hi)].into_iter().chain(bands.levels().iter().map(|&v| level_text(v)));
    // Each em taken as the label's line height (1.24 em): room to spare.
    let widest = texts.map(|t| crate::style::number_width_px(&t, LABEL) * 1.24).fold(0.0, f64::max);
    // Ticks to x = 64, the label, a gap, the rotated quantity (one line), the margin.
    let needed = (64.0 + widest + 10.0 + f64::from(LABEL) + 8.0).ceil() as u32;
    needed.max(crate::charts::BAR_PX)
}

/// A vertical bar of the bands, each as tall as its share of the value range (a 1 % band
/// is a tenth of a 10 % one), labelled at its edges where labels do not collide (the ends,
/// the data's extremes, always), the quantity written along it.
pub fn band_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, bands: &Bands, label: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let (top, bottom) = (70.0, f64::from(h) - 100.0);
    let (lo, hi) = (bands.edges[0], bands.edges[bands.edges.len() - 1]);
    let (x0, x1) = (12, 52);
    let y_of = |v: f64| {
        let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
        (bottom - t * (bottom - top)).round() as i32
    };
    for (k, color) in bands.colors.iter().enumerate() {
        let (a, b) = (y_of(bands.edges[k + 1]), y_of(bands.edges[k]));
        area.draw(&Rectangle::new([(x0, a), (x1, b.max(a + 1))], color.filled())).map_err(err)?;
    }
    area.draw(&Rectangle::new([(x0, y_of(hi)), (x1, y_of(lo))], LIMIT.stroke_width(1))).map_err(err)?;
    let font = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(HPos::Left, VPos::Center));
    let last = bands.edges.len() - 1;
    // The ends first, then each level far enough from every label placed.
    let gap = i32::try_from(LABEL).unwrap_or(33);
    let mut placed: Vec<i32> = vec![y_of(lo), y_of(hi)];
    let mut labelled = vec![0, last];
    for (k, &edge) in bands.edges.iter().enumerate().take(last).skip(1) {
        let y = y_of(edge);
        if placed.iter().all(|&p| (p - y).abs() >= gap) {
            placed.push(y);
            labelled.push(k);
        }
    }
    for k in labelled {
        let edge = bands.edges[k];
        let y = y_of(edge);
        area.draw(&Rectangle::new([(x1, y - 1), (x1 + 8, y + 1)], LIMIT.filled())).map_err(err)?;
        let text = if k == 0 || k == last { end_text(edge) } else { level_text(edge) };
        area.draw(&Text::new(text, (x1 + 12, y), font.clone())).map_err(err)?;
    }
    let along = (FAMILY, LABEL)
        .into_font()
        .transform(FontTransform::Rotate270)
        .color(&LIMIT)
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    let at = ((f64::from(w) - 6.0).round() as i32, f64::midpoint(top, bottom).round() as i32);
    area.draw(&Text::new(label.to_owned(), at, along)).map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn efficiency_bands_are_round_and_denser_towards_the_peak() {
        let b = Bands::efficiency(5.19, 96.3);
        assert_eq!(b.edges.first(), Some(&5.19));
        assert_eq!(b.edges.last(), Some(&96.3));
        let levels = b.levels();
        for want in [10.0, 60.0, 70.0, 75.0, 80.0, 85.0, 88.0, 90.0, 92.0, 93.0, 94.0, 95.0, 96.0] {
            assert!(levels.iter().any(|&l| (l - want).abs() < 1e-12), "{want} in {levels:?}");
        }
        assert!(!levels.iter().any(|&l| (l - 65.0).abs() < 1e-12 || (l - 91.0).abs() < 1e-12));
        assert_eq!(b.color_of(5.19), Some(b.colors[0]));
        assert_eq!(b.color_of(96.3), b.colors.last().copied());
        assert_eq!(b.color_of(92.0), b.color_of(92.5));
        assert_ne!(b.color_of(91.9), b.color_of(92.0));
        assert_eq!(b.color_of(97.0), None);
        assert_eq!(b.colors.len(), b.edges.len() - 1);
        // A flat map still gets bands.
        assert!(Bands::efficiency(94.1, 94.6).levels().len() >= 3);
    }

    #[test]
    fn diverging_bands_are_symmetric_about_zero() {
        // A figure's own range keeps the shared colours.
        let shared = Bands::efficiency(5.19, 96.3);
        let own = shared.clipped(56.0, 91.1);
        assert_eq!((own.edges[0], own.edges[own.edges.len() - 1]), (56.0, 91.1));
        assert_eq!(own.color_of(90.5), shared.color_of(90.5));
        assert_eq!(own.color_of(57.0), shared.color_of(57.0));
        assert_eq!(own.colors.len(), own.edges.len() - 1);
        // Ends at the largest difference; six bands at least, about one RMSE each.
        let b = Bands::diverging(8.97, 1.65);
        assert_eq!((b.edges[0], b.edges[b.edges.len() - 1]), (-8.97, 8.97));
        assert!(b.colors.len() >= 6 && b.edges.iter().any(|&e| (e - 1.0).abs() < 1e-12), "{:?}", b.edges);
        assert!(Bands::diverging(0.5, 0.4).colors.len() >= 6);
        assert!(Bands::diverging(8.0, 1e-6).colors.len() <= 26);
        let b = Bands::diverging(0.0063, 0.002);
        assert!((b.edges[0] + 0.0063).abs() < 1e-15 && (b.edges[b.edges.len() - 1] - 0.0063).abs() < 1e-15);
        for (lo, hi) in b.edges.iter().zip(b.edges.iter().rev()) {
            assert!((lo + hi).abs() < 1e-15, "{:?}", b.edges);
        }
        assert!(b.levels().iter().any(|l| l.abs() < 1e-15));
        assert_eq!(level_text(0.002), "0.002");
        assert_eq!(level_text(92.0), "92");
        assert_eq!(level_text(-0.0), "0");
        assert_eq!(end_text(0.0072), "0.00720");
        assert_eq!(end_text(-0.0072), "-0.00720");
        assert_eq!(end_text(5.19), "5.19");
        assert_eq!(end_text(96.31), "96.3");
        assert_eq!(end_text(1452.8), "1453");
    }
}
