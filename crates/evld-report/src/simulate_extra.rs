//! The simulate report's two composite figures: the operating points over the motor's
//! iso-efficiency map (ADVISOR style, sized by the time spent), and where the cycle's energy
//! went (stacked bars).

use crate::bands::{Bands, band_bar};
use crate::charts::{Axes, DrawResult, LegendAt, Series, SeriesStyle, err};
use crate::envelope::DrawnEnvelope;
use crate::iso_map::{IsoLayer, iso_plot};
use crate::simulate_data::SimulateReport;
use crate::style::{FAMILY, FLAG, LABEL, LIMIT, SERIES};
use evld_sim::units::{J_PER_KWH, J_PER_WH};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Operating points over the motor's iso-efficiency bands, within the envelope in both
/// quadrants, with the limit lines; each point sized by the time spent near it (the plane in
/// 48 × 32 cells, area ∝ seconds); limited steps marked.
pub fn torque_speed_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &SimulateReport,
    axes: &Axes,
) -> DrawResult {
    let s = &r.series;
    let field = &r.efficiency_field;
    let nx = field.speeds_rpm.len().max(1);
    let drawn = DrawnEnvelope::new(&r.envelope);
    let inside = |n: f64, t: f64| drawn.contains(n, t);
    let (lo, hi) = field
        .values
        .iter()
        .enumerate()
        .filter(|&(k, v)| v.is_finite() && inside(field.speeds_rpm[k % nx], field.torques_nm[k / nx]))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, &v)| (a.min(v), b.max(v)));
    let bands = Bands::efficiency(lo, hi);
    let (w, _) = root.dim_in_pixel();
    let (plot, bar) = root.split_horizontally(w.saturating_sub(crate::bands::bar_px(&bands)));
    let limit = |sign: f64| Series {
        label: if sign > 0.0 { "limit line".into() } else { String::new() },
        points: r.torque_limit.iter().map(|&(n, t)| (n, sign * t)).collect(),
        color: LIMIT,
        style: SeriesStyle::Dashed,
    };
    let envelope = |sign: f64| Series {
        label: if sign > 0.0 { "envelope (both quadrants)".into() } else { String::new() },
        points: r.envelope.iter().map(|&(n, t)| (n, sign * t)).collect(),
        color: LIMIT,
        style: SeriesStyle::Line(3),
    };
    let flagged: Vec<(f64, f64)> = s
        .shaft_rpm
        .iter()
        .zip(&s.torque_nm)
        .zip(&s.limit_flag)
        .filter(|(_, f)| **f != 0)
        .map(|((&n, &t), _)| (n, t))
        .collect();
    let overlays = [
        envelope(1.0),
        envelope(-1.0),
        limit(1.0),
        limit(-1.0),
        Series {
            label: "motor at its limit".into(),
            points: flagged,
            color: FLAG,
            style: SeriesStyle::Points(5),
        },
    ];
    let (dwell, standstill_s) = dwell_cells(r, axes);
    let most = dwell.iter().map(|d| d.2).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let dots: Vec<((f64, f64), i32)> = dwell
        .iter()
        .map(|&(n, t, seconds)| ((n, t), (3.0 + 15.0 * (seconds / most).sqrt()).round() as i32))
        .collect();
    let mut overlays = overlays.to_vec();
    overlays.push(Series {
        label: format!("time spent (area ∝ s, largest {most:.0} s; standstill {standstill_s:.0} s left out)"),
        points: Vec::new(),
        color: DWELL,
        style: SeriesStyle::Points(8),
    });
    // The legend goes in the corner covering the fewest dots, limit points and lines; the
    // contour labels keep clear of the dots.
    let layer = IsoLayer {
        field,
        bands: &bands,
        labels: true,
        envelope: &r.envelope,
        generating: true,
        points: &[],
        marks: Vec::new(),
        overlays: &overlays,
        measured: &[],
        dashed: None,
        dots: &dots,
    };
    let mut chart = iso_plot(&plot, &Axes { legend: LegendAt::Auto, ..axes.clone() }, &layer)?;
    mirrored_label(&mut chart, r, axes)?;
    band_bar(&bar, &bands, "motor efficiency [%]")
}

/// A note in the mirrored quadrant, when its losses are the other's mirror image.
pub(crate) fn mirrored_label<DB: DrawingBackend>(
    chart: &mut crate::charts::Plane<'_, DB>,
    r: &SimulateReport,
    axes: &Axes,
) -> DrawResult {
    let Some(quadrant) = &r.mirrored_quadrant else { return Ok(()) };
    let (x, y) = (axes.x.0 + 0.03 * (axes.x.1 - axes.x.0), axes.y.0 + 0.04 * (axes.y.1 - axes.y.0));
    let (x, y) = if quadrant == "generating" { (x, y) } else { (x, axes.y.1 - 0.1 * (axes.y.1 - axes.y.0)) };
    let font = (FAMILY, LABEL).into_font().color(&FLAG).pos(Pos::new(HPos::Left, VPos::Bottom));
    chart
        .draw_series(std::iter::once(Text::new(
            format!("{quadrant}: mirrored from the other quadrant's fit, not measured"),
            (x, y),
            font,
        )))
        .map_err(err)?;
    Ok(())
}

/// The time-spent dots' colour.
const DWELL: RGBColor = crate::iso_map::DOT;

/// (cell centre speed, cell centre torque, seconds spent) of the cells the run visits with
/// the shaft turning, and the seconds at standstill (left out: no efficiency there, and
/// they would set the dots' scale).
fn dwell_cells(r: &SimulateReport, axes: &Axes) -> (Vec<(f64, f64, f64)>, f64) {
    const NX: usize = 48;
    const NY: usize = 32;
    let s = &r.series;
    let (dx, dy) = ((axes.x.1 - axes.x.0) / NX as f64, (axes.y.1 - axes.y.0) / NY as f64);
    let mut seconds = vec![0.0; NX * NY];
    let mut standstill_s = 0.0;
    for k in 0..s.time_s.len() {
        let dt = s.time_s.get(k + 1).map_or(0.0, |next| next - s.time_s[k]);
        let (n, t) = (s.shaft_rpm[k], s.torque_nm[k]);
        if !(n.is_finite() && t.is_finite()) || dt <= 0.0 {
            continue;
        }
        if n.abs() < 1e-9 {
            standstill_s += dt;
            continue;
        }
        let i = (((n - axes.x.0) / dx).floor().max(0.0) as usize).min(NX - 1);
        let j = (((t - axes.y.0) / dy).floor().max(0.0) as usize).min(NY - 1);
        seconds[j * NX + i] += dt;
    }
    let cells = (0..NX * NY)
        .filter(|&k| seconds[k] > 0.0)
        .map(|k| {
            let (i, j) = (k % NX, k / NX);
            (axes.x.0 + (i as f64 + 0.5) * dx, axes.y.0 + (j as f64 + 0.5) * dy, seconds[k])
        })
        .collect();
    (cells, standstill_s)
}

/// A bar's segment: (energy [Wh], colour, legend name).
type Segment<'a> = (f64, RGBColor, &'a str);

/// The longest bar's energy [Wh] from which the bars are in kWh: a long run's six-digit Wh
/// (121122.6) ran out of the bars' panel into the legend.
const KWH_FROM_WH: f64 = 10_000.0;

/// Where the cycle's energy went, as stacked horizontal bars (bottom to top): the wheels'
/// work (net and braking), the shaft's by direction, the transmission's loss, the motor's
/// shaft work and each loss term, its losses by quadrant (motoring, generating, idle), and the battery's energy (net and
/// regenerated). The axis ends at the longest bar; the values are in the legend beside it,
/// in Wh to 0.1, or in kWh to 0.01 once a bar reaches [`KWH_FROM_WH`]; each bar's label
/// writes its unit once, at the end, to stay within the bars' panel.
pub fn energy_chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: &SimulateReport) -> DrawResult {
    let e = &r.energy;
    let longest_wh = [
        (e.wheel_traction_wh - e.wheel_braking_wh).max(0.0) + e.wheel_braking_wh,
        e.motoring_shaft_wh + e.generating_shaft_wh,
        e.motoring_loss_wh + e.generating_loss_wh + e.idle_loss_wh,
        e.battery_drawn_wh,
        e.shaft_work_wh
            + e.base_loss_wh
            + e.copper_loss_wh
            + e.iron_loss_wh
            + e.windage_loss_wh
            + e.other_loss_wh,
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let (unit, wh_per_unit, decimals) =
        if longest_wh >= KWH_FROM_WH { ("kWh", J_PER_KWH / J_PER_WH, 2) } else { ("Wh", 1.0, 1) };
    // An energy [Wh] in the chart's unit, and as written.
    let v = |wh: f64| wh / wh_per_unit;
    let q = |wh: f64| format!("{:.*}", decimals, v(wh));
    let net = e.battery_drawn_wh - e.battery_regenerated_wh;
    let terms = [
        (v(e.base_loss_wh), SERIES[4], "base loss"),
        (v(e.copper_loss_wh), SERIES[1], "copper loss"),
        (v(e.iron_loss_wh), SERIES[2], "iron loss"),
        (v(e.windage_loss_wh), SERIES[3], "windage loss"),
        (v(e.other_loss_wh), SERIES[5], "loss (not split)"),
    ];
    let mut motor = vec![(v(e.shaft_work_wh), SERIES[0], "shaft work, net")];
    motor.extend(terms.iter().copied().filter(|l| l.0.abs() > 1e-9 / wh_per_unit));
    let motor_total = q(motor.iter().map(|m| m.0).sum::<f64>() * wh_per_unit);
    let rows: Vec<(String, Vec<Segment<'_>>)> = vec![
        (
            format!("wheels: driving {}, braking {} {unit}", q(e.wheel_traction_wh), q(e.wheel_braking_wh)),
            vec![
                (v(e.wheel_traction_wh - e.wheel_braking_wh), RGBColor(110, 110, 110), "wheel work, net"),
                (v(e.wheel_braking_wh), RGBColor(200, 200, 200), "wheel work, braking"),
            ],
        ),
        (
            format!("transmission: loss {} {unit}", q(e.transmission_loss_wh)),
            vec![(v(e.transmission_loss_wh), RGBColor(150, 110, 60), "transmission loss")],
        ),
        (
            format!(
                "shaft: motoring {}, generating {} {unit}",
                q(e.motoring_shaft_wh),
                q(e.generating_shaft_wh)
            ),
            vec![
                (v(e.motoring_shaft_wh), RGBColor(0, 70, 120), "shaft work, motoring"),
                (v(e.generating_shaft_wh), RGBColor(150, 130, 190), "shaft work, generating"),
            ],
        ),
        (
            format!(
                "losses: motoring {}, generating {}, idle {} {unit}",
                q(e.motoring_loss_wh),
                q(e.generating_loss_wh),
                q(e.idle_loss_wh)
            ),
            vec![
                (v(e.motoring_loss_wh), RGBColor(190, 80, 40), "loss while motoring"),
                (v(e.generating_loss_wh), RGBColor(240, 170, 120), "loss while generating"),
                (v(e.idle_loss_wh), RGBColor(170, 170, 120), "loss at no power (idle)"),
            ],
        ),
        (format!("motor: net shaft work + losses = {motor_total} {unit}"), motor),
        (
            format!(
                "battery: drawn {} = net {} + regenerated {} {unit}",
                q(e.battery_drawn_wh),
                q(net),
                q(e.battery_regenerated_wh)
            ),
            vec![
                (v(net), RGBColor(40, 40, 40), "battery, net"),
                (v(e.battery_regenerated_wh), RGBColor(150, 210, 190), "regenerated"),
            ],
        ),
    ];
    let total =
        rows.iter().map(|(_, segs)| segs.iter().map(|s| s.0.max(0.0)).sum::<f64>()).fold(0.0, f64::max);
    // The bars on the left, their legend (with the values) in a panel beside them.
    let (w, _) = root.dim_in_pixel();
    let (plot, side) = root.split_horizontally(w * 64 / 100);
    let axes = Axes {
        title: crate::simulate_data::titled("Energy over the cycle", r),
        x_label: format!("energy [{unit}]"),
        y_label: String::new(),
        x: (0.0, 1.04 * total.max(1e-9)),
        y: (0.0, rows.len() as f64),
        legend: LegendAt::UpperRight,
        y_counts: false,
    };
    let mut chart = crate::charts::cartesian_without_y_labels(&plot, &axes)?;
    let label_font = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(HPos::Left, VPos::Bottom));
    let mut entries: Vec<(RGBColor, String)> = Vec::new();
    for (row, (label, segments)) in rows.iter().enumerate() {
        let y = row as f64;
        let mut x = 0.0;
        for &(value, color, name) in segments {
            let width = value.max(0.0);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x, y + 0.08), (x + width, y + 0.62)],
                    color.filled(),
                )))
                .map_err(err)?;
            x += width;
            if !entries.iter().any(|(_, l)| l.starts_with(name)) {
                entries.push((color, format!("{name} {value:.decimals$} {unit}")));
            }
        }
        chart
            .draw_series(std::iter::once(Text::new(label.clone(), (0.0, y + 0.66), label_font.clone())))
            .map_err(err)?;
    }
    let font = (FAMILY, LABEL).into_font().color(&LIMIT).pos(Pos::new(HPos::Left, VPos::Center));
    let step = i32::try_from(LABEL).unwrap_or(33) + 10;
    for (k, (color, text)) in entries.iter().enumerate() {
        let y = 110 + step * i32::try_from(k).unwrap_or(0);
        side.draw(&Rectangle::new([(16, y - 10), (44, y + 10)], color.filled())).map_err(err)?;
        side.draw(&Text::new(text.clone(), (54, y), font.clone())).map_err(err)?;
    }
    Ok(())
}
