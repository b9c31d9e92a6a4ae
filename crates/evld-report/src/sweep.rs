//! The design sweep's page: its verdict (the best point), consumption against the swept
//! variable (one line per value of a second variable), and the table of every point.

use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, err, padded};
use crate::error::ReportError;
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
    /// The verdict: the best point and what the sweep covered.
    pub verdict: Verdict,
    /// Every point.
    pub table: Table,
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
