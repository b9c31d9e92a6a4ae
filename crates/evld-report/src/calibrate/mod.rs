//! The calibrate report: the figures that replace the thesis's graphical fit.

mod captions;
mod efficiency_maps;

pub(crate) use efficiency_maps::EfficiencyMaps;

use crate::bands::{Bands, band_bar};
use crate::charts::{
    Axes, BAR_PX, DrawResult, LegendAt, MapLayer, Series, SeriesStyle, err, histogram, map_panel,
};
use crate::envelope::DrawnEnvelope;
use crate::field::Field;
use crate::iso_map::{IsoLayer, Mark, iso_panel, iso_plot};
use crate::style::{LIMIT, SERIES, Scale};
use crate::table::Table;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One map point, in display units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitPoint {
    /// Speed [rpm].
    pub speed_rpm: f64,
    /// Torque [N·m].
    pub torque_nm: f64,
    /// SEM loss [W].
    pub sem_loss_w: f64,
    /// Fitted loss [W].
    pub fitted_loss_w: f64,
    /// Map efficiency [%].
    pub efficiency_pct: f64,
    /// Fitted model's efficiency [%].
    pub fitted_efficiency_pct: f64,
    /// The region it was fitted in: an index into [`CalibrateReport::region_labels`].
    pub region: usize,
}

/// The fitted model on a grid inside the envelope, display units.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelGrid {
    /// Speeds [rpm].
    pub speeds_rpm: Vec<f64>,
    /// Torques [N·m].
    pub torques_nm: Vec<f64>,
    /// Loss [W], `[speed][torque]`.
    pub loss_w: Vec<Vec<Option<f64>>>,
    /// Efficiency [%], `[speed][torque]`.
    pub efficiency_pct: Vec<Vec<Option<f64>>>,
}

/// Everything the calibrate report shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CalibrateReport {
    /// Page title (the map's file name).
    pub title: String,
    /// The answer the page opens with: the model, its coefficients, how good, the caveats.
    pub verdict: crate::Verdict,
    /// What the figures' titles name: the map and the model (`pm25.csv, thesis, 2 regions`).
    pub subject: String,
    /// Inputs, versions and settings.
    pub header: Table,
    /// Point counts and what was left out.
    pub counts: Table,
    /// Coefficients with intervals and bounds.
    pub coefficients: Table,
    /// Fit statistics per region.
    pub statistics: Table,
    /// Rank, conditioning, solver.
    pub diagnostics: Table,
    /// Cycle check (map vs fitted model).
    pub cycle_check: Option<Table>,
    /// The map points.
    pub points: Vec<FitPoint>,
    /// The fitted model's efficiency [%] on a fine regular grid over the envelope's
    /// rectangle (both quadrants when the map has both), beyond the envelope too (drawing
    /// masks it there): the iso-efficiency maps.
    pub efficiency_field: Field,
    /// The fitted loss [W] on the same grid.
    pub loss_field: Field,
    /// Envelope (speed [rpm], max torque [N·m]).
    pub envelope: Vec<(f64, f64)>,
    /// Whether the map has generating points (draw the envelope mirrored).
    pub generating: bool,
    /// Region boundary [rpm], with two regions.
    pub base_speed_rpm: Option<f64>,
    /// One line per region summarising its coefficients, for the figure legends.
    pub region_notes: Vec<String>,
    /// Each region's name with its fit quality (`constant torque: RMSE 162 W, R² 0.9951`),
    /// the parity plot's legend; empty: the points are one series.
    pub region_labels: Vec<String>,
    /// Model-selection table, when the model was chosen automatically.
    pub selection: Option<Table>,
    /// The share of the envelope's area at or above round efficiencies, fitted and measured.
    pub efficiency_areas: Option<Table>,
    /// A digitized map's contours (speed [rpm], torque [N·m]), each in the order it was
    /// digitized: drawn as lines on the measured map. Empty for a measured map.
    pub contours: Vec<Vec<(f64, f64)>>,
    /// The region the map's points cover, one outline per quadrant (speed [rpm], torque
    /// [N·m], generating below 0), as the library states it: the measured and error maps
    /// end there, the fitted map is washed beyond it; a quadrant without one has no measured
    /// or error map.
    pub coverage: Vec<crate::field::Outline>,
    /// Efficiency against torque at a few measured speeds ([`LineCut`]), motoring.
    pub line_cuts: Vec<crate::calibrate_charts::LineCut>,
    /// Each term's share of the loss, for a physical model (empty: no such figure).
    pub loss_terms: Vec<crate::loss_terms::LossTermMap>,
    /// The efficiency maps' colour scale [%], when the user fixed it (values beyond it take
    /// its end colours); `None`: the data's range.
    pub efficiency_range_pct: Option<(f64, f64)>,
}

/// The calibrate figures, each a PNG of the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrateFigure {
    /// SEM loss map and fitted loss model, side by side.
    LossMaps,
    /// Loss error (fitted − SEM) at each point.
    ResidualMap,
    /// SEM against fitted loss.
    Parity,
    /// The measured efficiency map: iso-efficiency bands over a triangulation of its points.
    MeasuredEfficiencyMap,
    /// The fitted model's iso-efficiency map, on the measured map's bands.
    EfficiencyMap,
    /// Fitted − measured efficiency over the plane, in percentage points.
    EfficiencyErrorMap,
    /// Efficiency against torque at a few measured speeds: points and the fitted curve.
    LineCuts,
    /// Each term's share of the fitted model's loss (physical families only).
    LossTerms,
    /// Distribution of residuals.
    ResidualHistogram,
}

impl CalibrateFigure {
    /// All figures, in report order.
    pub const ALL: [Self; 9] = [
        Self::LossMaps,
        Self::ResidualMap,
        Self::Parity,
        Self::MeasuredEfficiencyMap,
        Self::EfficiencyMap,
        Self::EfficiencyErrorMap,
        Self::LineCuts,
        Self::LossTerms,
        Self::ResidualHistogram,
    ];

    /// Whether the figure has something to show for `r` (the loss separation needs a
    /// physical model's terms).
    pub fn applies(self, r: &CalibrateReport) -> bool {
        self != Self::LossTerms || !r.loss_terms.is_empty()
    }

    /// File name of the figure.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::LossMaps => "loss_maps.png",
            Self::ResidualMap => "residual_map.png",
            Self::Parity => "parity.png",
            Self::MeasuredEfficiencyMap => "measured_efficiency_map.png",
            Self::EfficiencyMap => "efficiency_map.png",
            Self::EfficiencyErrorMap => "efficiency_error_map.png",
            Self::LineCuts => "line_cuts.png",
            Self::LossTerms => "loss_terms.png",
            Self::ResidualHistogram => "residual_histogram.png",
        }
    }

    /// Caption in the report (with the scales' ranges, which depend on the data).
    pub fn caption(self, r: &CalibrateReport) -> String {
        let fixed = match (self, r.efficiency_range_pct) {
            (Self::MeasuredEfficiencyMap | Self::EfficiencyMap, Some((lo, hi))) => format!(
                " The colour scale is fixed at {lo}–{hi} % (efficiency range): values beyond it take its end colours."
            ),
            _ => String::new(),
        };
        self.own_caption(r) + &fixed + &self.thinned_note(r)
    }

    /// For a map of more points than a figure draws one for one
    /// ([`crate::thin::MARKERS_DRAWN_ALL`]), what the figure's markers are.
    fn thinned_note(self, r: &CalibrateReport) -> String {
        let dense = |n: usize| n > crate::thin::MARKERS_DRAWN_ALL;
        let kept = match self {
            Self::LineCuts if r.line_cuts.iter().any(|c| dense(c.measured.len())) => "the last of each",
            _ if !dense(r.points.len()) => return String::new(),
            Self::ResidualMap => "the largest |error| of each",
            Self::Parity => "the farthest from the diagonal in each",
            Self::LossMaps | Self::MeasuredEfficiencyMap | Self::EfficiencyErrorMap => "the last of each",
            _ => return String::new(),
        };
        format!(
            " The map's {} points are drawn as one marker per marker-sized cell ({kept}): the figure shows what all of them show at its resolution; loss_map.csv holds every point.",
            r.points.len()
        )
    }

    /// Draw on any backend.
    pub fn draw<DB: DrawingBackend>(self, root: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
        self.draw_with(root, r, &EfficiencyMaps::of(r))
    }

    /// [`CalibrateFigure::draw`] with the report's efficiency maps computed once for all its
    /// figures ([`EfficiencyMaps::of`]).
    pub(crate) fn draw_with<DB: DrawingBackend>(
        self,
        root: &DrawingArea<DB, Shift>,
        r: &CalibrateReport,
        maps: &EfficiencyMaps,
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        match self {
            Self::LossMaps => loss_maps(root, r, &maps.measured.outlines),
            Self::ResidualMap => {
                let pts: Vec<(f64, f64, f64)> = r
                    .points
                    .iter()
                    .map(|p| (p.speed_rpm, p.torque_nm, p.fitted_loss_w - p.sem_loss_w))
                    .collect();
                point_map(
                    root,
                    r,
                    "Loss error (fitted − SEM)",
                    &pts,
                    Scale::Diverging,
                    "fitted − SEM loss [W]",
                )
            }
            Self::Parity => {
                let points: Vec<(f64, f64, usize)> =
                    r.points.iter().map(|p| (p.sem_loss_w, p.fitted_loss_w, p.region)).collect();
                let title = titled("Parity: SEM against fitted loss", r);
                crate::calibrate_charts::parity(root, title, &points, &r.region_labels)
            }
            Self::LineCuts => {
                let title = titled("Line cuts: efficiency against torque", r);
                crate::calibrate_charts::line_cuts(root, title, &r.line_cuts)
            }
            Self::LossTerms => {
                let title = titled("Loss separation", r);
                crate::loss_terms::loss_terms(root, &title, &r.loss_terms, &r.envelope)
            }
            Self::MeasuredEfficiencyMap | Self::EfficiencyMap | Self::EfficiencyErrorMap => {
                efficiency_map(root, r, maps, self)
            }
            Self::ResidualHistogram => {
                let res: Vec<f64> = r.points.iter().map(|p| p.fitted_loss_w - p.sem_loss_w).collect();
                histogram(root, &titled("Loss errors", r), "fitted − SEM loss [W]", &res, 30)
            }
        }
    }
}

/// A figure's title naming the map and the model: `Loss maps — pm25.csv, thesis, 2 regions`.
fn titled(title: &str, r: &CalibrateReport) -> String {
    if r.subject.is_empty() { title.to_owned() } else { format!("{title} — {}", r.subject) }
}

fn plane_axes(r: &CalibrateReport, title: &str) -> Axes {
    let x_max =
        r.envelope.iter().map(|e| e.0).chain(r.points.iter().map(|p| p.speed_rpm)).fold(0.0, f64::max);
    let t_max =
        r.envelope.iter().map(|e| e.1).chain(r.points.iter().map(|p| p.torque_nm.abs())).fold(0.0, f64::max);
    let y_lo = if r.generating { -1.06 * t_max } else { 0.0 };
    let (x, y) = ((0.0, 1.03 * x_max.max(1.0)), (y_lo, 1.06 * t_max.max(1.0)));
    // The legend where it covers fewest points and the least of the envelope.
    let mut crowd: Vec<(f64, f64)> = r.points.iter().map(|p| (p.speed_rpm, p.torque_nm)).collect();
    crowd.extend(crate::charts::along(&r.envelope));
    if r.generating {
        crowd.extend(crate::charts::along(&r.envelope).into_iter().map(|(n, t)| (n, -t)));
    }
    if let Some(nb) = r.base_speed_rpm {
        crowd.extend(crate::charts::along(&[(nb, y.0), (nb, y.1)]));
    }
    Axes {
        title: title.to_owned(),
        x_label: "speed [rpm]".to_owned(),
        y_label: "torque [N·m]".to_owned(),
        x,
        y,
        legend: LegendAt::emptiest(crowd.into_iter(), x, y),
        y_counts: false,
    }
}

/// Envelope (mirrored when generating) and base-speed line.
fn overlays(r: &CalibrateReport, axes: &Axes) -> Vec<Series> {
    let mut out = vec![Series {
        label: "envelope".into(),
        points: r.envelope.clone(),
        color: LIMIT,
        style: SeriesStyle::Line(3),
    }];
    if r.generating {
        out.push(Series {
            label: String::new(),
            points: r.envelope.iter().map(|&(n, t)| (n, -t)).collect(),
            color: LIMIT,
            style: SeriesStyle::Line(3),
        });
    }
    if let Some(nb) = r.base_speed_rpm {
        out.push(Series {
            label: format!("base speed {nb:.0} rpm"),
            points: vec![(nb, axes.y.0), (nb, axes.y.1)],
            color: SERIES[1],
            style: SeriesStyle::Dashed,
        });
    }
    out
}

fn point_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &CalibrateReport,
    title: &str,
    pts: &[(f64, f64, f64)],
    scale: Scale,
    bar: &str,
) -> DrawResult {
    let axes = plane_axes(r, &titled(title, r));
    let ov = overlays(r, &axes);
    let layer = MapLayer {
        points: pts,
        point_radius: crate::charts::marker_radius(pts.len()),
        scale,
        range: scale.range(pts.iter().map(|p| p.2)),
        overlays: &ov,
    };
    map_panel(root, &axes, &layer, bar)
}

fn loss_maps<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &CalibrateReport,
    measured: &[crate::field::Outline],
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (maps, bar) = root.split_horizontally(w.saturating_sub(BAR_PX));
    let (left, right) = maps.split_horizontally(maps.dim_in_pixel().0 / 2);
    // One scale: the SEM losses and the fitted model's inside the envelope.
    let f = &r.loss_field;
    let nx = f.speeds_rpm.len().max(1);
    let drawn = DrawnEnvelope::new(&r.envelope);
    let fitted_inside = f.values.iter().enumerate().filter_map(|(k, &v)| {
        let (n, t) = (f.speeds_rpm[k % nx], f.torques_nm[k / nx]);
        drawn.contains(n, t).then_some(v)
    });
    let (lo, hi) = Scale::Sequential.range(r.points.iter().map(|p| p.sem_loss_w).chain(fitted_inside));
    let bands = Bands::sequential(lo, hi, 10);
    // Each half names its side of the figure's subject: the map, and the model.
    let (map_name, model_name) = r.subject.split_once(", ").unwrap_or((r.subject.as_str(), ""));
    let side =
        |what: &str, name: &str| if name.is_empty() { what.to_owned() } else { format!("{what}: {name}") };
    let axes = plane_axes(r, &side("SEM loss", map_name));
    let ov = overlays(r, &axes);
    let mut chart = crate::charts::cartesian(&left, &axes, 125)?;
    let radius = crate::charts::marker_radius(r.points.len());
    let drawn = crate::thin::thinned(
        &r.points,
        |p| (p.speed_rpm, p.torque_nm),
        (axes.x, axes.y),
        radius,
        |k, _| k as f64,
    );
    chart
        .draw_series(drawn.iter().map(|p| {
            let color = bands.color_of(p.sem_loss_w).unwrap_or(LIMIT);
            EmptyElement::at((p.speed_rpm, p.torque_nm))
                + Circle::new((0, 0), radius, color.filled())
                + Circle::new((0, 0), radius, RGBColor(60, 60, 60).stroke_width(1))
        }))
        .map_err(err)?;
    crate::charts::legend(&mut chart, &ov, axes.legend)?;
    let axes = plane_axes(r, &side("Fitted", model_name));
    let ov = overlays(r, &axes);
    let layer = IsoLayer {
        field: &r.loss_field,
        bands: &bands,
        labels: true,
        envelope: &r.envelope,
        generating: r.generating,
        points: &[],
        marks: Vec::new(),
        overlays: &ov,
        measured,
        dashed: None,
        dots: &[],
    };
    iso_plot(&right, &axes, &layer)?;
    band_bar(&bar, &bands, "loss [W]")
}

/// The largest and the root-mean-square efficiency error at the points [pp].
fn efficiency_errors(r: &CalibrateReport) -> (f64, f64) {
    let errors: Vec<f64> = r
        .points
        .iter()
        .map(|p| p.fitted_efficiency_pct - p.efficiency_pct)
        .filter(|d| d.is_finite())
        .collect();
    let rms = (errors.iter().map(|d| d * d).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    (max_abs(errors.iter().copied()), rms)
}

/// The smallest end of the efficiency-error scale [pp]: a fit exact to rounding (errors of
/// 1e-13 pp, a map made from the model itself) is drawn on ±0.002 pp, white, not on bands
/// labelled in the 15th decimal (0.002 pp gives bands of 0.0001 pp, the labels' last decimal).
pub(crate) const EFFICIENCY_ERROR_SCALE_MIN_PP: f64 = 0.002;

/// The largest magnitude of finite values (0 when none).
fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.filter(|v| v.is_finite()).fold(0.0, |m, v| m.max(v.abs()))
}

/// `x` rounded up to two significant digits (a scale's end as a caption states it; within
/// 1e-9 of a step is that step, not the next).
fn round_up(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 0.0;
    }
    let p = 10f64.powf(x.log10().floor() - 1.0);
    (x / p - 1e-9).ceil() * p
}

fn efficiency_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &CalibrateReport,
    maps: &EfficiencyMaps,
    figure: CalibrateFigure,
) -> DrawResult {
    let map_points: Vec<(f64, f64)> = r.points.iter().map(|p| (p.speed_rpm, p.torque_nm)).collect();
    let (diverging, own);
    let (title, field, bands, points, bar) = match figure {
        CalibrateFigure::MeasuredEfficiencyMap => {
            own = if r.efficiency_range_pct.is_some() {
                maps.bands.clone()
            } else {
                let (lo, hi) = Scale::Sequential.range(r.points.iter().map(|p| p.efficiency_pct));
                maps.bands.clipped(lo, hi)
            };
            ("Measured efficiency map", &maps.measured, &own, &map_points[..], "efficiency [%]")
        }
        CalibrateFigure::EfficiencyErrorMap => {
            let (largest, rms) = efficiency_errors(r);
            diverging = Bands::diverging(largest.max(EFFICIENCY_ERROR_SCALE_MIN_PP), rms);
            (
                "Efficiency error (fitted − measured)",
                &maps.difference,
                &diverging,
                &map_points[..],
                "fitted − measured [pp]",
            )
        }
        _ => ("Efficiency of the fitted model", &maps.fitted, &maps.bands, &[][..], "efficiency [%]"),
    };
    // The measured map is the map's alone: its title names no model.
    let title = if figure == CalibrateFigure::MeasuredEfficiencyMap {
        format!("{title} — {}", r.title)
    } else {
        titled(title, r)
    };
    let axes = plane_axes(r, &title);
    let mut ov = overlays(r, &axes);
    if figure != CalibrateFigure::EfficiencyErrorMap {
        ov.extend(crate::calibrate_charts::iso_power_lines(&r.envelope, r.generating));
    }
    if figure == CalibrateFigure::MeasuredEfficiencyMap {
        // A digitized map's points lie on the lines the user traced: drawn as those lines.
        ov.extend(r.contours.iter().enumerate().map(|(k, line)| Series {
            label: if k == 0 { "digitized contour".into() } else { String::new() },
            points: line.clone(),
            color: SERIES[1],
            style: SeriesStyle::Line(2),
        }));
    }
    // The measured peak on both efficiency maps, the fitted one on the model's, each labelled
    // on the side away from the other (where the two are, the caption and verdict say).
    let measured_at = r
        .points
        .iter()
        .filter(|p| p.efficiency_pct.is_finite())
        .max_by(|a, b| a.efficiency_pct.total_cmp(&b.efficiency_pct))
        .map(|p| ((p.speed_rpm, p.torque_nm), p.efficiency_pct));
    let fitted_right = match (maps.peak, measured_at) {
        (Some((n, ..)), Some(((m, _), _))) => n >= m,
        _ => true,
    };
    let measured_peak = measured_at.map(|(at, v)| Mark {
        at,
        text: format!("measured peak {v:.1} %"),
        measured: true,
        label_left: fitted_right && figure == CalibrateFigure::EfficiencyMap,
    });
    let fitted_peak = maps.peak.map(|(n, t, v)| Mark {
        at: (n, t),
        text: format!("fitted peak {v:.1} %"),
        measured: false,
        label_left: !fitted_right,
    });
    let marks: Vec<Mark> = match figure {
        CalibrateFigure::EfficiencyMap => fitted_peak.into_iter().chain(measured_peak).collect(),
        CalibrateFigure::MeasuredEfficiencyMap => measured_peak.into_iter().collect(),
        _ => Vec::new(),
    };
    let layer = IsoLayer {
        field,
        bands,
        labels: true,
        envelope: &r.envelope,
        generating: r.generating,
        points,
        marks,
        overlays: &ov,
        measured: if figure == CalibrateFigure::EfficiencyMap { &maps.measured.outlines } else { &[] },
        dashed: (figure == CalibrateFigure::EfficiencyMap).then_some(&maps.measured),
        dots: &[],
    };
    if figure != CalibrateFigure::EfficiencyMap {
        return iso_panel(root, &axes, &layer, bar);
    }
    let (w, h) = root.dim_in_pixel();
    let mut lines = note_lines(&r.region_notes, w);
    // More than a few lines would squeeze the map: the verdict's table has them.
    if lines.len() > 4 {
        lines = vec![format!(
            "{} coefficients per region: see the report's verdict table and fit.json",
            r.region_notes.first().map_or(0, |n| n.matches(" = ").count())
        )];
    }
    let strip = 42 * lines.len() as u32 + 12;
    let (plot, notes) = root.split_vertically(h.saturating_sub(strip));
    iso_panel(&plot, &axes, &layer, bar)?;
    region_notes(&notes, &lines)
}

/// The region notes wrapped at their commas to the figure's width (a continuation indented).
fn note_lines(notes: &[String], width_px: u32) -> Vec<String> {
    let per_line = ((f64::from(width_px) - 160.0) / (0.5 * f64::from(crate::style::LABEL))).floor() as usize;
    let mut lines = Vec::new();
    for note in notes {
        let mut line = String::new();
        for (k, piece) in note.split(", ").enumerate() {
            let addition = if k == 0 { piece.to_owned() } else { format!(", {piece}") };
            if !line.is_empty() && line.chars().count() + addition.chars().count() > per_line {
                lines.push(std::mem::take(&mut line) + ",");
                line = format!("    {piece}");
            } else {
                line.push_str(&addition);
            }
        }
        lines.push(line);
    }
    lines
}

/// Each region's coefficients, in a strip under the figure.
fn region_notes<DB: DrawingBackend>(strip: &DrawingArea<DB, Shift>, lines: &[String]) -> DrawResult {
    for (note, y) in lines.iter().zip((4..).step_by(42)) {
        strip
            .draw(&Text::new(
                note.clone(),
                (120, y),
                (crate::style::FAMILY, crate::style::LABEL).into_font().color(&LIMIT),
            ))
            .map_err(err)?;
    }
    Ok(())
}
