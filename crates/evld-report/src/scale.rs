//! `evld scale`'s page: its verdict (the factors, the envelopes' peak torque, top speed and
//! power before and after), the source and the scaled motor's efficiency maps on the same
//! bands (equal at corresponding points), and the coefficients.

use crate::bands::Bands;
use crate::charts::{Axes, DrawResult, LegendAt, err};
use crate::envelope::DrawnEnvelope;
use crate::error::ReportError;
use crate::field::Field;
use crate::iso_map::{IsoLayer, iso_panel};
use crate::table::Table;
use crate::verdict::Verdict;
use crate::{ReportFiles, html, push_font, render, svg_name};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One motor's efficiency map.
#[derive(Debug, Clone)]
pub struct MotorMap {
    /// The figure's title.
    pub title: String,
    /// Efficiency [%] over speed [rpm] × torque [N·m].
    pub field: Field,
    /// The envelope (speed [rpm], max torque [N·m]).
    pub envelope: Vec<(f64, f64)>,
}

/// What the scale page shows.
#[derive(Debug, Clone)]
pub struct ScaleReport {
    /// The page's title.
    pub title: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The source motor's map, then the scaled one's.
    pub maps: [MotorMap; 2],
    /// The coefficients before and after.
    pub table: Table,
}

/// index.html, the two figures (PNG and SVG) and the font.
pub fn scale_report(report: &ScaleReport) -> Result<ReportFiles, ReportError> {
    // One band scale for both maps: the efficiencies are equal at corresponding points.
    let (lo, hi) = report
        .maps
        .iter()
        .flat_map(inside)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    // From a whole percent: near standstill the efficiency runs down to about 0.
    let bands = Bands::efficiency(lo.floor(), hi);
    let mut files = Vec::new();
    let mut page = html::Page::new(&report.title);
    page.verdict(&report.verdict);
    for (k, map) in report.maps.iter().enumerate() {
        let name = if k == 0 { "source_efficiency_map.png" } else { "scaled_efficiency_map.png" };
        files.push((name.to_owned(), render::png(name, |root| draw(root, map, &bands))?));
        files.push((svg_name(name), render::svg(name, |root| draw(root, map, &bands))?.into_bytes()));
        page.figure(
            name,
            &svg_name(name),
            "The motor's efficiency in both quadrants up to its envelope, on bands shared by the two maps: the scaled motor has the source's efficiency at the corresponding point (torque × s_T, speed × s_ω).",
        );
    }
    page.table(&report.table);
    push_font(&mut files);
    files.push(("index.html".to_owned(), page.finish().into_bytes()));
    Ok(files)
}

/// The field's values under its envelope.
fn inside(map: &MotorMap) -> impl Iterator<Item = f64> + '_ {
    let f = &map.field;
    let nx = f.speeds_rpm.len().max(1);
    let drawn = DrawnEnvelope::new(&map.envelope);
    f.values.iter().enumerate().filter_map(move |(k, &v)| {
        let (n, t) = (f.speeds_rpm[k % nx], f.torques_nm[k / nx]);
        (v.is_finite() && v > 0.0 && drawn.contains(n, t)).then_some(v)
    })
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, map: &MotorMap, bands: &Bands) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let top = map.envelope.last().map_or(1.0, |e| e.0);
    let peak = map.envelope.iter().map(|e| e.1).fold(0.0, f64::max);
    let axes = Axes {
        title: map.title.clone(),
        x_label: "speed [rpm]".to_owned(),
        y_label: "torque [N·m]".to_owned(),
        x: (0.0, top),
        y: (-1.05 * peak, 1.05 * peak),
        legend: LegendAt::UpperRight,
        y_counts: false,
    };
    let layer = IsoLayer {
        field: &map.field,
        bands,
        labels: true,
        envelope: &map.envelope,
        generating: true,
        points: &[],
        marks: Vec::new(),
        overlays: &[],
        measured: &[],
        dashed: None,
        dots: &[],
    };
    iso_panel(root, &axes, &layer, "efficiency [%]")
}
