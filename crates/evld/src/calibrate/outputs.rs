//! The calibration's files: fit.json, loss_map.csv, the datasheets and the fitted-model grid.

use super::inputs::CalibrationRun;
use crate::error::{Error, Result};
use evld_fit::Calibration;
use evld_io::units::{frac_to_pct, radps_to_rpm, rpm_to_radps};
use evld_io::{GridDatasheet, push_fixed};
use evld_report::{Field, ModelGrid};
/// loss_map.csv: one row per used point, written straight to its file by the returned
/// function (a million-point map makes a ~65 MB table: it is never held in memory). A second
/// thread formats blocks of rows while this one writes the previous block.
pub(crate) fn loss_map_csv<'a>(
    run: &'a CalibrationRun,
    fit: &'a Calibration,
) -> impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()> + 'a {
    /// Rows per formatted block (about 1 MB).
    const BLOCK_ROWS: usize = 16_384;
    let format_block = move |points: &[evld_fit::LossPoint]| {
        let mut text: Vec<u8> = Vec::with_capacity(points.len() * 80);
        for p in points {
            let f = fit.fitted_point(p);
            for (i, v) in [radps_to_rpm(p.shaft_speed_radps), p.torque_nm, frac_to_pct(p.efficiency_frac)]
                .into_iter()
                .enumerate()
            {
                if i > 0 {
                    text.push(b',');
                }
                push_fixed(&mut text, v, 4);
            }
            text.push(b',');
            text.extend_from_slice(f.region.as_str().as_bytes());
            for v in [p.loss_w, f.fitted_loss_w, f.fitted_minus_sem_w, frac_to_pct(f.fitted_efficiency_frac)]
            {
                text.push(b',');
                push_fixed(&mut text, v, 4);
            }
            text.push(b'\n');
        }
        text
    };
    move |w| {
        w.write_all(b"speed_rpm,torque_nm,efficiency_pct,region,sem_loss_w,fitted_loss_w,fitted_minus_sem_w,fitted_efficiency_pct\n")?;
        let points = &run.loss_map.points;
        if points.len() <= BLOCK_ROWS {
            return w.write_all(&format_block(points));
        }
        std::thread::scope(|scope| {
            // Blocks are formatted in parallel a window at a time on a second thread while
            // this one writes; at most two windows wait, so memory stays a few MB.
            let (sender, receiver) = std::sync::mpsc::sync_channel::<Vec<Vec<u8>>>(2);
            scope.spawn(move || {
                use rayon::prelude::*;
                let blocks: Vec<&[evld_fit::LossPoint]> = points.chunks(BLOCK_ROWS).collect();
                for window in blocks.chunks(4) {
                    let texts = window.par_iter().map(|b| format_block(b)).collect();
                    if sender.send(texts).is_err() {
                        break; // the writer stopped on an error
                    }
                }
            });
            for texts in receiver {
                for text in texts {
                    w.write_all(&text)?;
                }
            }
            Ok(())
        })
    }
}

/// The fitted model's efficiency [%] and loss [W] on a fine regular grid over the
/// envelope's rectangle (201 speeds from 0 to the top speed, 151 torques a quadrant up to the
/// peak): the report's iso-line maps. Evaluated beyond the envelope too (drawing masks it
/// there), so bands end exactly on the envelope; below 0 % (a loss above the braking power)
/// reads as 0 %.
pub(crate) fn fitted_fields(run: &CalibrationRun, fit: &Calibration) -> (Field, Field) {
    const SPEEDS: u32 = 200;
    const TORQUES: i32 = 150;
    let max_rpm = radps_to_rpm(run.envelope.max_speed_radps());
    let peak_nm = run.envelope.peak_torque_nm();
    let generating = run.loss_map.points.iter().any(|p| p.torque_nm < 0.0);
    let speeds_rpm: Vec<f64> = (0..=SPEEDS).map(|i| max_rpm * f64::from(i) / f64::from(SPEEDS)).collect();
    let first = if generating { -TORQUES } else { 0 };
    let torques_nm: Vec<f64> =
        (first..=TORQUES).map(|j| peak_nm * f64::from(j) / f64::from(TORQUES)).collect();
    let nodes = || torques_nm.iter().flat_map(|&t| speeds_rpm.iter().map(move |&n| (t, rpm_to_radps(n))));
    let efficiency = nodes().map(|(t, w)| frac_to_pct(fit.efficiency_frac(t, w)).max(0.0)).collect();
    let loss = nodes().map(|(t, w)| fit.loss_w(t, w)).collect();
    let field = |values| Field {
        speeds_rpm: speeds_rpm.clone(),
        torques_nm: torques_nm.clone(),
        values,
        outlines: Vec::new(),
    };
    (field(efficiency), field(loss))
}

/// Round steps from `from` to `to` (both included: the ends are added when they are not on
/// the steps), `step` apart.
pub(crate) fn steps_covering(from: f64, to: f64, step: f64) -> Vec<f64> {
    let mut values = Vec::new();
    let first = (from / step + 1e-9).ceil() as i64;
    if from < first as f64 * step - 1e-9 * step {
        values.push(from);
    }
    let mut k = first;
    while (k as f64) * step <= to + 1e-9 * step {
        values.push(k as f64 * step);
        k += 1;
    }
    if values.last().is_none_or(|&v| v < to - 1e-9 * step) {
        values.push(to);
    }
    values
}

/// The datasheets' grid: speeds [rpm] from the map's lowest to its highest speed (or the
/// envelope's top speed, whichever is higher), torques [N·m] up to the envelope's peak (and
/// down to minus it with a generating quadrant), `speed_step_rpm` and `torque_step_nm` apart
/// (default: round steps of about 1/24 and 1/20 of the ranges); the exact ends are rows and
/// columns of their own.
pub(crate) fn datasheet_grid(
    run: &CalibrationRun,
    fit: &Calibration,
    speed_step_rpm: Option<f64>,
    torque_step_nm: Option<f64>,
) -> Result<ModelGrid> {
    let speeds = run.loss_map.points.iter().map(|p| radps_to_rpm(p.shaft_speed_radps));
    let lowest_rpm = speeds.clone().fold(f64::INFINITY, f64::min);
    let highest_rpm = speeds.fold(radps_to_rpm(run.envelope.max_speed_radps()), f64::max);
    let lowest_rpm = if lowest_rpm.is_finite() { lowest_rpm } else { 0.0 };
    let speed_step = speed_step_rpm.unwrap_or_else(|| nice_step(highest_rpm / 24.0));
    let peak =
        run.loss_map.points.iter().map(|p| p.torque_nm.abs()).fold(run.envelope.peak_torque_nm(), f64::max);
    let torque_step = torque_step_nm.unwrap_or_else(|| nice_step(peak / 20.0));
    let (speeds, torques) = grid_cells(lowest_rpm, highest_rpm, speed_step, peak, torque_step);
    if speeds * torques > MAX_GRID_CELLS {
        return Err(Error::Invalid(format!(
            "the datasheet grid (--grid-step-rpm {speed_step}, --grid-step-nm {torque_step}) would be {speeds:.3e} speeds × {torques:.3e} torques, more than {MAX_GRID_CELLS:e} cells: give coarser steps"
        )));
    }
    let speeds_rpm: Vec<f64> =
        steps_covering(lowest_rpm, highest_rpm, speed_step).into_iter().filter(|&n| n > 0.0).collect();
    let positive: Vec<f64> =
        steps_covering(torque_step.min(peak), peak, torque_step).into_iter().filter(|&t| t > 0.0).collect();
    let generating = run.loss_map.points.iter().any(|p| p.torque_nm < 0.0);
    let mut torques_nm: Vec<f64> =
        if generating { positive.iter().rev().map(|t| -t).collect() } else { Vec::new() };
    torques_nm.extend(&positive);
    Ok(model_on(run, fit, speeds_rpm, torques_nm))
}

/// The most cells of the fitted model's datasheet grid (each axis also a spreadsheet's row or
/// column count: 10⁶ keeps both within a workbook's limits).
const MAX_GRID_CELLS: f64 = 1e6;

/// The datasheet grid's speed and torque counts for these ranges and steps, before any is
/// built (both quadrants' torques).
fn grid_cells(
    lowest_rpm: f64,
    highest_rpm: f64,
    speed_step: f64,
    peak_nm: f64,
    torque_step: f64,
) -> (f64, f64) {
    (((highest_rpm - lowest_rpm) / speed_step).ceil() + 2.0, 2.0 * (peak_nm / torque_step).ceil() + 1.0)
}

/// The fitted model on a grid of speeds [rpm] and torques [N·m], blank above the envelope.
pub(crate) fn model_on(
    run: &CalibrationRun,
    fit: &Calibration,
    speeds_rpm: Vec<f64>,
    torques_nm: Vec<f64>,
) -> ModelGrid {
    let speeds_radps = speeds_rpm.iter().map(|&n| rpm_to_radps(n)).collect();
    let grid = fit.grid(&run.envelope, speeds_radps, torques_nm);
    // Rounded as a datasheet: 0.01 % and 0.1 W; no efficiency where the loss exceeds the power.
    let rows = |cells: &[Vec<Option<f64>>], f: &dyn Fn(f64) -> Option<f64>| -> Vec<Vec<Option<f64>>> {
        cells.iter().map(|row| row.iter().map(|c| c.and_then(f)).collect()).collect()
    };
    let efficiency_pct =
        rows(&grid.efficiency_frac, &|eta| (eta > 0.0).then(|| (frac_to_pct(eta) * 100.0).round() / 100.0));
    let loss_w = rows(&grid.loss_w, &|l| Some((l * 10.0).round() / 10.0));
    let torques_nm = grid.torque_nm;
    ModelGrid { speeds_rpm, torques_nm, loss_w, efficiency_pct }
}

/// The thesis's two datasheets of the fitted model: (efficiency sheet, loss sheet).
pub(crate) fn datasheets(run: &CalibrationRun, fit: &Calibration) -> Result<(GridDatasheet, GridDatasheet)> {
    let g = datasheet_grid(run, fit, run.given.grid_step_rpm, run.given.grid_step_nm)?;
    Ok((
        GridDatasheet {
            sheet: "Motor_Efficiency_map".into(),
            corner: "efficiency [%] | speed [rpm] \\ torque [Nm]".into(),
            speeds_rpm: g.speeds_rpm.clone(),
            torques_nm: g.torques_nm.clone(),
            cells: g.efficiency_pct,
        },
        GridDatasheet {
            sheet: "Power_loss_map".into(),
            corner: "loss [W] | speed [rpm] \\ torque [Nm]".into(),
            speeds_rpm: g.speeds_rpm,
            torques_nm: g.torques_nm,
            cells: g.loss_w,
        },
    ))
}

/// A round step (1, 2, 2.5 or 5 × 10^k) near `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    let exp = raw.log10().floor();
    let base = 10f64.powf(exp);
    let f = raw / base;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}
