//! The fitted model as a Simulink 2-D Lookup Table: torque [N·m] × speed [rad/s]
//! breakpoints over the envelope's whole range in both quadrants, table data of loss [W] and
//! efficiency, and the envelope as its own 1-D table (so that a model can saturate at it);
//! as CSV files or one xlsx workbook.

use super::ExportHeader;
use evld_fit::FitModel;
use evld_fit::FittedLosses;
use evld_io::units::radps_to_rpm;
use evld_io::{IoError, Sheet, SheetCell, sheets_xlsx};
use evld_sim::{Interpolation, motor_efficiency_frac};
use std::fmt::Write as _;
use std::path::Path;

/// The grid's steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LutGrid {
    /// Speed step [rad/s].
    pub speed_step_radps: f64,
    /// Torque step [N·m].
    pub torque_step_nm: f64,
}

/// The lookup table.
#[derive(Debug, Clone, PartialEq)]
pub struct LookupTable {
    /// Speed breakpoints [rad/s]: 0, step, …, the envelope's top speed.
    pub speed_radps: Vec<f64>,
    /// Torque breakpoints [N·m]: −T_peak … 0 … T_peak.
    pub torque_nm: Vec<f64>,
    /// Loss [W], `loss_w[torque][speed]`; beyond the envelope, the loss at the envelope's
    /// torque at that speed.
    pub loss_w: Vec<Vec<f64>>,
    /// Efficiency [fraction] (0 where no power flows), `efficiency[torque][speed]`; beyond
    /// the envelope, the efficiency at the envelope's torque at that speed.
    pub efficiency: Vec<Vec<f64>>,
    /// The envelope: (speed [rad/s], max torque [N·m]).
    pub envelope: Vec<(f64, f64)>,
}

/// Breakpoints from 0 to `top` by `step`, `top` included (the last step shorter).
fn breakpoints(top: f64, step: f64) -> Vec<f64> {
    let n = (top / step).ceil() as usize;
    (0..=n).map(|i| (i as f64 * step).min(top)).fold(Vec::new(), |mut v, x| {
        if v.last().is_none_or(|&last| x > last) {
            v.push(x);
        }
        v
    })
}

impl LookupTable {
    /// The table of `model` (evaluated through `losses`) on `grid`.
    ///
    /// # Errors
    /// When a step is not a finite number above 0 or the grid would exceed 10⁶ cells.
    pub fn new(model: &FitModel, losses: &FittedLosses, grid: LutGrid) -> Result<Self, String> {
        let steps = [
            ("--grid-step-rpm", grid.speed_step_radps, evld_io::units::radps_to_rpm(grid.speed_step_radps)),
            ("--grid-step-nm", grid.torque_step_nm, grid.torque_step_nm),
        ];
        for (flag, step, written) in steps {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("{flag} {written}: must be a finite number above 0"));
            }
        }
        let top_speed = model.envelope.speed_radps.iter().copied().fold(0.0, f64::max);
        let peak_torque = model.envelope.max_torque_nm.iter().copied().fold(0.0, f64::max);
        // The grid's size from the steps, before any breakpoint is built.
        let (speeds, torques) = (
            (top_speed / grid.speed_step_radps).ceil() + 1.0,
            2.0 * (peak_torque / grid.torque_step_nm).ceil() + 1.0,
        );
        if speeds * torques > 1e6 {
            return Err(format!(
                "the envelope runs to {} rpm and {} N·m: at steps of {} rpm and {} N·m that is {speeds:.3e} speeds × {torques:.3e} torques, over 10⁶ cells: take larger steps (--grid-step-rpm, --grid-step-nm)",
                evld_sim::number_text(evld_io::units::radps_to_rpm(top_speed)),
                evld_sim::number_text(peak_torque),
                evld_sim::number_text(evld_io::units::radps_to_rpm(grid.speed_step_radps)),
                evld_sim::number_text(grid.torque_step_nm)
            ));
        }
        let speed_radps = breakpoints(top_speed, grid.speed_step_radps);
        let positive = breakpoints(peak_torque, grid.torque_step_nm);
        let torque_nm: Vec<f64> =
            positive.iter().rev().skip(1).map(|t| -t).chain(positive.iter().copied()).collect();
        let envelope_model = model.motor_envelope().map_err(|e| e.to_string())?;
        // A cell beyond the envelope holds the value at the envelope's torque at its speed
        // (same sign): the model is certified under the envelope, never extrapolated past it.
        let at = |t: f64, w: f64| {
            let limit = envelope_model.torque_at(w, Interpolation::Linear);
            t.clamp(-limit, limit)
        };
        let loss_w: Vec<Vec<f64>> = torque_nm
            .iter()
            .map(|&t| speed_radps.iter().map(|&w| losses.loss_w(at(t, w), w)).collect())
            .collect();
        let efficiency = torque_nm
            .iter()
            .zip(&loss_w)
            .map(|(&t, row)| {
                speed_radps
                    .iter()
                    .zip(row)
                    .map(|(&w, &l)| motor_efficiency_frac(at(t, w) * w, l).unwrap_or(0.0))
                    .collect()
            })
            .collect();
        let envelope = model
            .envelope
            .speed_radps
            .iter()
            .copied()
            .zip(model.envelope.max_torque_nm.iter().copied())
            .collect();
        Ok(Self { speed_radps, torque_nm, loss_w, efficiency, envelope })
    }
}

fn comment_block(header: &ExportHeader, what: &str) -> String {
    let mut s = format!("# {what}\n");
    for line in header.lines() {
        let _ = writeln!(s, "# {line}");
    }
    s
}

fn matrix_csv(table: &LookupTable, cells: &[Vec<f64>], header: &ExportHeader, what: &str) -> String {
    let mut s = comment_block(header, what);
    s.push_str("torque_nm\\speed_radps");
    for w in &table.speed_radps {
        let _ = write!(s, ",{}", super::number(*w));
    }
    s.push('\n');
    for (t, row) in table.torque_nm.iter().zip(cells) {
        s.push_str(&super::number(*t));
        for v in row {
            let _ = write!(s, ",{}", super::number(*v));
        }
        s.push('\n');
    }
    s
}

/// The CSV files of the table, by file name: `loss_w.csv` and `efficiency.csv` (rows torque,
/// columns speed, the breakpoints in the first row and column), `speed_breakpoints.csv`
/// (rad/s and rpm), `torque_breakpoints.csv`, `envelope.csv`.
pub fn lut_csv_files(table: &LookupTable, header: &ExportHeader) -> Vec<(String, String)> {
    let mut speeds = comment_block(header, "Speed breakpoints of the lookup table.");
    speeds.push_str("speed_radps,speed_rpm\n");
    for w in &table.speed_radps {
        let _ = writeln!(speeds, "{},{}", super::number(*w), super::number(radps_to_rpm(*w)));
    }
    let mut torques = comment_block(header, "Torque breakpoints of the lookup table (negative generating).");
    torques.push_str("torque_nm\n");
    for t in &table.torque_nm {
        let _ = writeln!(torques, "{}", super::number(*t));
    }
    let mut envelope = comment_block(header, "The torque envelope: saturate the torque at it.");
    envelope.push_str("speed_radps,speed_rpm,max_torque_nm\n");
    for (w, t) in &table.envelope {
        let _ = writeln!(
            envelope,
            "{},{},{}",
            super::number(*w),
            super::number(radps_to_rpm(*w)),
            super::number(*t)
        );
    }
    vec![
        (
            "loss_w.csv".into(),
            matrix_csv(
                table,
                &table.loss_w,
                header,
                "Motor loss [W] of the fitted model; a cell beyond the envelope holds the value at the envelope's torque at its speed.",
            ),
        ),
        (
            "efficiency.csv".into(),
            matrix_csv(
                table,
                &table.efficiency,
                header,
                "Motor efficiency [fraction] of the fitted model; 0 where no power flows; a cell beyond the envelope holds the value at the envelope's torque at its speed.",
            ),
        ),
        ("speed_breakpoints.csv".into(), speeds),
        ("torque_breakpoints.csv".into(), torques),
        ("envelope.csv".into(), envelope),
    ]
}

/// The table as one workbook: sheets `about`, `loss_w`, `efficiency`, `breakpoints`,
/// `envelope`; `path` names it in errors.
///
/// # Errors
/// [`IoError::Workbook`] when the workbook cannot be built.
pub fn lut_xlsx(table: &LookupTable, header: &ExportHeader, path: &Path) -> Result<Vec<u8>, IoError> {
    let mut about = Sheet::new("about");
    let mut lines = vec![
        "Simulink 2-D Lookup Table of the fitted motor model: loss_w and efficiency, rows torque [N·m] (Breakpoints 1), columns speed [rad/s] (Breakpoints 2); envelope: a 1-D table to saturate the torque. A cell beyond the envelope holds the value at the envelope's torque at its speed (the model is certified under the envelope only).".to_owned(),
    ];
    lines.extend(header.lines());
    for (r, line) in lines.into_iter().enumerate() {
        about.set(r, 0, SheetCell::Text(line));
    }
    let mut sheets = vec![about];
    for (name, cells) in [("loss_w", &table.loss_w), ("efficiency", &table.efficiency)] {
        let mut sheet = Sheet::new(name);
        sheet.set(0, 0, SheetCell::HeadingText("torque_nm\\speed_radps".into()));
        for (c, w) in table.speed_radps.iter().enumerate() {
            sheet.set(0, c + 1, SheetCell::HeadingNumber(*w));
        }
        for (r, (t, row)) in table.torque_nm.iter().zip(cells.iter()).enumerate() {
            sheet.set(r + 1, 0, SheetCell::HeadingNumber(*t));
            for (c, v) in row.iter().enumerate() {
                sheet.set(r + 1, c + 1, SheetCell::Number(*v));
            }
        }
        sheets.push(sheet);
    }
    let headings = |sheet: &mut Sheet, names: [&str; 3]| {
        for (c, h) in names.into_iter().enumerate() {
            sheet.set(0, c, SheetCell::HeadingText(h.into()));
        }
    };
    let mut breakpoints = Sheet::new("breakpoints");
    headings(&mut breakpoints, ["speed_radps", "speed_rpm", "torque_nm"]);
    for (r, w) in table.speed_radps.iter().enumerate() {
        breakpoints.set(r + 1, 0, SheetCell::Number(*w));
        breakpoints.set(r + 1, 1, SheetCell::Number(radps_to_rpm(*w)));
    }
    for (r, t) in table.torque_nm.iter().enumerate() {
        breakpoints.set(r + 1, 2, SheetCell::Number(*t));
    }
    let mut envelope = Sheet::new("envelope");
    headings(&mut envelope, ["speed_radps", "speed_rpm", "max_torque_nm"]);
    for (r, (w, t)) in table.envelope.iter().enumerate() {
        envelope.set(r + 1, 0, SheetCell::Number(*w));
        envelope.set(r + 1, 1, SheetCell::Number(radps_to_rpm(*w)));
        envelope.set(r + 1, 2, SheetCell::Number(*t));
    }
    sheets.extend([breakpoints, envelope]);
    sheets_xlsx(path, &sheets)
}
