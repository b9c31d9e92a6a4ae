//! A line as drawn: reduced to its extremes in each pixel column, and, wider than a pixel,
//! cut where plotters would draw a spike at its turns.
//!
//! plotters draws a line wider than a pixel as one polygon whose corners are where the
//! offset edges of neighbouring segments meet (`polygonize` in plotters-backend 0.3). It
//! bevels the outer corner of a sharp turn, but not the inner one, which lies
//! `d / sin(θ/2)` from the vertex (`d` half the width, `θ` the angle between the two
//! segments): at a turn of a few degrees, tens of widths away, beyond both segments. A line
//! that zigzags (a long run's force, reduced to each pixel column's extremes) grows spikes
//! over the chart's title and axes. The line is cut at every turn sharper than the one
//! where plotters starts to bevel, and its runs drawn one by one: a cut ends both runs square
//! at the vertex.

/// Columns a long line is reduced to for drawing (about one a pixel of a 1600 px figure).
pub(crate) const DRAWN_COLUMNS: usize = 1600;

/// A line of many points reduced for drawing only: in each of `columns` equal slices of its
/// x range, the first, lowest, highest and last point in their order, so that every peak and
/// trough stays (a line of at most 4·`columns` points is drawn as it is).
pub(crate) fn decimated(points: &[(f64, f64)], columns: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * columns {
        return points.to_vec();
    }
    let (x0, x1) =
        points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let width = (x1 - x0) / columns as f64;
    let column = |x: f64| if width > 0.0 { (((x - x0) / width) as usize).min(columns - 1) } else { 0 };
    let mut out = Vec::with_capacity(4 * columns);
    let mut start = 0;
    while start < points.len() {
        let c = column(points[start].0);
        let mut end = start + 1;
        while end < points.len() && column(points[end].0) == c {
            end += 1;
        }
        let slice = &points[start..end];
        let (lo, hi) = (0..slice.len()).fold((0, 0), |(lo, hi), i| {
            (if slice[i].1 < slice[lo].1 { i } else { lo }, if slice[i].1 > slice[hi].1 { i } else { hi })
        });
        let mut keep = vec![0, lo, hi, slice.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| slice[i]));
        start = end;
    }
    out
}

/// cos θ of the widest turn cut: plotters bevels an outer corner farther than `4·d` from its
/// vertex, that is where sin(θ/2) < 1/4; cos θ = 1 − 2·(1/4)² = 0.875 (θ ≈ 29°).
const COS_SHARPEST_KEPT: f64 = 0.875;

/// The paths a line through `points`, `width_px` wide, is drawn in: one, or several cut at
/// its sharp turns ([`unspiked_runs`] of its vertices as `pixel` maps them, a chart's
/// `backend_coord`).
pub(crate) fn unspiked_paths(
    points: &[(f64, f64)],
    width_px: u32,
    pixel: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<Vec<(f64, f64)>> {
    let pixels: Vec<(i32, i32)> = points.iter().map(pixel).collect();
    unspiked_runs(&pixels, width_px).into_iter().map(|r| points[r].to_vec()).collect()
}

/// The runs (index ranges into `pixels`, neighbours sharing their cut vertex) a thick line
/// through `pixels` (its vertices as drawn, in the backend's pixels) is drawn in, cut at
/// each turn sharper than [`COS_SHARPEST_KEPT`]'s. Repeated pixels are passed over, as
/// plotters does. One run for a line of fewer than three vertices, or `width_px` at most 1
/// (drawn as plain segments, with no corners).
pub(crate) fn unspiked_runs(pixels: &[(i32, i32)], width_px: u32) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    if width_px <= 1 {
        runs.push(0..pixels.len());
        return runs;
    }
    let mut start = 0;
    // The last two distinct vertices before the one looked at: (before, vertex).
    let mut before: Option<usize> = None;
    let mut vertex: Option<usize> = None;
    for (k, &p) in pixels.iter().enumerate() {
        if vertex.is_some_and(|v| pixels[v] == p) {
            continue;
        }
        if let (Some(b), Some(v)) = (before, vertex)
            && v > start
            && sharp(pixels[b], pixels[v], p)
        {
            runs.push(start..v + 1);
            start = v;
        }
        before = vertex;
        vertex = Some(k);
    }
    runs.push(start..pixels.len());
    runs
}

/// The turn at `vertex` from `before` to `after` is sharper than plotters draws cleanly.
fn sharp(before: (i32, i32), vertex: (i32, i32), after: (i32, i32)) -> bool {
    let a = (f64::from(before.0 - vertex.0), f64::from(before.1 - vertex.1));
    let b = (f64::from(after.0 - vertex.0), f64::from(after.1 - vertex.1));
    let norms = (a.0.hypot(a.1)) * (b.0.hypot(b.1));
    norms > 0.0 && (a.0 * b.0 + a.1 * b.1) > COS_SHARPEST_KEPT * norms
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::charts::{Axes, LegendAt, Series, SeriesStyle, cartesian, legend};
    use plotters::prelude::*;

    #[test]
    fn decimation_keeps_every_peak_and_both_ends() {
        let points: Vec<(f64, f64)> = (0..100_000).map(|i| (f64::from(i), f64::from(i % 97))).collect();
        let mut spiky = points.clone();
        spiky[54_321].1 = 1e6;
        spiky[12_345].1 = -1e6;
        let d = decimated(&spiky, 1600);
        assert!(d.len() <= 4 * 1600, "{}", d.len());
        assert!(d.contains(&(54_321.0, 1e6)) && d.contains(&(12_345.0, -1e6)));
        assert_eq!((d[0], d[d.len() - 1]), (spiky[0], spiky[spiky.len() - 1]));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "in order");
        assert_eq!(decimated(&points[..100], 1600), points[..100].to_vec());
    }

    #[test]
    fn a_line_is_cut_at_its_sharp_turns_only() {
        // A right angle and a gentle bend: one run.
        assert_eq!(unspiked_runs(&[(0, 0), (10, 0), (10, 10), (20, 12)], 3), vec![0..4]);
        // A zigzag of 10 px wide teeth 100 px tall: cut at every tooth.
        let zigzag = [(0, 0), (10, 100), (20, 0), (30, 100)];
        assert_eq!(unspiked_runs(&zigzag, 3), vec![0..2, 1..3, 2..4]);
        // A repeated vertex is passed over, the cut still made at the turn.
        assert_eq!(unspiked_runs(&[(0, 0), (10, 100), (10, 100), (20, 0)], 3), vec![0..2, 1..4]);
        // A turn straight back on itself.
        assert_eq!(unspiked_runs(&[(0, 0), (0, 50), (0, 10)], 3), vec![0..2, 1..3]);
        assert_eq!(unspiked_runs(&[(0, 0), (5, 5)], 3), vec![0..2]);
        assert_eq!(unspiked_runs(&[], 3), vec![0..0]);
        // A line a pixel wide has no corners to spike.
        assert_eq!(unspiked_runs(&zigzag, 1), vec![0..4]);
    }

    /// A 3 px line zigzagging between two values a pixel column apart (a 300 000-step run's
    /// force): nothing of its colour above the highest value or below the lowest beyond its
    /// width. Uncut, plotters drew spikes over the title and the time axis.
    #[test]
    fn a_zigzag_stays_within_its_values() {
        crate::style::ensure_font();
        let colour = RGBColor(0, 114, 178);
        let points: Vec<(f64, f64)> = (0..3000)
            .map(|i| (f64::from(i), if i % 2 == 0 { 0.0 } else { 1.0 + 0.3 * f64::from(i % 7) }))
            .collect();
        let axes = Axes {
            title: "zigzag".into(),
            x_label: "time [s]".into(),
            y_label: "force [N]".into(),
            x: (0.0, 3000.0),
            y: (-1.0, 4.0),
            legend: LegendAt::UpperRight,
            y_counts: false,
        };
        let series = [Series { label: String::new(), points, color: colour, style: SeriesStyle::Line(3) }];
        let (w, h) = (800_u32, 500_u32);
        let mut pixels = vec![255_u8; (w * h * 3) as usize];
        let (top, bottom) = {
            let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let mut chart = cartesian(&root, &axes, 130).unwrap();
            legend(&mut chart, &series, axes.legend).unwrap();
            let top = chart.backend_coord(&(0.0, 2.8)).1;
            let bottom = chart.backend_coord(&(0.0, 0.0)).1;
            root.present().unwrap();
            (top, bottom)
        };
        let stray: Vec<(u32, u32)> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = ((y * w + x) * 3) as usize;
                let y = i32::try_from(y).unwrap();
                pixels[i..i + 3] == [colour.0, colour.1, colour.2] && (y < top - 3 || y > bottom + 3)
            })
            .collect();
        assert!(
            stray.is_empty(),
            "{} pixels of the line beyond its values, first {:?}",
            stray.len(),
            stray.first()
        );
    }
}
