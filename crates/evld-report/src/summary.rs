//! The multi-map calibration summary: a page with a figure of every map's efficiency RMSE
//! and peak efficiency, and the table of every map with its caveat count and report link.

use crate::charts::{Axes, DrawResult, LegendAt, err};
use crate::error::ReportError;
use crate::style::{FAMILY, FLAG, LABEL, LIMIT, SERIES};
use crate::table::Table;
use crate::{ReportFiles, html, push_font, render, svg_name};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One map's bars in the summary figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SummaryBar {
    /// The map's name.
    pub name: String,
    /// Its fit's efficiency RMSE [pp] (the worst region's); `None`: it failed.
    pub efficiency_rmse_pct_points: Option<f64>,
    /// The map's highest measured efficiency [%].
    pub peak_efficiency_pct: Option<f64>,
    /// How many caveats its verdict gives.
    pub caveats: Option<usize>,
}

/// The figure's file name.
const FIGURE: &str = "summary.png";

/// The summary page (`summary.html`), its figure (PNG and SVG) and the font beside them.
pub fn summary_report(title: &str, table: &Table, bars: &[SummaryBar]) -> Result<ReportFiles, ReportError> {
    let mut files = vec![
        (FIGURE.to_owned(), render::png(FIGURE, |root| draw(root, title, bars))?),
        (svg_name(FIGURE), render::svg(FIGURE, |root| draw(root, title, bars))?.into_bytes()),
    ];
    push_font(&mut files);
    let mut page = html::Page::new(title);
    page.figure(
        FIGURE,
        &svg_name(FIGURE),
        "Each map's efficiency RMSE of its fit (left; the worst region's, lower is better) and its highest measured efficiency (right), with its verdict's caveat count; a failed map has no bar. With many maps the bars carry the rows' numbers in the table.",
    );
    page.table(table);
    files.push(("summary.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// Two bar panels side by side, a row per map.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, bars: &[SummaryBar]) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(w / 2);
    let rmse = Panel {
        title: format!("{title}: efficiency RMSE"),
        x_label: "efficiency RMSE [pp]",
        values: bars.iter().map(|b| b.efficiency_rmse_pct_points).collect(),
        color: SERIES[1],
        start: 0.0,
        with_caveats: true,
    };
    draw_panel(&left, bars, &rmse)?;
    // Peak efficiencies differ by points near the top: the axis starts below the lowest.
    let peak: Vec<Option<f64>> = bars.iter().map(|b| b.peak_efficiency_pct).collect();
    let low = peak.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let start = if low.is_finite() { (low - 5.0).clamp(0.0, 100.0).floor() } else { 0.0 };
    let peak = Panel {
        title: "measured peak efficiency".to_owned(),
        x_label: "efficiency [%]",
        values: peak,
        color: SERIES[0],
        start,
        with_caveats: false,
    };
    draw_panel(&right, bars, &peak)
}

/// One bar panel: a value per map.
struct Panel {
    title: String,
    x_label: &'static str,
    values: Vec<Option<f64>>,
    color: RGBColor,
    /// Where the bars start (the axis's low end).
    start: f64,
    /// The caveat count beside each value.
    with_caveats: bool,
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bars: &[SummaryBar],
    p: &Panel,
) -> DrawResult {
    let (start, color, values) = (p.start, p.color, &p.values);
    let top = values.iter().flatten().copied().fold(start, f64::max);
    let axes = Axes {
        title: p.title.clone(),
        x_label: p.x_label.to_owned(),
        y_label: String::new(),
        x: (start, start + 1.15 * (top - start).max(1e-9)),
        y: (0.0, bars.len().max(1) as f64),
        legend: LegendAt::UpperRight,
        y_counts: false,
    };
    let mut chart = crate::charts::cartesian_without_y_labels(area, &axes)?;
    let label = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(HPos::Left, VPos::Center));
    // Room for a label over each bar; with too many maps, their numbers only (the table's).
    let row_px = f64::from(area.dim_in_pixel().1) * 0.8 / bars.len().max(1) as f64;
    let named = row_px >= 2.0 * f64::from(LABEL);
    for (k, (bar, value)) in bars.iter().zip(values).enumerate() {
        let name = if named { bar.name.clone() } else { format!("{}", k + 1) };
        // The first map on top.
        let y = (bars.len() - 1 - k) as f64;
        match value {
            Some(v) => {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(start, y + 0.12), (*v, y + 0.5)],
                        color.filled(),
                    )))
                    .map_err(err)?;
                let caveats = bar
                    .caveats
                    .filter(|_| p.with_caveats)
                    .map_or_else(String::new, |c| format!(", {c} caveat{}", if c == 1 { "" } else { "s" }));
                chart
                    .draw_series(std::iter::once(Text::new(
                        if named { format!("{name} — {v:.2}{caveats}") } else { name.clone() },
                        (start, y + 0.75),
                        label.clone(),
                    )))
                    .map_err(err)?;
            }
            None => {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{name} — failed"),
                        (start, y + 0.5),
                        label.clone().color(&FLAG),
                    )))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// The figure of the many-runs summary.
const RUNS_FIGURE: &str = "runs.png";

/// The summary of many simulations (`summary.html`): a bar of each run's consumption [Wh/km]
/// (`None`: it failed) and the table of every run.
pub fn runs_summary_report(
    title: &str,
    table: &Table,
    runs: &[(String, Option<f64>)],
) -> Result<ReportFiles, ReportError> {
    let bars: Vec<SummaryBar> =
        runs.iter().map(|(name, _)| SummaryBar { name: name.clone(), ..SummaryBar::default() }).collect();
    let panel = Panel {
        title: format!("{title}: consumption"),
        x_label: "consumption [Wh/km]",
        values: runs.iter().map(|(_, v)| *v).collect(),
        color: SERIES[0],
        start: 0.0,
        with_caveats: false,
    };
    let mut files = vec![
        (RUNS_FIGURE.to_owned(), render::png(RUNS_FIGURE, |root| draw_runs(root, &bars, &panel))?),
        (
            svg_name(RUNS_FIGURE),
            render::svg(RUNS_FIGURE, |root| draw_runs(root, &bars, &panel))?.into_bytes(),
        ),
    ];
    push_font(&mut files);
    let mut page = html::Page::new(title);
    page.figure(
        RUNS_FIGURE,
        &svg_name(RUNS_FIGURE),
        "Each run's battery consumption over its cycle (lower is better); a run that failed has no bar. Whether each followed the cycle's trace is in the table.",
    );
    page.table(table);
    files.push(("summary.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

fn draw_runs<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bars: &[SummaryBar],
    panel: &Panel,
) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    draw_panel(root, bars, panel)
}
