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

mod bands;
mod calibrate;
mod calibrate_charts;
mod certify;
mod charts;
mod clip;
mod envelope;
mod error;
mod field;
mod html;
mod iso_layer;
mod iso_map;
mod loss_terms;
mod mask;
mod placement;
mod polyline;
pub mod render;
mod scale;
mod simulate;
mod simulate_data;
mod simulate_extra;
mod style;
mod summary;
mod sweep;
mod table;
mod thin;
mod titles;
mod verdict;

pub use calibrate::{CalibrateFigure, CalibrateReport, FitPoint, ModelGrid};
pub use calibrate_charts::LineCut;
pub use certify::{CertifyReport, CycleResults, certify_report};
pub use error::ReportError;
pub use field::{Field, Outline};
pub use html::FIGURE_MIN_WIDTH_PX;
pub use loss_terms::LossTermMap;
pub use scale::{MotorMap, ScaleReport, scale_report};
pub use simulate::SimulateFigure;
pub use simulate_data::{EnergyBudget, SimSeries, SimulateReport};
pub use style::MIN_FONT_SIZE_PX;
pub use summary::{SummaryBar, runs_summary_report, summary_report};
pub use sweep::{SweepReport, sweep_report};
pub use table::Table;
pub use verdict::{Caveat, Verdict};

/// A report's files: (file name, bytes), `index.html` last.
pub type ReportFiles = Vec<(String, Vec<u8>)>;

/// The calibrate report: `index.html` and one PNG per [`CalibrateFigure`].
pub fn calibrate_report(report: &CalibrateReport) -> Result<ReportFiles, ReportError> {
    let figures: Vec<CalibrateFigure> =
        CalibrateFigure::ALL.into_iter().filter(|f| f.applies(report)).collect();
    let maps = calibrate::EfficiencyMaps::of(report);
    let mut files = render::each_figure(&figures, |&figure| {
        let name = figure.file_name();
        Ok([
            (name.to_owned(), render::png(name, |root| figure.draw_with(root, report, &maps))?),
            (svg_name(name), render::svg(name, |root| figure.draw_with(root, report, &maps))?.into_bytes()),
        ])
    })?;
    push_font(&mut files);
    let mut page = html::Page::new(&format!("Loss-model calibration: {}", report.title));
    // The answer first, then the figures, then what went in and how it was solved.
    page.verdict(&report.verdict);
    page.heading("Figures");
    for figure in figures {
        page.figure(figure.file_name(), &svg_name(figure.file_name()), &figure.caption(report));
    }
    if let Some(cycle) = &report.cycle_check {
        page.heading("Cycle check");
        page.table(cycle);
    }
    if let Some(areas) = &report.efficiency_areas {
        page.heading("Efficiency by area");
        page.table(areas);
    }
    page.heading("Coefficients and fit statistics");
    page.table(&report.coefficients);
    page.table(&report.statistics);
    if let Some(selection) = &report.selection {
        page.heading("Model selection");
        page.table(selection);
    }
    page.heading("Inputs, settings and diagnostics");
    page.table(&report.header);
    page.table(&report.counts);
    page.table(&report.diagnostics);
    page.glossary(CALIBRATE_TERMS);
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// The simulate report: `index.html` and one PNG per [`SimulateFigure`].
pub fn simulate_report(report: &SimulateReport) -> Result<ReportFiles, ReportError> {
    let mut files = render::each_figure(&SimulateFigure::ALL, |&figure| {
        let name = figure.file_name();
        Ok([
            (name.to_owned(), render::png(name, |root| figure.draw(root, report))?),
            (svg_name(name), render::svg(name, |root| figure.draw(root, report))?.into_bytes()),
        ])
    })?;
    push_font(&mut files);
    let mut page = html::Page::new(&report.title);
    page.verdict(&report.verdict);
    page.heading("Figures");
    for figure in SimulateFigure::ALL {
        page.figure(figure.file_name(), &svg_name(figure.file_name()), &figure.caption_for(report));
    }
    page.heading("Summary");
    page.table(&report.summary);
    page.heading("Did the run drive the cycle?");
    page.table(&report.trace);
    page.heading("Inputs and settings");
    page.table(&report.header);
    page.glossary(SIMULATE_TERMS);
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// The vector copy's name of a PNG figure.
fn svg_name(png: &str) -> String {
    format!("{}.svg", png.strip_suffix(".png").unwrap_or(png))
}

/// The page's font and its licence, beside the page (the page's `@font-face`).
fn push_font(files: &mut ReportFiles) {
    files.push((style::FONT_FILE.to_owned(), style::FONT.to_vec()));
    files.push((style::FONT_LICENSE_FILE.to_owned(), style::FONT_LICENSE.to_vec()));
}

/// The abbreviations of a calibrate report, each defined once.
const CALIBRATE_TERMS: &[(&str, &str)] = &[
    (
        "SEM",
        "single efficiency measurement: the loss derived from one efficiency point, P_mech·(1/η − 1) motoring, |P_mech|·(1 − η) generating",
    ),
    (
        "CT / CP",
        "the constant-torque region (up to and including the base speed) and the constant-power region above it",
    ),
    ("RMSE", "root-mean-square error of the fitted loss against the SEM loss"),
    ("R²", "coefficient of determination of the fitted loss"),
    ("CV", "cross-validation: the RMSE on points left out of the fit (k-fold and leave-one-speed-out)"),
    ("AIC / BIC", "Akaike / Bayesian information criteria of a candidate model (lower is better)"),
    ("CI 95 %", "half-width of the coefficient's 95 % confidence interval"),
    ("pp", "percentage points (differences of efficiencies in %)"),
    (
        "—",
        "no value applies: a coefficient held at its bound has no confidence interval; a row without that quantity",
    ),
];

/// The abbreviations of a simulate report.
const SIMULATE_TERMS: &[(&str, &str)] = &[
    ("PID", "the driver: a proportional–integral–derivative controller on the speed error"),
    ("EV Model 1 / 2", "the PID's output is a pedal in % of the full torque (1) or the tractive force (2)"),
    ("SOC", "the battery's state of charge"),
    ("CT / CP", "constant torque / constant power (the motor's limit lines)"),
    ("RMS", "root mean square"),
    ("Wh", "watt-hour, 3600 J"),
    ("—", "no value applies (e.g. a quantity the thesis's Table 5 does not give)"),
];
