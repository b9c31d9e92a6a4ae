//! The design sweep's page: its verdict (the best point), consumption against the swept
//! variable (one line per value of a second variable), and the table of every point.

use crate::bands::Bands;
use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, err, padded};
use crate::error::ReportError;
use crate::field::Field;
use crate::iso_map::{IsoLayer, Mark, iso_panel};
use crate::style::{FLAG, SERIES};
use crate::table::Table;
use crate::verdict::Verdict;
use crate::{ReportFiles, html, push_font, render, svg_name};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure's file name.
const FIGURE: &str = "sweep.png";

/// What the sweep page shows.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The page's and the figure's title.
    pub title: String,
    /// The first variable, with its unit: the x axis.
    pub x_label: String,
    /// One line per value of the second variable (or one line): label, (x, Wh/km) points.
    pub lines: Vec<(String, Vec<(f64, f64)>)>,
    /// The best point (x, Wh/km), marked.
    pub best: Option<(f64, f64)>,
    /// The best point's second variable, for the two-variable map.
    pub best_y: Option<f64>,
    /// The verdict: the best point and what the sweep covered.
    pub verdict: Verdict,
    /// Every point.
    pub table: Table,
    /// With two variables: consumption [Wh/km] on their grid (the first along x, the second
    /// along y; NaN where a point did not run) and the second variable's label.
    pub map: Option<(Field, String)>,
}

/// index.html, the figure (PNG and SVG) and the font.
pub fn sweep_report(report: &SweepReport) -> Result<ReportFiles, ReportError> {
    let mut files = vec![
        (FIGURE.to_owned(), render::png(FIGURE, |root| draw(root, report))?),
        (svg_name(FIGURE), render::svg(FIGURE, |root| draw(root, report))?.into_bytes()),
    ];
    push_font(&mut files);
    let mut page = html::Page::new(&report.title);
    page.verdict(&report.verdict);
    page.figure(
        FIGURE,
        &svg_name(FIGURE),
        "Consumption over the cycle against the swept variable (one line per value of the second variable, when there is one); the best point that followed the cycle is marked.",
    );
    if let Some((field, y_label)) = &report.map {
        let name = "sweep_map.png";
        files.push((name.to_owned(), render::png(name, |root| draw_map(root, report, field, y_label))?));
        files.push((
            svg_name(name),
            render::svg(name, |root| draw_map(root, report, field, y_label))?.into_bytes(),
        ));
        page.figure(
            name,
            &svg_name(name),
            "Consumption over the two swept variables: iso-lines of Wh/km, the best point that followed the cycle marked; blank where a point could not be run.",
        );
    }
    page.table(&report.table);
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &SweepReport) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let all = || r.lines.iter().flat_map(|(_, p)| p.iter().copied());
    let (x, y) = (padded(all().map(|p| p.0)), padded(all().map(|p| p.1)));
    let axes = Axes {
        title: r.title.clone(),
        x_label: r.x_label.clone(),
        y_label: "consumption [Wh/km]".to_owned(),
        x,
        y,
        legend: LegendAt::emptiest(all(), x, y),
        y_counts: false,
    };
    let mut series: Vec<Series> = r
        .lines
        .iter()
        .enumerate()
        .map(|(i, (label, points))| Series {
            label: label.clone(),
            points: points.clone(),
            color: SERIES[i % SERIES.len()],
            style: if points.len() == 1 { SeriesStyle::Points(4) } else { SeriesStyle::Line(2) },
        })
        .collect();
    if let Some(best) = r.best {
        series.push(Series {
            label: "best".to_owned(),
            points: vec![best],
            color: FLAG,
            style: SeriesStyle::Points(7),
        });
    }
    // Consumptions differ in the first decimals: tick labels like "139.20" need a wider
    // y-label area than the house line chart's.
    let mut chart = crate::charts::cartesian(root, &axes, 175)?;
    crate::charts::legend(&mut chart, &series, axes.legend)
}

/// The iso-line map of consumption over two variables.
fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &SweepReport,
    field: &Field,
    y_label: &str,
) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = (field.speeds_rpm[0], field.speeds_rpm[field.speeds_rpm.len() - 1]);
    let (y0, y1) = (field.torques_nm[0], field.torques_nm[field.torques_nm.len() - 1]);
    let (lo, hi) = field
        .values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let bands = Bands::sequential(lo, hi.max(lo + 1e-9), 10);
    let axes = Axes {
        title: r.title.clone(),
        x_label: r.x_label.clone(),
        y_label: y_label.to_owned(),
        x: (x0, x1),
        y: (y0, y1),
        legend: LegendAt::UpperRight,
        y_counts: false,
    };
    // The "envelope" is the grid's top edge: nothing is masked.
    let edge = [(x0, y1), (x1, y1)];
    let marks = r
        .best
        .map(|(x, wh)| {
            let y = r.best_y.unwrap_or(y0);
            Mark {
                at: (x, y),
                text: format!("best {wh:.1} Wh/km"),
                measured: false,
                label_left: x > 0.5 * (x0 + x1),
            }
        })
        .into_iter()
        .collect();
    let layer = IsoLayer {
        field,
        bands: &bands,
        labels: true,
        envelope: &edge,
        generating: false,
        points: &[],
        marks,
        overlays: &[],
        measured: &[],
        dashed: None,
        dots: &[],
    };
    iso_panel(root, &axes, &layer, "consumption [Wh/km]")
}
