//! The certification page of a test car list: its verdict (the errors per cycle), evld's AC
//! energy per km against EPA's for every configuration and cycle (the ±5 and ±10 % bands
//! drawn as lines through the origin, flagged results apart), the errors' spread per cycle,
//! and the statistics and flagged results as tables.

use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, err, histogram, padded};
use crate::error::ReportError;
use crate::style::{LIMIT, SERIES};
use crate::table::Table;
use crate::verdict::Verdict;
use crate::{ReportFiles, html, push_font, render, svg_name};
use plotters::coord::Shift;
use plotters::prelude::*;

const PARITY: &str = "certify_parity.png";
const ERRORS: &str = "certify_errors.png";

/// One cycle's results: (EPA's, evld's) AC energy per km [Wh/km] of each counted result, and
/// their errors [%].
#[derive(Debug, Clone, Default)]
pub struct CycleResults {
    /// The cycle's name (`UDDS`, `Highway`).
    pub name: String,
    /// (EPA, evld) [Wh/km], counted results.
    pub points: Vec<(f64, f64)>,
    /// (evld − EPA)/EPA [%], counted results.
    pub errors_pct: Vec<f64>,
}

/// What the certification page shows.
#[derive(Debug, Clone, Default)]
pub struct CertifyReport {
    /// The page's title.
    pub title: String,
    /// The verdict: errors per cycle against the figures.
    pub verdict: Verdict,
    /// Each cycle's counted results.
    pub cycles: Vec<CycleResults>,
    /// Flagged results (EPA, evld) [Wh/km], drawn apart.
    pub flagged: Vec<(f64, f64)>,
    /// The statistics, per cycle and set (in-sample, cross-validated, variants).
    pub stats: Table,
    /// The statistics per drive system and cycle.
    pub by_drive: Table,
    /// Every flagged result with its reason.
    pub flags: Table,
}

/// index.html, the two figures (PNG and SVG) and the font.
///
/// # Errors
/// When a figure cannot be drawn.
pub fn certify_report(report: &CertifyReport) -> Result<ReportFiles, ReportError> {
    let mut files = vec![
        (PARITY.to_owned(), render::png(PARITY, |root| draw_parity(root, report))?),
        (svg_name(PARITY), render::svg(PARITY, |root| draw_parity(root, report))?.into_bytes()),
        (ERRORS.to_owned(), render::png(ERRORS, |root| draw_errors(root, report))?),
        (svg_name(ERRORS), render::svg(ERRORS, |root| draw_errors(root, report))?.into_bytes()),
    ];
    push_font(&mut files);
    let mut page = html::Page::new(&report.title);
    page.verdict(&report.verdict);
    let outside = flagged_outside(report);
    let parity_caption = format!(
        "evld's AC energy per km against EPA's stated result, one point per test configuration and cycle; the diagonal is agreement, the lines beside it ±5 % and ±10 %; flagged results (not counted) are grey crosses{}.",
        if outside > 0 {
            format!(", {outside} of them outside the frame (listed below)")
        } else {
            String::new()
        }
    );
    page.figure(PARITY, &svg_name(PARITY), &parity_caption);
    page.figure(ERRORS, &svg_name(ERRORS), "The counted results' errors (evld − EPA)/EPA per cycle.");
    page.table(&report.stats);
    if !report.by_drive.rows.is_empty() {
        page.table(&report.by_drive);
    }
    if !report.flags.rows.is_empty() {
        page.table(&report.flags);
    }
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

fn draw_parity<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &CertifyReport) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (lo, hi) = frame(r);
    let axes = Axes {
        title: r.title.clone(),
        x_label: "EPA, AC energy [Wh/km]".to_owned(),
        y_label: "evld, AC energy [Wh/km]".to_owned(),
        x: (lo, hi),
        y: (lo, hi),
        legend: LegendAt::UpperLeft,
        y_counts: false,
    };
    let band = |k: f64| crate::charts::ratio_line(k, (lo, hi));
    let mut series = vec![Series {
        label: "agreement".into(),
        points: band(1.0),
        color: LIMIT,
        style: SeriesStyle::Line(2),
    }];
    for (k, label) in [(1.05, "±5 %"), (0.95, ""), (1.10, "±10 %"), (0.90, "")] {
        let color = if label == "±10 %" || k < 0.925 { SERIES[4] } else { SERIES[2] };
        series.push(Series { label: label.into(), points: band(k), color, style: SeriesStyle::Dashed });
    }
    for (i, c) in r.cycles.iter().enumerate() {
        series.push(Series {
            label: format!("{} ({})", c.name, c.points.len()),
            points: c.points.clone(),
            color: SERIES[i % 2],
            style: SeriesStyle::Points(7),
        });
    }
    let mut chart = crate::charts::cartesian(root, &axes, 150)?;
    let inside = |p: &&(f64, f64)| p.0 >= lo && p.0 <= hi && p.1 >= lo && p.1 <= hi;
    chart
        .draw_series(
            r.flagged
                .iter()
                .filter(inside)
                .map(|&p| Cross::new(p, 8, RGBColor(150, 150, 150).stroke_width(3))),
        )
        .map_err(err)?;
    crate::charts::legend(&mut chart, &series, axes.legend)
}

/// The parity frame: the counted results' range (flagged results far outside it, as a kWh/100 mi
/// figure read as MPGe, would shrink the counted ones to a corner).
fn frame(r: &CertifyReport) -> (f64, f64) {
    padded(r.cycles.iter().flat_map(|c| c.points.iter().flat_map(|&(a, b)| [a, b])))
}

/// Flagged results outside the frame.
fn flagged_outside(r: &CertifyReport) -> usize {
    let (lo, hi) = frame(r);
    r.flagged.iter().filter(|p| p.0 < lo || p.0 > hi || p.1 < lo || p.1 > hi).count()
}

fn draw_errors<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &CertifyReport) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let n = r.cycles.len().max(1);
    let panels = root.split_evenly((1, n));
    for (panel, c) in panels.iter().zip(&r.cycles) {
        histogram(panel, &c.name, "error (evld − EPA)/EPA [%]", &c.errors_pct, 12)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ratio lines lie on y = k·x with both ends inside the frame (the parity plot's
    /// +5 % line is not drawn along the frame's edge), for frames above and across 0.
    #[test]
    fn ratio_lines_are_y_equals_k_x_inside_the_frame() {
        for frame in [(100.0, 220.0), (-5.0, 130.0)] {
            for k in [1.05, 0.95, 1.10, 0.90] {
                let line = crate::charts::ratio_line(k, frame);
                for &(x, y) in &line {
                    assert!((y - k * x).abs() <= 1e-12 * frame.1, "{k}: ({x}, {y})");
                    let inside = |v: f64| v >= frame.0 - 1e-9 && v <= frame.1 + 1e-9;
                    assert!(inside(x) && inside(y), "{k} {frame:?}: ({x}, {y})");
                }
                // The line spans the frame: one end on the frame's lower or left edge, the
                // other on its upper or right edge.
                let (a, b) = (line[0], line[1]);
                assert!((a.0 - frame.0).abs() < 1e-9 || (a.1 - frame.0).abs() < 1e-9, "{k} {frame:?}: {a:?}");
                assert!((b.0 - frame.1).abs() < 1e-9 || (b.1 - frame.1).abs() < 1e-9, "{k} {frame:?}: {b:?}");
            }
        }
    }

    #[test]
    fn the_figures_draw_and_the_page_names_them() {
        let report = CertifyReport {
            title: "test list".into(),
            cycles: vec![CycleResults {
                name: "UDDS".into(),
                points: vec![(100.0, 104.0), (150.0, 141.0), (200.0, 205.0)],
                errors_pct: vec![4.0, -6.0, 2.5],
            }],
            flagged: vec![(120.0, 60.0)],
            stats: Table::new("statistics", &["cycle", "median |e| %"]),
            by_drive: Table::new("per drive", &["drive"]),
            flags: Table::new("flagged", &["car", "why"]),
            ..CertifyReport::default()
        };
        let svg = render::svg(PARITY, |root| draw_parity(root, &report)).unwrap();
        assert!(svg.contains("EPA, AC energy [Wh/km]") && svg.contains("±5 %"), "{}", &svg[..200]);
        let files = certify_report(&report).unwrap();
        let html = String::from_utf8(files.last().unwrap().1.clone()).unwrap();
        assert!(html.contains(PARITY) && html.contains(ERRORS));
    }
}
