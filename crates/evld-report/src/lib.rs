//! # evld-report — figures and HTML reports
//!
//! Figures are drawn by functions generic over the plotters backend ([`CalibrateFigure::draw`],
//! [`SimulateFigure::draw`]): tests render them to SVG strings, users get 1600×1000 PNGs.
//! Text uses the bundled DejaVu Sans (no system fonts, no fontconfig). Reports take values
//! already computed — they never recompute physics — and return their files as bytes, for
//! the caller to write atomically. The same inputs give byte-identical files: no timestamps,
//! no absolute paths, stable order.
//!
//! ```
//! use evld_report::{render, Table, SimulateReport, SimulateFigure};
//! let mut report = SimulateReport::default();
//! report.series.time_s = vec![0.0, 1.0, 2.0];
//! report.series.reference_kmh = vec![0.0, 5.0, 10.0];
//! report.series.speed_kmh = vec![0.0, 4.0, 9.0];
//! report.series.limit_flag = vec![0, 0, 1];
//! let svg = render::svg("speed", |root| SimulateFigure::Speed.draw(root, &report)).unwrap();
//! assert!(svg.contains("speed [km/h]"));
//! ```
#![warn(missing_docs)]
#![deny(clippy::float_cmp)]
#![forbid(unsafe_code)]

mod calibrate;
mod charts;
mod error;
mod html;
pub mod render;
mod simulate;
mod style;
mod table;

pub use calibrate::{CalibrateFigure, CalibrateReport, FitPoint, ModelGrid};
pub use error::ReportError;
pub use simulate::{SimSeries, SimulateFigure, SimulateReport};
pub use table::Table;

/// A report's files: (file name, bytes), `index.html` last.
pub type ReportFiles = Vec<(String, Vec<u8>)>;

/// The calibrate report: `index.html` and one PNG per [`CalibrateFigure`].
pub fn calibrate_report(report: &CalibrateReport) -> Result<ReportFiles, ReportError> {
    let mut files = Vec::with_capacity(CalibrateFigure::ALL.len() + 1);
    for figure in CalibrateFigure::ALL {
        let bytes = render::png(figure.file_name(), |root| figure.draw(root, report))?;
        files.push((figure.file_name().to_owned(), bytes));
    }
    let mut page = html::Page::new(&format!("Loss-model calibration: {}", report.title));
    page.table(&report.header);
    page.table(&report.counts);
    for w in &report.warnings {
        page.paragraph(&format!("Warning: {w}"), Some("warn"));
    }
    if let Some(selection) = &report.selection {
        page.heading("Model selection");
        page.table(selection);
    }
    page.heading("Coefficients");
    page.table(&report.coefficients);
    page.table(&report.statistics);
    page.table(&report.diagnostics);
    if let Some(cycle) = &report.cycle_check {
        page.heading("Cycle check");
        page.table(cycle);
    }
    page.heading("Figures");
    for figure in CalibrateFigure::ALL {
        page.figure(figure.file_name(), figure.caption());
    }
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// The simulate report: `index.html` and one PNG per [`SimulateFigure`].
pub fn simulate_report(report: &SimulateReport) -> Result<ReportFiles, ReportError> {
    let mut files = Vec::with_capacity(SimulateFigure::ALL.len() + 1);
    for figure in SimulateFigure::ALL {
        let bytes = render::png(figure.file_name(), |root| figure.draw(root, report))?;
        files.push((figure.file_name().to_owned(), bytes));
    }
    let mut page = html::Page::new(&report.title);
    page.table(&report.header);
    page.heading("Summary");
    page.table(&report.summary);
    page.heading("Did the run drive the cycle?");
    page.table(&report.trace);
    page.heading("Figures");
    for figure in SimulateFigure::ALL {
        page.figure(figure.file_name(), figure.caption());
    }
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// A one-table page (the multi-map calibration summary).
pub fn summary_page(title: &str, table: &Table) -> String {
    let mut page = html::Page::new(title);
    page.table(table);
    page.finish()
}
