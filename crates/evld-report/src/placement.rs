//! Where an iso-line map's texts go, as boxes in pixels that must not overlap: the peak
//! marks' labels (placed first), the legend's corner (the one covering the fewest drawn
//! things) and the legend's box as plotters lays it out.

use crate::charts::{Axes, LegendAt, Series};
use crate::iso_layer::IsoLayer;
use crate::style::LABEL;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// `at`, or for [`LegendAt::Auto`] the corner whose legend box (as [`legend_box`] lays it
/// out) covers the fewest drawn things: dots, points, and the overlays' points and lines
/// (sampled along them); upper right on a tie.
pub(crate) fn legend_corner<DB: DrawingBackend>(
    chart: &crate::charts::Plane<'_, DB>,
    layer: &IsoLayer<'_>,
    at: LegendAt,
) -> LegendAt {
    if at != LegendAt::Auto {
        return at;
    }
    let plot = chart.plotting_area().get_pixel_range();
    let drawn: Vec<(i32, i32)> = layer
        .dots
        .iter()
        .map(|d| d.0)
        .chain(layer.points.iter().copied())
        .chain(layer.overlays.iter().flat_map(|s| match s.style {
            crate::charts::SeriesStyle::Points(_) => s.points.clone(),
            _ => crate::charts::along(&s.points),
        }))
        .map(|p| chart.backend_coord(&p))
        .collect();
    let corners = [LegendAt::UpperRight, LegendAt::UpperLeft, LegendAt::LowerRight, LegendAt::LowerLeft];
    let covered = |corner: LegendAt| {
        legend_box(&plot, layer.overlays, corner).map_or(0, |b| {
            drawn.iter().filter(|p| p.0 >= b.0 && p.0 <= b.2 && p.1 >= b.1 && p.1 <= b.3).count()
        })
    };
    corners
        .into_iter()
        .enumerate()
        .min_by_key(|&(k, c)| (covered(c), k))
        .map_or(LegendAt::UpperRight, |(_, c)| c)
}

/// A box in pixels: (left, top, right, bottom).
pub(crate) type PxBox = (i32, i32, i32, i32);

/// Whether two boxes overlap, or come within `margin` px of each other.
pub(crate) fn overlaps(a: PxBox, b: PxBox, margin: i32) -> bool {
    a.0 < b.2 + margin && b.0 < a.2 + margin && a.1 < b.3 + margin && b.1 < a.3 + margin
}

/// Where a mark's label goes: its anchor and offset, its box and its symbol's.
#[derive(Clone, Copy)]
pub(crate) struct MarkPlacement {
    pub h: HPos,
    pub dx: i32,
    pub v: VPos,
    pub dy: i32,
    pub label: PxBox,
    pub symbol: PxBox,
}

/// Each mark's label placed, in order: on its preferred side (left or right as it asks and
/// the plot allows; below a measured mark, above a fitted one), else the first of the other
/// three corners, then the same a label's height or two further out, whose box stays in the
/// plot and clear of the legend and of the marks placed before it (two peaks close together
/// never write over each other).
pub(crate) fn place_marks<DB: DrawingBackend>(
    chart: &crate::charts::Plane<'_, DB>,
    layer: &IsoLayer<'_>,
    axes: &Axes,
) -> Vec<MarkPlacement> {
    let plot = chart.plotting_area().get_pixel_range();
    let legend = legend_box(&plot, layer.overlays, axes.legend);
    let mut placed: Vec<MarkPlacement> = Vec::new();
    for mark in &layer.marks {
        let px = chart.backend_coord(&mark.at);
        // A generous advance (DejaVu's digits are 0.636 em) so that near misses count as hits.
        let width = (0.6 * f64::from(LABEL) * mark.text.chars().count() as f64).round() as i32;
        let height = (1.2 * f64::from(LABEL)).round() as i32;
        let left_first =
            if mark.label_left { px.0 - width - 14 >= plot.0.start } else { px.0 + width + 14 > plot.0.end };
        let symbol = (px.0 - 14, px.1 - 14, px.0 + 14, px.1 + 14);
        // `row` 0 beside the mark, 1 and 2 a label's height further away.
        let at = |left: bool, below: bool, row: i32| {
            let (h, dx) = if left { (HPos::Right, -14) } else { (HPos::Left, 14) };
            let shift = 10 + row * (height + 4);
            let (v, dy) = if below { (VPos::Top, shift) } else { (VPos::Bottom, -shift) };
            let x0 = if left { px.0 + dx - width } else { px.0 + dx };
            let y0 = if below { px.1 + dy } else { px.1 + dy - height };
            MarkPlacement { h, dx, v, dy, label: (x0, y0, x0 + width, y0 + height), symbol }
        };
        let below_first = mark.measured;
        let candidates: Vec<MarkPlacement> = (0..3)
            .flat_map(|row| {
                [
                    at(left_first, below_first, row),
                    at(left_first, !below_first, row),
                    at(!left_first, below_first, row),
                    at(!left_first, !below_first, row),
                ]
            })
            .collect();
        let fits = |c: &MarkPlacement| {
            c.label.0 >= plot.0.start
                && c.label.2 <= plot.0.end
                && c.label.1 >= plot.1.start
                && c.label.3 <= plot.1.end
                && placed.iter().all(|p| !overlaps(c.label, p.label, 4) && !overlaps(c.label, p.symbol, 2))
                && legend.is_none_or(|l| !overlaps(c.label, l, 4))
                && placed.iter().all(|p| !overlaps(p.label, c.symbol, 2))
        };
        placed.push(candidates.iter().copied().find(fits).unwrap_or(candidates[0]));
    }
    placed
}

/// Where the legend of `overlays` sits in `plot` at `at` [px], estimated as plotters lays
/// it out (an entry a labelled series: its sample, then its text); `None` without one.
pub(crate) fn legend_box(
    plot: &(std::ops::Range<i32>, std::ops::Range<i32>),
    overlays: &[Series],
    at: LegendAt,
) -> Option<PxBox> {
    let labels: Vec<&str> = overlays.iter().map(|s| s.label.as_str()).filter(|l| !l.is_empty()).collect();
    let longest = labels.iter().map(|l| l.chars().count()).max()?;
    let width = 50 + (0.55 * f64::from(LABEL) * longest as f64).round() as i32;
    let height =
        12 + i32::try_from(labels.len()).unwrap_or(i32::MAX / 64) * (f64::from(LABEL) * 1.35).round() as i32;
    let (left, top) = match at {
        LegendAt::UpperLeft => (true, true),
        LegendAt::LowerLeft => (true, false),
        LegendAt::LowerRight => (false, false),
        _ => (false, true),
    };
    let x0 = if left { plot.0.start + 5 } else { plot.0.end - 5 - width };
    let y0 = if top { plot.1.start + 5 } else { plot.1.end - 5 - height };
    Some((x0, y0, x0 + width, y0 + height))
}
