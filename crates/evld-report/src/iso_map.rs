//! Iso-line maps over the torque–speed plane, as Motor-CAD, ADVISOR and MATLAB's `contourf`
//! draw them: filled bands between round levels and labelled contour lines (marching squares
//! by the `contour` crate), masked exactly to the motor's envelope, with a colour bar of the
//! bands that covers the data shown.

use crate::bands::{band_bar, level_text};
use crate::charts::{Axes, DrawResult, cartesian, err, legend};
use crate::field::Field;
pub use crate::iso_layer::{IsoLayer, Mark};
use crate::mask::{mask_beyond_envelope, paint_outside};
use crate::placement::{PxBox, legend_box, legend_corner, overlaps, place_marks};
use crate::style::{FAMILY, LABEL, LIMIT};
use contour::ContourBuilder;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The wash over a model's map beyond the measured points: the colours show through, paler.
pub const EXTRAPOLATED: RGBAColor = RGBAColor(255, 255, 255, 0.55);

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
    let (plot, bar) = area.split_horizontally(w.saturating_sub(crate::bands::bar_px(layer.bands)));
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
    let axes = &Axes { legend: legend_corner(&chart, layer, axes.legend), ..axes.clone() };
    if layer.field.is_drawable() {
        let grid = ContourGrid::new(layer.field, &layer.bands.edges);
        for (outer, k, outlines) in grid.bands(&layer.bands.edges)? {
            let color = layer.bands.colors[k];
            // Each band ends at the envelope: no filled vertex beyond it.
            let pieces = crate::clip::under_envelope(&outer, layer.envelope, layer.generating);
            chart
                .draw_series(pieces.into_iter().map(|piece| Polygon::new(piece, color.filled())))
                .map_err(err)?;
            // The band's own colour along its edges (not the grid's border) hides
            // anti-aliasing seams.
            let paths: Vec<_> = outlines
                .iter()
                .flat_map(|ring| crate::polyline::unspiked_paths(ring, 2, |p| chart.backend_coord(p)))
                .collect();
            chart
                .draw_series(paths.into_iter().map(|path| PathElement::new(path, color.stroke_width(2))))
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
        // Every field ends at the envelope: a model is certified under it, and measured
        // data bounded by the region they cover never paint above it (where a hull's chord
        // bridges the constant-power bend, nothing was measured).
        mask_beyond_envelope(&mut chart, axes, layer.envelope, layer.generating)?;
        if let Some(other) = layer.dashed.filter(|f| f.is_drawable()) {
            let other_grid = ContourGrid::new(other, &layer.bands.edges);
            for &level in layer.bands.levels() {
                for line in other_grid.lines(level)? {
                    for run in other_grid.runs_in_data(&line) {
                        chart
                            .draw_series(DashedLineSeries::new(run, 10, 7, LINE.stroke_width(2)))
                            .map_err(err)?;
                    }
                }
            }
        }
        // The points under the contour labels, which stay readable over them.
        draw_points(&mut chart, axes, layer.points)?;
        if layer.labels {
            // The contour labels keep clear of the marks and their labels, placed first.
            let mut avoid: Vec<PxBox> =
                place_marks(&chart, layer, axes).iter().flat_map(|m| [m.label, m.symbol]).collect();
            avoid.extend(legend_box(&chart.plotting_area().get_pixel_range(), layer.overlays, axes.legend));
            avoid.extend(layer.dots.iter().map(|&(at, r)| {
                let px = chart.backend_coord(&at);
                (px.0 - r, px.1 - r, px.0 + r, px.1 + r)
            }));
            label_levels(&mut chart, &grid, layer, &level_lines, &avoid)?;
        }
    } else {
        mask_beyond_envelope(&mut chart, axes, layer.envelope, layer.generating)?;
        draw_points(&mut chart, axes, layer.points)?;
    }
    chart
        .draw_series(layer.dots.iter().map(|&(at, radius)| {
            EmptyElement::at(at)
                + Circle::new((0, 0), radius, DOT.filled())
                + Circle::new((0, 0), radius, WHITE.stroke_width(1))
        }))
        .map_err(err)?;
    legend(&mut chart, layer.overlays, axes.legend)?;
    for (mark, at) in layer.marks.iter().zip(place_marks(&chart, layer, axes)) {
        let font = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(at.h, at.v));
        // A pale backing, as the contour labels have, so the text reads over lines and bands.
        let px = chart.backend_coord(&mark.at);
        // The backing as wide as the text looks (0.52 em a character), from its anchored side.
        let visual = (at.label.2 - at.label.0) * 52 / 60;
        let (x0, x1) = if matches!(at.h, HPos::Right) {
            (at.label.2 - visual, at.label.2)
        } else {
            (at.label.0, at.label.0 + visual)
        };
        let backing = Rectangle::new(
            [(x0 - px.0 - 4, at.label.1 - px.1), (x1 - px.0 + 4, at.label.3 - px.1)],
            WHITE.mix(0.75).filled(),
        );
        let text = Text::new(mark.text.clone(), (at.dx, at.dy), font);
        if mark.measured {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(mark.at)
                        + backing
                        + Circle::new((0, 0), 11, WHITE.stroke_width(7))
                        + Circle::new((0, 0), 11, LIMIT.stroke_width(3))
                        + text,
                ))
                .map_err(err)?;
        } else {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(mark.at) + backing + Cross::new((0, 0), 9, LIMIT.stroke_width(4)) + text,
                ))
                .map_err(err)?;
        }
    }
    Ok(chart)
}

/// The dots' colour (a simulation's time spent).
pub(crate) const DOT: RGBColor = RGBColor(80, 80, 80);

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

    /// The stretches of `line` over cells with data (a line traced on the extended grid,
    /// cut back to where the field has values).
    fn runs_in_data(&self, line: &[(f64, f64)]) -> Vec<Ring> {
        let mut out = Vec::new();
        let mut run: Ring = Vec::new();
        for &p in line {
            if self.in_data(p) {
                run.push(p);
            } else if run.len() >= 2 {
                out.push(std::mem::take(&mut run));
            } else {
                run.clear();
            }
        }
        if run.len() >= 2 {
            out.push(run);
        }
        out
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

/// The map's points as grey dots; dense points as a sprinkle (one a 12 px cell,
/// [`crate::thin::thinned`]), which shows where they are without greying the bands under them.
fn draw_points<DB: DrawingBackend>(
    chart: &mut crate::charts::Plane<'_, DB>,
    axes: &Axes,
    points: &[(f64, f64)],
) -> DrawResult {
    let drawn = crate::thin::thinned(points, |&p| p, (axes.x, axes.y), 6, |k, _| k as f64);
    chart.draw_series(drawn.into_iter().map(|p| Circle::new(p, 3, POINT.mix(0.55).filled()))).map_err(err)?;
    Ok(())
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
    avoid: &[PxBox],
) -> DrawResult {
    let (x_lo, x_hi, _, _) = grid.rect;
    let t_peak = layer.envelope.iter().map(|e| e.1).fold(0.0, f64::max);
    let drawn = crate::envelope::DrawnEnvelope::new(layer.envelope);
    // A label's point: away from the frame's sides, 6 % of the peak torque under the envelope
    // and above the axis.
    let inside = |sign: f64| {
        let drawn = &drawn;
        move |&(n, t): &(f64, f64)| {
            n > x_lo + 0.04 * (x_hi - x_lo)
                && n < x_hi - 0.04 * (x_hi - x_lo)
                && drawn.contains(n, t.abs() + 0.06 * t_peak)
                && t * sign > 0.06 * t_peak
        }
    };
    // The labels placed: their centres, 80 px apart at least, and their backings, never
    // overlapping (a wide label, `-0.004`, is wider than 80 px).
    let mut placed: Vec<((i32, i32), PxBox)> = Vec::new();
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
                let half_w = (10.0 * level_text(level).chars().count() as f64).round() as i32 + 8;
                let label = (px.0 - half_w, px.1 - 18, px.0 + half_w, px.1 + 18);
                if placed.iter().all(|(q, b)| {
                    (q.0 - px.0).pow(2) + (q.1 - px.1).pow(2) >= 80 * 80 && !overlaps(label, *b, 4)
                }) && avoid.iter().all(|&b| !overlaps(label, b, 4))
                {
                    chosen = Some((candidates[i], px, label));
                    break 'lines;
                }
            }
        }
        if let Some((at, px, label)) = chosen {
            placed.push((px, label));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bands::Bands;
    use crate::charts::LegendAt;
    use crate::field::Field;

    /// A field-weakening machine: 200 N·m to 3000 rpm, then 600 kN·m·rpm/n, to 9000 rpm.
    fn envelope_nm(n: f64) -> f64 {
        if n <= 3000.0 { 200.0 } else { 200.0 * 3000.0 / n }
    }

    #[test]
    fn a_measured_map_paints_nothing_above_the_envelope() {
        crate::style::ensure_font();
        let envelope: Vec<(f64, f64)> =
            (0..=18).map(|k| f64::from(k) * 500.0).map(|n| (n, envelope_nm(n))).collect();
        // Speed lines every 1000 rpm, five torques each up to the envelope.
        let mut points = Vec::new();
        for k in 1..=9 {
            let n = 1000.0 * f64::from(k);
            for j in 1..=5 {
                let t = envelope_nm(n) * f64::from(j) / 5.0;
                points.push((n, t, 85.0 + 0.001 * n + 0.02 * t));
            }
        }
        let grid = Field {
            speeds_rpm: (0..=190).map(|i| f64::from(i) * 50.0).collect(),
            torques_nm: (0..=110).map(|j| f64::from(j) * 2.0).collect(),
            values: vec![0.0; 191 * 111],
            outlines: Vec::new(),
        };
        // Covered up to the hull's chord from (3000, 200) to (9000, 66.7), above the envelope.
        let hull = crate::field::Outline {
            upper: vec![(1000.0, 200.0), (3000.0, 200.0), (9000.0, envelope_nm(9000.0))],
            lower: vec![(1000.0, 40.0), (3000.0, 40.0), (9000.0, envelope_nm(9000.0) / 5.0)],
        };
        let (xy, values): (Vec<(f64, f64)>, Vec<f64>) = points.iter().map(|&(x, y, v)| ((x, y), v)).unzip();
        let measured = grid.triangulated_each(&xy, &[&values], &[hull]).remove(0);
        let bands = Bands::efficiency(85.0, 98.0);
        let axes = Axes {
            title: "measured".into(),
            x_label: "speed [rpm]".into(),
            y_label: "torque [N·m]".into(),
            x: (0.0, 9500.0),
            y: (0.0, 220.0),
            legend: LegendAt::UpperRight,
            y_counts: false,
        };
        let layer = IsoLayer {
            field: &measured,
            bands: &bands,
            labels: false,
            envelope: &envelope,
            generating: false,
            points: &[],
            marks: Vec::new(),
            overlays: &[],
            measured: &[],
            dashed: None,
            dots: &[],
        };
        let (w, h) = (900_u32, 600_u32);
        let mut rgb = vec![255_u8; (w * h * 3) as usize];
        let mut probes = Vec::new();
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            let chart = iso_plot(&root, &axes, &layer).unwrap();
            // Above the envelope in the bend, under the chord of the points' hull from
            // (3000, 200) to (9000, 66.7), and under it, in the data.
            for n in [4500.0, 5500.0, 6500.0, 7500.0, 8500.0] {
                let chord = 200.0 + (n - 3000.0) * (66.67 - 200.0) / 6000.0;
                let above = 0.5 * (envelope_nm(n) + chord);
                probes.push((chart.backend_coord(&(n, above)), true, n, above));
                probes.push((
                    chart.backend_coord(&(n, 0.7 * envelope_nm(n))),
                    false,
                    n,
                    0.7 * envelope_nm(n),
                ));
            }
            root.present().unwrap();
        }
        for ((x, y), blank, n, t) in probes {
            let k = 3 * (y as usize * w as usize + x as usize);
            let pixel = (rgb[k], rgb[k + 1], rgb[k + 2]);
            let white = pixel == (255, 255, 255) || pixel == (255, 255, 254);
            assert_eq!(white, blank, "({n} rpm, {t:.1} N·m) at ({x}, {y}) px is {pixel:?}");
        }
    }
}
