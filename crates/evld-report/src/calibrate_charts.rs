//! The calibrate report's x–y charts: the parity of SEM and fitted losses, and the line
//! cuts (efficiency against torque at a few measured speeds, the map's points over the fitted
//! model's curve), as a motor engineer checks a fit first.

use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, line_chart, padded};
use crate::style::{GREY, LIMIT, SERIES};
use evld_sim::units::rpm_to_radps;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One speed's cut through the map: the measured points there and the fitted curve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineCut {
    /// The speed [rpm] (a measured speed line's, or the middle of a band of scattered points).
    pub speed_rpm: f64,
    /// The map's points at that speed: (torque [N·m], efficiency [%]).
    pub measured: Vec<(f64, f64)>,
    /// The fitted model along the speed, from the lowest measured torque to the envelope:
    /// (torque [N·m], efficiency [%]).
    pub fitted: Vec<(f64, f64)>,
}

/// The line cuts' caption.
pub const LINE_CUTS_CAPTION: &str = "Efficiency against torque at a few measured speeds (motoring): the map's points (dots) and the fitted model along the same speed from the lowest torque measured there to the envelope (line), one colour a speed — where a fit bends away from its points shows here first. A map of scattered points (each its own speed) is cut at bands of ±2 % of the top speed around each speed.";

/// The parity plot of `points` ((SEM loss [W], fitted loss [W], region index)), a series per
/// region labelled by `region_labels`, titled `title`.
pub(crate) fn parity<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: String,
    points: &[(f64, f64, usize)],
    region_labels: &[String],
) -> DrawResult {
    let (lo, hi) = padded(points.iter().flat_map(|p| [p.0, p.1]));
    let axes = parity_axes(title, (lo, hi));
    let band = |f: f64| crate::charts::ratio_line(f, (lo, hi));
    let mut series = vec![
        Series {
            label: "y = x".into(),
            points: vec![(lo, lo), (hi, hi)],
            color: LIMIT,
            style: SeriesStyle::Dashed,
        },
        Series { label: "±5 %".into(), points: band(1.05), color: GREY, style: SeriesStyle::Dashed },
        Series { label: String::new(), points: band(0.95), color: GREY, style: SeriesStyle::Dashed },
    ];
    // A series per region, labelled with its RMSE and R².
    let radius = crate::charts::marker_radius(points.len());
    // The points farthest from the diagonal are the ones a dense plot must not hide.
    let points =
        crate::thin::thinned(points, |p| (p.0, p.1), (axes.x, axes.y), radius, |_, p| (p.1 - p.0).abs());
    let regions = region_labels.len().max(1);
    for k in 0..regions {
        series.push(Series {
            label: region_labels.get(k).cloned().unwrap_or_else(|| "map points".to_owned()),
            points: points.iter().filter(|p| p.2 == k || regions == 1).map(|p| (p.0, p.1)).collect(),
            color: SERIES[k % SERIES.len()],
            style: SeriesStyle::Points(radius),
        });
    }
    line_chart(root, &axes, &series)
}

/// The parity plot's frame: SEM against fitted loss, both over `range` [W].
fn parity_axes(title: String, range: (f64, f64)) -> Axes {
    Axes {
        title,
        x_label: "SEM loss from the map [W]".into(),
        y_label: "fitted loss [W]".into(),
        x: range,
        y: range,
        legend: LegendAt::UpperLeft,
        y_counts: false,
    }
}

/// The line cuts `cuts`: each speed's points and fitted curve, one colour a speed, titled
/// `title`.
pub(crate) fn line_cuts<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: String,
    cuts: &[LineCut],
) -> DrawResult {
    let all = || cuts.iter().flat_map(|c| c.measured.iter().chain(&c.fitted));
    let x = padded(all().map(|p| p.0).chain(std::iter::once(0.0)));
    let y = padded(all().map(|p| p.1));
    let x = (0.0_f64.max(x.0), x.1);
    // The legend in the corner whose box (a third of the width, a third of the height: one
    // entry a speed) covers the fewest points and curve samples.
    let covered = |left: bool, low: bool| {
        all()
            .filter(|p| {
                let (u, v) = ((p.0 - x.0) / (x.1 - x.0), (p.1 - y.0) / (y.1 - y.0));
                (if left { u <= 0.34 } else { u >= 0.66 }) && (if low { v <= 0.34 } else { v >= 0.66 })
            })
            .count()
    };
    let legend = [
        (LegendAt::LowerRight, false, true),
        (LegendAt::UpperLeft, true, false),
        (LegendAt::UpperRight, false, false),
        (LegendAt::LowerLeft, true, true),
    ]
    .into_iter()
    .min_by_key(|&(_, left, low)| covered(left, low))
    .map_or(LegendAt::LowerRight, |c| c.0);
    let axes = Axes {
        title,
        x_label: "torque [N·m]".into(),
        y_label: "efficiency [%]".into(),
        x,
        y,
        legend,
        y_counts: false,
    };
    let radius = crate::charts::marker_radius(cuts.iter().map(|c| c.measured.len()).sum());
    let mut series = Vec::new();
    for (k, cut) in cuts.iter().enumerate() {
        let color = SERIES[k % SERIES.len()];
        series.push(Series {
            label: format!("{:.0} rpm", cut.speed_rpm),
            points: cut.fitted.clone(),
            color,
            style: SeriesStyle::Line(3),
        });
        series.push(Series {
            label: String::new(),
            points: crate::thin::thinned(
                &cut.measured,
                |&p| p,
                (axes.x, axes.y),
                radius + 1,
                |k, _| k as f64,
            ),
            color,
            style: SeriesStyle::Points(radius + 1),
        });
    }
    if series.is_empty() {
        series.push(Series {
            label: "no motoring points".into(),
            points: Vec::new(),
            color: LIMIT,
            style: SeriesStyle::Dashed,
        });
    }
    line_chart(root, &axes, &series)
}

/// Iso-power lines T = P/ω under `envelope` (speed [rpm], max torque [N·m]) at round powers
/// (a round step near a fifth of the envelope's peak power), one legend entry for all, in
/// the generating quadrant too when `generating`.
pub(crate) fn iso_power_lines(envelope: &[(f64, f64)], generating: bool) -> Vec<Series> {
    let drawn = crate::envelope::DrawnEnvelope::new(envelope);
    let peak_w = envelope.iter().map(|&(n, t)| rpm_to_radps(n) * t).fold(0.0, f64::max);
    let top = envelope.last().map_or(0.0, |e| e.0);
    if !(peak_w > 0.0 && top > 0.0) {
        return Vec::new();
    }
    // 1, 2, 2.5 or 5 × 10^k, near a fifth of the peak.
    let rough = peak_w / 5.0;
    let decade = 10f64.powf(rough.log10().floor());
    let step =
        [1.0, 2.0, 2.5, 5.0, 10.0].into_iter().map(|m| m * decade).find(|s| *s >= rough).unwrap_or(rough);
    let kw = |w: f64| {
        let k = w / 1000.0;
        if (k - k.round()).abs() < 1e-9 { format!("{k:.0}") } else { format!("{k}") }
    };
    let mut out = Vec::new();
    let mut level = step;
    while level < 0.98 * peak_w {
        let line: Vec<(f64, f64)> = (1..=200)
            .map(|i| top * f64::from(i) / 200.0)
            .map(|n| (n, level / rpm_to_radps(n)))
            .filter(|&(n, t)| drawn.contains(n, t))
            .collect();
        for sign in if generating { [1.0, -1.0].as_slice() } else { [1.0].as_slice() } {
            out.push(Series {
                label: if out.is_empty() {
                    format!("iso-power, every {} kW", kw(step))
                } else {
                    String::new()
                },
                points: line.iter().map(|&(n, t)| (n, sign * t)).collect(),
                color: GREY,
                style: SeriesStyle::Line(1),
            });
        }
        level += step;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ±5 % lines as drawn: the ends of each, read from the SVG's pixels back into the
    /// plot's data, lie on y = 1.05·x and y = 0.95·x within 1 px, and inside the frame
    /// (issue 37: drawn to (hi, 1.05·hi), the +5 % line's end was clamped onto the frame's
    /// corner, on y = x: 20 px off here). The SVG writes whole pixels (plotters floors).
    #[test]
    fn the_five_percent_lines_end_on_their_ratios_in_the_svg() {
        crate::style::ensure_font();
        let points: Vec<(f64, f64, usize)> = (1..=40)
            .map(|i| (50.0 * f64::from(i), 50.0 * f64::from(i) * (1.0 + 0.001 * f64::from(i % 7)), 0))
            .collect();
        let (w, h) = (1600, 1000);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            parity(&root, "parity".into(), &points, &[]).unwrap();
            root.present().unwrap();
        }
        // The same frame on a second backend: the plotting area's pixels.
        let (lo, hi) = padded(points.iter().flat_map(|p| [p.0, p.1]));
        let axes = parity_axes("parity".into(), (lo, hi));
        let mut other = String::new();
        let root = SVGBackend::with_string(&mut other, (w, h)).into_drawing_area();
        let chart = crate::charts::cartesian(&root, &axes, 130).unwrap();
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let (x0, x1) = (f64::from(xs.start), f64::from(xs.end - 1));
        let (y_bottom, y_top) = (f64::from(ys.end - 1), f64::from(ys.start));
        // Pixels back to data, and data's y to pixels (plotters maps linearly, then floors).
        let data_x = |px: f64| lo + (px - x0) / (x1 - x0) * (hi - lo);
        let px_y = |y: f64| y_bottom + (y - lo) / (hi - lo) * (y_top - y_bottom);
        let mut ends: Vec<Vec<(f64, f64)>> = vec![Vec::new(), Vec::new()];
        for element in
            svg.split('<').filter(|e| e.starts_with("polyline") && e.contains("stroke=\"#8C8C8C\""))
        {
            let list = element.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
            for xy in list.split_whitespace() {
                let (x, y) = xy.split_once(',').unwrap();
                let p: (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
                // Above the diagonal (smaller y in pixels than y = x there): the +5 % line.
                let upper = p.1 < px_y(data_x(p.0));
                ends[usize::from(!upper)].push(p);
            }
        }
        for (line, k) in ends.iter().zip([1.05, 0.95]) {
            assert!(line.len() > 10, "{k}: {} dash points", line.len());
            let first = line.iter().copied().fold((f64::INFINITY, 0.0), |a, p| if p.0 < a.0 { p } else { a });
            let last =
                line.iter().copied().fold((f64::NEG_INFINITY, 0.0), |a, p| if p.0 > a.0 { p } else { a });
            for p in [first, last] {
                let off = (p.1 - px_y(k * data_x(p.0))).abs();
                assert!(off <= 1.0, "y = {k}·x: its end at {p:?} px is {off:.2} px off the line");
                assert!(
                    p.0 >= x0 - 0.5 && p.0 <= x1 + 0.5 && p.1 >= y_top - 0.5 && p.1 <= y_bottom + 0.5,
                    "{p:?}"
                );
            }
        }
    }
}
