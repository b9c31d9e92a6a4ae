//! The calibrate report: the figures that replace the thesis's graphical fit.

use crate::charts::{
    Axes, Cells, DrawResult, LegendAt, MapLayer, Series, SeriesStyle, err, histogram, line_chart, map_panel,
    padded,
};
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
    /// Warnings about the input.
    pub warnings: Vec<String>,
    /// The map points.
    pub points: Vec<FitPoint>,
    /// The fitted model on a grid.
    pub grid: ModelGrid,
    /// Envelope (speed [rpm], max torque [N·m]).
    pub envelope: Vec<(f64, f64)>,
    /// Whether the map has generating points (draw the envelope mirrored).
    pub generating: bool,
    /// Region boundary [rpm], with two regions.
    pub base_speed_rpm: Option<f64>,
    /// One line per region summarising its coefficients, for the figure legends.
    pub region_notes: Vec<String>,
    /// Model-selection table, when the model was chosen automatically.
    pub selection: Option<Table>,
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
    /// The fitted model's efficiency over the plane, with the map's points.
    EfficiencyMap,
    /// Fitted − map efficiency at each point.
    EfficiencyErrorMap,
    /// Distribution of residuals.
    ResidualHistogram,
}

impl CalibrateFigure {
    /// All figures, in report order.
    pub const ALL: [Self; 6] = [
        Self::LossMaps,
        Self::ResidualMap,
        Self::Parity,
        Self::EfficiencyMap,
        Self::EfficiencyErrorMap,
        Self::ResidualHistogram,
    ];

    /// File name of the figure.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::LossMaps => "loss_maps.png",
            Self::ResidualMap => "residual_map.png",
            Self::Parity => "parity.png",
            Self::EfficiencyMap => "efficiency_map.png",
            Self::EfficiencyErrorMap => "efficiency_error_map.png",
            Self::ResidualHistogram => "residual_histogram.png",
        }
    }

    /// Caption in the report.
    pub fn caption(self) -> &'static str {
        match self {
            Self::LossMaps => {
                "The two loss maps the thesis matched by eye: from the efficiency map (SEM, left) and from the fitted model (right), on one colour scale; the page's title names the map and the model."
            }
            Self::ResidualMap => {
                "Loss error at each map point: fitted − SEM loss (one sign everywhere: fitted − measured)."
            }
            Self::Parity => "SEM loss against fitted loss; points on the diagonal are fitted exactly.",
            Self::EfficiencyMap => {
                "Efficiency of the fitted model inside the envelope, with the map's points and the base speed."
            }
            Self::EfficiencyErrorMap => {
                "Efficiency error at each map point: fitted − map efficiency, in percentage points (pp)."
            }
            Self::ResidualHistogram => {
                "Distribution of the loss errors, fitted − SEM; the counts are points."
            }
        }
    }

    /// Draw on any backend.
    pub fn draw<DB: DrawingBackend>(self, root: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        match self {
            Self::LossMaps => loss_maps(root, r),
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
            Self::Parity => parity(root, r),
            Self::EfficiencyMap => efficiency_map(root, r),
            Self::EfficiencyErrorMap => {
                let pts: Vec<(f64, f64, f64)> = r
                    .points
                    .iter()
                    .map(|p| (p.speed_rpm, p.torque_nm, p.fitted_efficiency_pct - p.efficiency_pct))
                    .collect();
                point_map(
                    root,
                    r,
                    "Efficiency error (fitted − map)",
                    &pts,
                    Scale::Diverging,
                    "fitted − map efficiency [pp]",
                )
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
    Axes {
        title: title.to_owned(),
        x_label: "speed [rpm]".to_owned(),
        y_label: "torque [N·m]".to_owned(),
        x: (0.0, 1.03 * x_max.max(1.0)),
        y: (y_lo, 1.06 * t_max.max(1.0)),
        legend: LegendAt::UpperRight,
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
        cells: None,
        points: pts,
        point_radius: 9,
        scale,
        range: scale.range(pts.iter().map(|p| p.2)),
        overlays: &ov,
    };
    map_panel(root, &axes, &layer, bar)
}

fn grid_cells(grid: &ModelGrid, values: &[Vec<Option<f64>>]) -> Cells {
    Cells { xs: grid.speeds_rpm.clone(), ys: grid.torques_nm.clone(), values: values.to_vec() }
}

fn loss_maps<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let range = Scale::Sequential.range(
        r.points.iter().map(|p| p.sem_loss_w).chain(r.grid.loss_w.iter().flatten().filter_map(|v| *v)),
    );
    let sem: Vec<(f64, f64, f64)> =
        r.points.iter().map(|p| (p.speed_rpm, p.torque_nm, p.sem_loss_w)).collect();
    let axes = plane_axes(r, "SEM loss from the map");
    let ov = overlays(r, &axes);
    map_panel(
        &left,
        &axes,
        &MapLayer {
            cells: None,
            points: &sem,
            point_radius: 8,
            scale: Scale::Sequential,
            range,
            overlays: &ov,
        },
        "loss [W]",
    )?;
    let cells = grid_cells(&r.grid, &r.grid.loss_w);
    let axes = plane_axes(r, "Fitted loss model");
    let ov = overlays(r, &axes);
    map_panel(
        &right,
        &axes,
        &MapLayer {
            cells: Some(&cells),
            points: &[],
            point_radius: 0,
            scale: Scale::Sequential,
            range,
            overlays: &ov,
        },
        "loss [W]",
    )
}

fn efficiency_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
    let cells = grid_cells(&r.grid, &r.grid.efficiency_pct);
    let values: Vec<f64> = r.grid.efficiency_pct.iter().flatten().filter_map(|v| *v).collect();
    // Show the informative top of the scale: low-load, low-efficiency cells saturate.
    let hi = values.iter().copied().fold(0.0, f64::max);
    let lo = (hi - 30.0).max(values.iter().copied().fold(f64::INFINITY, f64::min)).min(hi - 1.0);
    let axes = plane_axes(r, &titled("Efficiency of the fitted model", r));
    let mut ov = overlays(r, &axes);
    ov.push(Series {
        label: "map points".into(),
        points: r.points.iter().map(|p| (p.speed_rpm, p.torque_nm)).collect(),
        color: RGBColor(20, 20, 20),
        style: SeriesStyle::Points(4),
    });
    let layer = MapLayer {
        cells: Some(&cells),
        points: &[],
        point_radius: 0,
        scale: Scale::Sequential,
        range: (lo, hi),
        overlays: &ov,
    };
    let (_, h) = root.dim_in_pixel();
    let strip = 34 * r.region_notes.len() as u32 + 10;
    let (plot, notes) = root.split_vertically(h.saturating_sub(strip));
    map_panel(&plot, &axes, &layer, "efficiency [%]")?;
    region_notes(&notes, r)
}

/// Each region's coefficients, in a strip under the figure.
fn region_notes<DB: DrawingBackend>(strip: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
    for (note, y) in r.region_notes.iter().zip((4..).step_by(34)) {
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

fn parity<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &CalibrateReport) -> DrawResult {
    let (lo, hi) = padded(r.points.iter().flat_map(|p| [p.sem_loss_w, p.fitted_loss_w]));
    let axes = Axes {
        title: titled("Parity: SEM against fitted loss", r),
        x_label: "SEM loss from the map [W]".into(),
        y_label: "fitted loss [W]".into(),
        x: (lo, hi),
        y: (lo, hi),
        legend: LegendAt::UpperLeft,
        y_counts: false,
    };
    let series = [
        Series {
            label: "y = x".into(),
            points: vec![(lo, lo), (hi, hi)],
            color: LIMIT,
            style: SeriesStyle::Dashed,
        },
        Series {
            label: "map points".into(),
            points: r.points.iter().map(|p| (p.sem_loss_w, p.fitted_loss_w)).collect(),
            color: SERIES[0],
            style: SeriesStyle::Points(6),
        },
    ];
    line_chart(root, &axes, &series)
}
