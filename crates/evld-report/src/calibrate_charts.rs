//! The calibrate report's x–y charts: the parity of SEM and fitted losses, and the line
//! cuts (efficiency against torque at a few measured speeds, the map's points over the fitted
//! model's curve), as a motor engineer checks a fit first.

use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, line_chart, padded};
use crate::style::{GREY, LIMIT, SERIES};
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
    let axes = Axes {
        title,
        x_label: "SEM loss from the map [W]".into(),
        y_label: "fitted loss [W]".into(),
        x: (lo, hi),
        y: (lo, hi),
        legend: LegendAt::UpperLeft,
        y_counts: false,
    };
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
            points: cut.measured.clone(),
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
    let rpm_to_radps = std::f64::consts::PI / 30.0;
    let peak_w = envelope.iter().map(|&(n, t)| n * rpm_to_radps * t).fold(0.0, f64::max);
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
            .map(|n| (n, level / (n * rpm_to_radps)))
            .filter(|&(n, t)| t <= crate::mask::envelope_torque(envelope, n))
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
