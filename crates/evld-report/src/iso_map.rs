//! Iso-line maps over the torque–speed plane, as Motor-CAD, ADVISOR and MATLAB's `contourf`
//! draw them: filled bands between round levels and labelled contour lines (marching squares
//! by the `contour` crate), masked exactly to the motor's envelope, with a colour bar of the
//! bands that covers the data shown.

use crate::charts::{Axes, DrawResult, Series, cartesian, err, legend};
use crate::field::Field;
pub use crate::mask::envelope_torque;
use crate::mask::{mask_beyond_envelope, paint_outside};
use crate::style::{FAMILY, LABEL, LIMIT, Scale, viridis};
use contour::ContourBuilder;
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

/// What an iso-line map shows.
#[derive(Debug, Clone)]
pub struct IsoLayer<'a> {
    /// The field (NaN: no value, left blank).
    pub field: &'a Field,
    /// Its bands.
    pub bands: &'a Bands,
    /// Label the contour lines with their level.
    pub labels: bool,
    /// The envelope (speed [rpm], max torque [N·m]): nothing is drawn beyond it.
    pub envelope: &'a [(f64, f64)],
    /// Mask the generating quadrant by the mirrored envelope too.
    pub generating: bool,
    /// Points drawn light and small over the bands (the map's points).
    pub points: &'a [(f64, f64)],
    /// A marked point and its label (the peak).
    pub marks: Vec<Mark>,
    /// Lines over the map (envelope, base speed), with their legend.
    pub overlays: &'a [Series],
    /// The measured points' outlines (hulls) for a model's map: washed out beyond them,
    /// where the model is extrapolated (empty: nothing washed).
    pub measured: &'a [Vec<(f64, f64)>],
}

/// The wash over a model's map beyond the measured points: the colours show through, paler.
pub const EXTRAPOLATED: RGBAColor = RGBAColor(255, 255, 255, 0.55);

/// A marked point: the measured peak (a ring, its label below) or the fitted one (a cross,
/// its label above).
#[derive(Debug, Clone)]
pub struct Mark {
    /// Where (speed [rpm], torque [N·m]).
    pub at: (f64, f64),
    /// Its label.
    pub text: String,
    /// A measured point (ring) rather than a model's (cross).
    pub measured: bool,
}

/// Contour lines' colour and the light points' colour.
const LINE: RGBColor = RGBColor(50, 50, 50);
const POINT: RGBColor = RGBColor(90, 90, 90);

/// An iso-line map with its band colour bar on the right.
pub fn iso_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    layer: &IsoLayer<'_>,
    bar_label: &str,
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let (plot, bar) = area.split_horizontally(w.saturating_sub(crate::charts::BAR_PX));
    iso_plot(&plot, axes, layer)?;
    band_bar(&bar, layer.bands, bar_label)
}

/// An iso-line map without its colour bar (maps that share one); the chart is returned to
/// draw more over the map.
pub fn iso_plot<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    layer: &IsoLayer<'_>,
) -> Result<crate::charts::Plane<'a, DB>, String> {
    let mut chart = cartesian(area, axes, 125)?;
    if layer.field.is_drawable() {
        let grid = ContourGrid::new(layer.field, &layer.bands.edges);
        for (outer, k, outlines) in grid.bands(&layer.bands.edges)? {
            let color = layer.bands.colors[k];
            chart.draw_series(std::iter::once(Polygon::new(outer, color.filled()))).map_err(err)?;
            // The band's own colour along its edges (not the grid's border) hides
            // anti-aliasing seams.
            chart
                .draw_series(outlines.into_iter().map(|ring| PathElement::new(ring, color.stroke_width(2))))
                .map_err(err)?;
        }
        // Each level's lines, traced once for drawing and labelling.
        let level_lines =
            layer.bands.levels().iter().map(|&level| grid.lines(level)).collect::<Result<Vec<_>, _>>()?;
        for line in level_lines.iter().flatten() {
            chart
                .draw_series(std::iter::once(PathElement::new(line.clone(), LINE.stroke_width(1))))
                .map_err(err)?;
        }
        paint_outside(&mut chart, axes, &layer.field.outlines, WHITE.filled())?;
        paint_outside(&mut chart, axes, layer.measured, EXTRAPOLATED.filled())?;
        // A model is drawn up to the envelope; measured data (bounded by their hull) where
        // they are, also a little above the envelope line (the points kept within its
        // tolerance).
        if layer.field.outlines.is_empty() {
            mask_beyond_envelope(&mut chart, axes, layer.envelope, layer.generating)?;
        }
        if layer.labels {
            label_levels(&mut chart, &grid, layer, &level_lines)?;
        }
    } else {
        mask_beyond_envelope(&mut chart, axes, layer.envelope, layer.generating)?;
    }
    chart
        .draw_series(layer.points.iter().map(|&p| Circle::new(p, 3, POINT.mix(0.55).filled())))
        .map_err(err)?;
    legend(&mut chart, layer.overlays, axes.legend)?;
    for mark in &layer.marks {
        // The label on the side with room: left of a point in the right 40 % of the plot.
        let px = chart.backend_coord(&mark.at);
        let plot_right = chart.plotting_area().get_pixel_range().0.end;
        let width = (0.5 * f64::from(LABEL) * mark.text.chars().count() as f64) as i32 + 14;
        let right_side = px.0 + width > plot_right;
        let (h, dx) = if right_side { (HPos::Right, -14) } else { (HPos::Left, 14) };
        let (v, dy) = if mark.measured { (VPos::Top, 10) } else { (VPos::Bottom, -10) };
        let font = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(h, v));
        let text = Text::new(mark.text.clone(), (dx, dy), font);
        if mark.measured {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(mark.at)
                        + Circle::new((0, 0), 11, WHITE.stroke_width(7))
                        + Circle::new((0, 0), 11, LIMIT.stroke_width(3))
                        + text,
                ))
                .map_err(err)?;
        } else {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(mark.at) + Cross::new((0, 0), 9, LIMIT.stroke_width(4)) + text,
                ))
                .map_err(err)?;
        }
    }
    Ok(chart)
}

/// The field prepared for marching squares: no-value points below every band, the grid
/// placed so that each value sits on its point.
struct ContourGrid {
    builder: ContourBuilder,
    values: Vec<f64>,
    /// Which grid points have a value.
    valid: Vec<bool>,
    /// Grid size and spacing: (nx, ny, x0, dx, y0, dy).
    shape: (usize, usize, f64, f64, f64, f64),
    /// The field's rectangle: (x_lo, x_hi, y_lo, y_hi).
    rect: (f64, f64, f64, f64),
}

type Ring = Vec<(f64, f64)>;

impl ContourGrid {
    fn new(field: &Field, edges: &[f64]) -> Self {
        let (nx, ny) = (field.speeds_rpm.len(), field.torques_nm.len());
        let (x0, dx) = (field.speeds_rpm[0], field.speeds_rpm[1] - field.speeds_rpm[0]);
        let (y0, dy) = (field.torques_nm[0], field.torques_nm[1] - field.torques_nm[0]);
        let span = (edges[edges.len() - 1] - edges[0]).abs().max(1.0);
        let none = edges[0] - 1e6 * span;
        // The crate puts value i at i + 0.5 of its grid: shift by half a step.
        let builder = ContourBuilder::new(nx, ny, true)
            .x_origin(x0 - dx / 2.0)
            .x_step(dx)
            .y_origin(y0 - dy / 2.0)
            .y_step(dy);
        let values = field.extended().into_iter().map(|v| if v.is_finite() { v } else { none }).collect();
        let valid = field.values.iter().map(|v| v.is_finite()).collect();
        let rect = (x0, field.speeds_rpm[nx - 1], y0, field.torques_nm[ny - 1]);
        Self { builder, values, valid, shape: (nx, ny, x0, dx, y0, dy), rect }
    }

    /// Whether `p` lies in a grid cell with a value at each corner.
    fn in_data(&self, p: (f64, f64)) -> bool {
        let (nx, ny, x0, dx, y0, dy) = self.shape;
        let i = (((p.0 - x0) / dx).floor().max(0.0) as usize).min(nx - 2);
        let j = (((p.1 - y0) / dy).floor().max(0.0) as usize).min(ny - 2);
        [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)].iter().all(|&(a, b)| self.valid[b * nx + a])
    }

    fn clamp(&self, x: f64, y: f64) -> (f64, f64) {
        let (x_lo, x_hi, y_lo, y_hi) = self.rect;
        (x.clamp(x_lo, x_hi), y.clamp(y_lo, y_hi))
    }

    /// The bands' polygons as (outer ring, band, outline), largest first. Painted in that
    /// order without their holes, each hole is painted over afterwards by the smaller
    /// polygons inside it — the bands partition the grid, and a polygon inside another's hole
    /// is smaller than it — so no polygon needs a hole (plotters draws one ring a polygon).
    fn bands(&self, edges: &[f64]) -> Result<Vec<(Ring, usize, Vec<Ring>)>, String> {
        // The top band includes its top value (the peak itself).
        let mut thresholds = edges.to_vec();
        let last = thresholds.len() - 1;
        thresholds[last] += 1e-9 * (edges[last] - edges[0]).abs().max(1e-9);
        let bands = self.builder.isobands(&self.values, &thresholds).map_err(err)?;
        let mut polygons: Vec<(f64, Ring, usize, Vec<Ring>)> = Vec::new();
        for (k, band) in bands.iter().enumerate() {
            for polygon in &band.geometry().0 {
                let outer: Ring = polygon.exterior().0.iter().map(|p| self.clamp(p.x, p.y)).collect();
                let outlines = std::iter::once(polygon.exterior())
                    .chain(polygon.interiors())
                    .flat_map(|ring| self.interior_runs(ring.0.iter().map(|p| self.clamp(p.x, p.y))))
                    .collect();
                polygons.push((signed_area(&outer).abs(), outer, k, outlines));
            }
        }
        polygons.sort_by(|a, b| b.0.total_cmp(&a.0));
        Ok(polygons.into_iter().map(|(_, outer, k, outlines)| (outer, k, outlines)).collect())
    }

    /// The contour lines at `level`, without the stretches along the grid's border (where
    /// the crate closes its rings).
    fn lines(&self, level: f64) -> Result<Vec<Ring>, String> {
        let lines = self.builder.lines(&self.values, &[level]).map_err(err)?;
        Ok(lines
            .iter()
            .flat_map(|l| l.geometry().0.iter())
            .flat_map(|line| self.interior_runs(line.0.iter().map(|p| self.clamp(p.x, p.y))))
            .collect())
    }

    /// The stretches of a path that leave the grid's border (a band's outline, a line).
    fn interior_runs(&self, path: impl Iterator<Item = (f64, f64)>) -> Vec<Ring> {
        let (x_lo, x_hi, y_lo, y_hi) = self.rect;
        let tol_x = 1e-9 * (x_hi - x_lo).abs().max(1.0);
        let tol_y = 1e-9 * (y_hi - y_lo).abs().max(1.0);
        let on_border = |p: (f64, f64)| {
            p.0 <= x_lo + tol_x || p.0 >= x_hi - tol_x || p.1 <= y_lo + tol_y || p.1 >= y_hi - tol_y
        };
        let mut out = Vec::new();
        let mut run: Ring = Vec::new();
        for p in path {
            if on_border(p) {
                if run.len() >= 2 {
                    out.push(std::mem::take(&mut run));
                }
                run.clear();
            } else {
                run.push(p);
            }
        }
        if run.len() >= 2 {
            out.push(run);
        }
        out
    }
}

fn signed_area(ring: &[(f64, f64)]) -> f64 {
    ring.iter().zip(ring.iter().cycle().skip(1)).map(|(a, b)| a.0 * b.1 - b.0 * a.1).sum::<f64>() / 2.0
}

/// Each level's value on its line, where the line runs well inside the envelope, away from
/// the labels already placed.
fn label_levels<DB: DrawingBackend>(
    chart: &mut crate::charts::Plane<'_, DB>,
    grid: &ContourGrid,
    layer: &IsoLayer<'_>,
    level_lines: &[Vec<Ring>],
) -> DrawResult {
    let (x_lo, x_hi, _, _) = grid.rect;
    let t_peak = layer.envelope.iter().map(|e| e.1).fold(0.0, f64::max);
    let inside = |sign: f64| {
        move |&(n, t): &(f64, f64)| {
            let limit = envelope_torque(layer.envelope, n);
            n > x_lo + 0.04 * (x_hi - x_lo)
                && n < x_hi - 0.04 * (x_hi - x_lo)
                && t.abs() < limit - 0.06 * t_peak
                && t * sign > 0.06 * t_peak
        }
    };
    let mut placed: Vec<(i32, i32)> = Vec::new();
    let font = (FAMILY, LABEL).into_font().color(&LINE).pos(Pos::new(HPos::Center, VPos::Center));
    let quadrants: &[f64] = if layer.generating { &[1.0, -1.0] } else { &[1.0] };
    let levels = layer.bands.levels();
    for (&sign, (&level, lines)) in
        quadrants.iter().flat_map(|s| std::iter::repeat(s).zip(levels.iter().zip(level_lines)))
    {
        let inside = inside(sign);
        let mut lines: Vec<&Ring> = lines.iter().collect();
        lines.sort_by_key(|l| std::cmp::Reverse(l.len()));
        let mut chosen = None;
        'lines: for line in &lines {
            let candidates: Vec<(f64, f64)> =
                line.iter().copied().filter(inside).filter(|&p| grid.in_data(p)).collect();
            let middle = candidates.len() / 2;
            let mut order: Vec<usize> = (0..candidates.len()).collect();
            order.sort_by_key(|&i| i.abs_diff(middle));
            for i in order {
                let px = chart.backend_coord(&candidates[i]);
                if placed.iter().all(|q| (q.0 - px.0).pow(2) + (q.1 - px.1).pow(2) >= 80 * 80) {
                    chosen = Some((candidates[i], px));
                    break 'lines;
                }
            }
        }
        if let Some((at, px)) = chosen {
            placed.push(px);
            let text = level_text(level);
            let half_w = (10.0 * text.chars().count() as f64).round() as i32 + 8;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at)
                        + Rectangle::new([(-half_w, -18), (half_w, 18)], WHITE.mix(0.85).filled())
                        + Text::new(text, (0, 0), font.clone()),
                ))
                .map_err(err)?;
        }
    }
    Ok(())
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
