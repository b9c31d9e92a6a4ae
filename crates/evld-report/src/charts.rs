//! Chart building blocks, generic over the plotters backend (SVG in tests, PNG for users).

use crate::style::{AXIS, FAMILY, LABEL, LIMIT, SERIES, Scale};
use crate::titles::wrapped_title;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Result of drawing: plotters' error rendered as text (the backend's error type differs).
pub type DrawResult = Result<(), String>;

/// Turn any plotters drawing error into text.
pub fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Title, axis descriptions and ranges of a chart.
#[derive(Debug, Clone)]
pub struct Axes {
    /// Chart title.
    pub title: String,
    /// x-axis quantity and unit.
    pub x_label: String,
    /// y-axis quantity and unit.
    pub y_label: String,
    /// x range.
    pub x: (f64, f64),
    /// y range.
    pub y: (f64, f64),
    /// Where the legend goes.
    pub legend: LegendAt,
    /// The y axis counts things: integer tick labels.
    pub y_counts: bool,
}

/// Legend corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendAt {
    /// Upper right (default).
    #[default]
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower right.
    LowerRight,
    /// Lower left.
    LowerLeft,
    /// The corner the series cover least ([`LegendAt::emptiest`] of their points).
    Auto,
}

impl LegendAt {
    fn position(self) -> SeriesLabelPosition {
        match self {
            // Auto is resolved from the data before drawing; upper right if it was not.
            Self::UpperRight | Self::Auto => SeriesLabelPosition::UpperRight,
            Self::UpperLeft => SeriesLabelPosition::UpperLeft,
            Self::LowerRight => SeriesLabelPosition::LowerRight,
            Self::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }

    /// The corner of `x` × `y` holding the fewest of `points` (data, and lines sampled
    /// along their length): where a legend covers the least (upper right on a tie).
    pub fn emptiest(points: impl Iterator<Item = (f64, f64)>, x: (f64, f64), y: (f64, f64)) -> Self {
        // A legend box: about 40 % of the width and 25 % of the height.
        let corners = [Self::UpperRight, Self::UpperLeft, Self::LowerRight, Self::LowerLeft];
        let mut counts = [0_usize; 4];
        for (px, py) in points {
            let (u, v) = ((px - x.0) / (x.1 - x.0), (py - y.0) / (y.1 - y.0));
            let (left, right, low, high) = (u <= 0.42, u >= 0.58, v <= 0.27, v >= 0.73);
            for (k, inside) in
                [right && high, left && high, right && low, left && low].into_iter().enumerate()
            {
                counts[k] += usize::from(inside);
            }
        }
        let best = (0..4).min_by_key(|&k| (counts[k], k)).unwrap_or(0);
        corners[best]
    }
}

/// A polyline's points and 20 more along each of its segments (a line counts where it runs).
pub fn along(line: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = line.to_vec();
    for w in line.windows(2) {
        out.extend((1..20).map(|k| {
            let f = f64::from(k) / 20.0;
            (w[0].0 + f * (w[1].0 - w[0].0), w[0].1 + f * (w[1].1 - w[0].1))
        }));
    }
    out
}

/// min..max of finite values with a 4 % margin (or ±0.5 around a single value).
pub fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi <= lo {
        return (lo - 0.5, hi + 0.5);
    }
    let m = 0.04 * (hi - lo);
    (lo - m, hi + m)
}

/// A polyline or point cloud in a chart, with its legend label.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Drawing style.
    pub style: SeriesStyle,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A solid line of this width [px].
    Line(u32),
    /// A dashed line.
    Dashed,
    /// Filled circles of this radius [px].
    Points(u32),
}

/// What a map panel shows: colour-coded points and plain series.
#[derive(Debug, Clone)]
pub struct MapLayer<'a> {
    /// Points coloured by value: (x, y, value).
    pub points: &'a [(f64, f64, f64)],
    /// Radius of those points [px].
    pub point_radius: u32,
    /// Colour scale.
    pub scale: Scale,
    /// Range of the colour scale.
    pub range: (f64, f64),
    /// Overlays (envelope, base speed, map points).
    pub overlays: &'a [Series],
}

/// A marker's radius [px] for `count` points on a 1600 px figure: 9 px for about a hundred
/// points, smaller as they crowd (∝ 1/√count), never below 3 px.
pub fn marker_radius(count: usize) -> u32 {
    let r = 9.0 * (115.0 / count.max(1) as f64).sqrt();
    r.round().clamp(3.0, 9.0) as u32
}

/// Tick labels with as many decimals as the axis span needs (no "12000.0" pile-ups).
pub fn tick_format(range: (f64, f64)) -> impl Fn(&f64) -> String {
    let span = (range.1 - range.0).abs();
    let decimals = if span >= 50.0 {
        0
    } else if span >= 5.0 {
        1
    } else if span >= 0.5 {
        2
    } else {
        4
    };
    // A span too small for 4 decimals (a fit exact to rounding: errors of 1e-10 W) in
    // scientific notation, so that the ticks differ.
    let scientific = span > 0.0 && span < 5e-3;
    move |v: &f64| {
        if scientific {
            return if v.abs() <= 1e-6 * span { "0".to_owned() } else { format!("{v:.1e}") };
        }
        let text = format!("{v:.decimals$}");
        // Avoid "-0".
        if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            text.trim_start_matches('-').to_owned()
        } else {
            text
        }
    }
}

pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    series: &[Series],
    at: LegendAt,
) -> DrawResult {
    for s in series {
        let color = s.color;
        let anno = match s.style {
            SeriesStyle::Line(width) => {
                // Cut where plotters' wide-line corners would spike (a zigzag's turns).
                let drawn = crate::polyline::decimated(&s.points, crate::polyline::DRAWN_COLUMNS);
                let paths = crate::polyline::unspiked_paths(&drawn, width, |p| chart.backend_coord(p));
                let style = color.stroke_width(width);
                chart.draw_series(paths.into_iter().map(|path| PathElement::new(path, style))).map_err(err)?
            }
            SeriesStyle::Dashed => chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 12, 8, color.stroke_width(3)))
                .map_err(err)?,
            SeriesStyle::Points(r) => {
                // Dense points (a long run's points at a limit) one a marker-sized cell.
                let (x, y) = (chart.x_range(), chart.y_range());
                let ranges = ((x.start, x.end), (y.start, y.end));
                let drawn = crate::thin::thinned(&s.points, |&p| p, ranges, r, |k, _| k as f64);
                chart
                    .draw_series(drawn.into_iter().map(|p| Circle::new(p, r, color.filled())))
                    .map_err(err)?
            }
        };
        if !s.label.is_empty() {
            // Each entry drawn as its series is: a line as a line, points as a point.
            let anno = anno.label(s.label.clone());
            match s.style {
                SeriesStyle::Points(r) => {
                    let r = i32::try_from(r.clamp(4, 9)).unwrap_or(4);
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), r, color.filled()));
                }
                SeriesStyle::Line(width) => {
                    let w = i32::try_from(width.clamp(4, 8) / 2).unwrap_or(2);
                    anno.legend(move |(x, y)| Rectangle::new([(x, y - w), (x + 28, y + w)], color.filled()));
                }
                SeriesStyle::Dashed => {
                    anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + Rectangle::new([(0, -1), (10, 1)], color.filled())
                            + Rectangle::new([(16, -1), (28, 1)], color.filled())
                    });
                }
            }
        }
    }
    let at = if at == LegendAt::Auto {
        let (x, y) = (chart.x_range(), chart.y_range());
        let points = series.iter().flat_map(|s| match s.style {
            SeriesStyle::Points(_) => s.points.clone(),
            SeriesStyle::Line(_) | SeriesStyle::Dashed => along(&crate::polyline::decimated(&s.points, 400)),
        });
        LegendAt::emptiest(points, (x.start, x.end), (y.start, y.end))
    } else {
        at
    };
    if series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(at.position())
            .label_font((FAMILY, LABEL))
            .background_style(WHITE.mix(0.85))
            .border_style(LIMIT)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// A chart with the house style: title, labelled axes with unit, light grid, tick labels
/// with the decimals the span needs. `y_label_px` is the width left for the y labels.
pub(crate) fn cartesian<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    y_label_px: u32,
) -> Result<Plane<'a, DB>, String> {
    chart_on(area, axes, Some(y_label_px))
}

/// The house chart with no y axis labels or y grid (rows of bars, labelled in the plot).
pub(crate) fn cartesian_without_y_labels<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
) -> Result<Plane<'a, DB>, String> {
    chart_on(area, axes, None)
}

/// The house chart; `y_label_px`: the width of the y labels, `None` for none.
fn chart_on<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    y_label_px: Option<u32>,
) -> Result<Plane<'a, DB>, String> {
    let (width, _) = area.dim_in_pixel();
    let (lines, title_size) = wrapped_title(&axes.title, width);
    // The title's lines drawn centred above the chart, which starts below them.
    let line_px = (f64::from(title_size) * 1.1).round() as i32;
    let font = (FAMILY, title_size).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
    for (k, line) in lines.iter().enumerate() {
        let y = 10 + line_px * i32::try_from(k).unwrap_or(0);
        area.draw(&Text::new(line.clone(), (i32::try_from(width / 2).unwrap_or(0), y), font.clone()))
            .map_err(err)?;
    }
    let title_px = u32::try_from(10 + line_px * i32::try_from(lines.len()).unwrap_or(1) + 8).unwrap_or(60);
    let fx = tick_format(axes.x);
    let real_y = tick_format(axes.y);
    let counts = axes.y_counts;
    let fy = move |v: &f64| if counts { format!("{v:.0}") } else { real_y(v) };
    // Wide enough that the longest tick label (a count of 350000, at the axis's ends) stays
    // clear of the axis's description beside it.
    let y_label_px = y_label_px.map(|px| {
        let widest = [axes.y.0, axes.y.1]
            .iter()
            .map(|v| crate::style::number_width_px(&fy(v), LABEL))
            .fold(0.0, f64::max);
        px.max((widest + f64::from(AXIS) + 8.0).ceil() as u32)
    });
    let mut chart = ChartBuilder::on(area)
        .margin(18)
        .margin_top(title_px)
        .x_label_area_size(84)
        .y_label_area_size(y_label_px.unwrap_or(10))
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if y_label_px.is_none() {
        mesh.disable_y_mesh().y_labels(0);
    }
    mesh.x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        // As many x labels as fit the panel's width with room between them (no "1000012000").
        .x_labels((width / 190).clamp(3, 8) as usize)
        // As many y labels as fit the panel's height without crowding.
        .y_labels(if y_label_px.is_some() { (area.dim_in_pixel().1 / 90).clamp(3, 10) as usize } else { 0 })
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .axis_desc_style((FAMILY, AXIS))
        .label_style((FAMILY, LABEL))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// A chart on f64 × f64 axes.
pub(crate) type Plane<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A map over a plane (usually speed × torque) with a colour bar on the right.
pub fn map_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    layer: &MapLayer<'_>,
    bar_label: &str,
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let (plot, bar) = area.split_horizontally(w.saturating_sub(BAR_PX));
    map_plot(&plot, axes, layer)?;
    colorbar(&bar, layer.scale, layer.range, bar_label)
}

/// Width of a colour bar beside its map [px].
pub const BAR_PX: u32 = 190;

/// A map over a plane without its colour bar.
fn map_plot<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    layer: &MapLayer<'_>,
) -> DrawResult {
    let mut chart = cartesian(area, axes, 125)?;
    let (lo, hi) = layer.range;
    // A diverging scale shows errors: the largest of each cell is drawn.
    let drawn = crate::thin::thinned(
        layer.points,
        |p| (p.0, p.1),
        (axes.x, axes.y),
        layer.point_radius,
        |k, p| match layer.scale {
            Scale::Diverging => p.2.abs(),
            Scale::Sequential => k as f64,
        },
    );
    chart
        .draw_series(drawn.iter().map(|&(x, y, v)| {
            EmptyElement::at((x, y))
                + Circle::new((0, 0), layer.point_radius, layer.scale.color(v, lo, hi).filled())
                + Circle::new((0, 0), layer.point_radius, RGBColor(60, 60, 60).stroke_width(1))
        }))
        .map_err(err)?;
    legend(&mut chart, layer.overlays, axes.legend)
}

/// A vertical colour bar for `range` with its quantity and unit.
pub fn colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: Scale,
    range: (f64, f64),
    label: &str,
) -> DrawResult {
    let (lo, hi) = range;
    let mut chart = ChartBuilder::on(area)
        .margin_top(70)
        .margin_bottom(88)
        .margin_right(10)
        .y_label_area_size(130)
        .set_label_area_size(LabelAreaPosition::Left, 0)
        .set_label_area_size(LabelAreaPosition::Right, 130)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    // A range too small for 4 decimals (a fit exact to rounding) is labelled in a power of
    // ten, given with the quantity: `1.5` beside `loss [×1e-11 W]`, not `1.5e-11`, which
    // would run into the label.
    let span = (hi - lo).abs();
    let (power, label) = if span > 0.0 && span < 5e-3 {
        let e = lo.abs().max(hi.abs()).log10().floor();
        let label = match label.rsplit_once(" [") {
            Some((quantity, unit)) => format!("{quantity} [×1e{e} {unit}"),
            None => format!("{label} [×1e{e}]"),
        };
        (10f64.powf(e), label)
    } else {
        (1.0, label.to_owned())
    };
    let scaled = tick_format((lo / power, hi / power));
    let fy = |v: &f64| scaled(&(v / power));
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_label_formatter(&fy)
        .y_desc(label)
        .axis_desc_style((FAMILY, LABEL))
        .label_style((FAMILY, LABEL))
        .draw()
        .map_err(err)?;
    let n = 200;
    chart
        .draw_series((0..n).map(|i| {
            let a = lo + (hi - lo) * f64::from(i) / f64::from(n);
            let b = lo + (hi - lo) * f64::from(i + 1) / f64::from(n);
            Rectangle::new([(0.0, a), (1.0, b)], scale.color(0.5 * (a + b), lo, hi).filled())
        }))
        .map_err(err)?;
    Ok(())
}

/// A parity plot's ratio line y = k·x across the frame [lo, hi]², between where it enters and
/// leaves it (drawn to (hi, k·hi), its end would be clamped onto the frame's edge).
pub fn ratio_line(k: f64, (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    let (x0, x1) = (lo.max(lo / k), hi.min(hi / k));
    vec![(x0, k * x0), (x1, k * x1)]
}

/// Lines and point clouds against shared axes.
pub fn line_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    series: &[Series],
) -> DrawResult {
    let mut chart = cartesian(area, axes, 130)?;
    legend(&mut chart, series, axes.legend)
}

/// A histogram of `values` in `bins` equal bins.
pub fn histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> DrawResult {
    let (lo, hi) = padded(values.iter().copied());
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0_usize; bins];
    for v in values.iter().filter(|v| v.is_finite()) {
        let i = (((v - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.08;
    let axes = Axes {
        title: title.to_owned(),
        x_label: x_label.to_owned(),
        y_label: "points".to_owned(),
        x: (lo, hi),
        // The count axis starts a little below 0, so that its "0" never meets the first
        // speed or error label at the corner.
        y: (-0.05 * top, top),
        legend: LegendAt::default(),
        y_counts: true,
    };
    let mut chart = cartesian(area, &axes, 130)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + width * i as f64;
            Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], SERIES[0].mix(0.85).filled())
        }))
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + width * i as f64;
            Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], WHITE.stroke_width(1))
        }))
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_shrink_as_points_crowd() {
        assert_eq!(marker_radius(115), 9);
        assert_eq!(marker_radius(10), 9);
        assert_eq!(marker_radius(1069), 3);
        assert!((4..=6).contains(&marker_radius(400)));
    }

    #[test]
    fn ticks_of_a_tiny_span_differ() {
        let f = tick_format((-3e-10, 3e-10));
        assert_eq!([f(&-2e-10), f(&0.0), f(&1.5e-10)], ["-2.0e-10", "0", "1.5e-10"]);
        assert_eq!(tick_format((0.0, 100.0))(&50.0), "50");
        assert_eq!(tick_format((0.0, 0.01))(&0.005), "0.0050");
    }

    /// A count of 350 000 points (a million-point map's loss errors): the y tick labels end
    /// clear of the rotated axis description beside them (at 130 px they ran into it).
    #[test]
    fn wide_tick_labels_keep_clear_of_the_axis_description() {
        crate::style::ensure_font();
        let values: Vec<f64> =
            (0..400_000).map(|i| if i % 9 == 0 { -1.0 } else { f64::from(i % 3) }).collect();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, crate::style::SIZE).into_drawing_area();
            histogram(&root, "counts", "value", &values, 10).unwrap();
            root.present().unwrap();
        }
        // (text, x, font-size) of every text element.
        let texts: Vec<(String, f64, f64)> = svg
            .split("<text")
            .skip(1)
            .map(|t| {
                let attr = |name: &str| {
                    let at = t.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
                    t[at..at + t[at..].find('"').unwrap()].parse::<f64>().unwrap()
                };
                let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
                (body.trim().to_owned(), attr("x"), attr("font-size"))
            })
            .collect();
        let (_, desc_x, desc_size) = texts.iter().find(|t| t.0 == "points").unwrap().clone();
        let ticks: Vec<&(String, f64, f64)> =
            texts.iter().filter(|t| t.0.len() == 6 && t.0.parse::<u32>().is_ok()).collect();
        assert!(!ticks.is_empty(), "{texts:?}");
        for (text, x, size) in ticks {
            // Right-aligned at x; DejaVu Sans' digits 0.636 em. The rotated description spans
            // its x to one font size beyond.
            let left = x - 0.636 * size * text.len() as f64;
            assert!(
                left > desc_x + desc_size,
                "{text} from {left} px runs into the description at {desc_x} + {desc_size} px"
            );
        }
    }
}
