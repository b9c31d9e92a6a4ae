//! The documented stand-in for the thesis's confidential motor map (S3M3_efficiency.xlsx).
//!
//! The envelope points are the ones in `data/motors/s3m3_standin_envelope.csv` (inferred from
//! the figures the thesis reports). Efficiencies follow the thesis's loss model
//! P_loss = 300 + 0.35·T² + 1.5·ω + 0·ω³ through η = P/(P + P_loss) motoring and
//! η = (|P| − P_loss)/|P| generating, rounded to 0.01 percentage points as a datasheet.

use crate::error::IoError;
use crate::motor::{ENVELOPE_SHEET, GENERATING_SHEET, MAP_SHEET};
use crate::units::rpm_to_radps;
use evld_sim::{Interpolation, LossModel, MotorEnvelope};
use rust_xlsxwriter::{DocProperties, ExcelDateTime, Format, Workbook, XlsxError};
use std::path::Path;

/// The stand-in envelope: (speed [rpm], max torque [N·m]).
pub const ENVELOPE_RPM_NM: [(f64, f64); 20] = [
    (0.0, 80.874),
    (500.0, 80.874),
    (1000.0, 80.874),
    (1500.0, 80.874),
    (2000.0, 80.874),
    (2500.0, 80.874),
    (3000.0, 79.645),
    (3220.0, 78.092),
    (3500.0, 74.412),
    (4000.0, 65.052),
    (4500.0, 57.669),
    (5000.0, 51.669),
    (5500.0, 46.677),
    (6000.0, 42.441),
    (7000.0, 35.591),
    (8000.0, 30.230),
    (9000.0, 24.365),
    (10000.0, 21.489),
    (11000.0, 18.575),
    (12000.0, 16.260),
];

/// Map speeds [rpm]: 12 speeds × 10 load levels, plus 3 points at 500 rpm.
pub const MAP_SPEEDS_RPM: [f64; 12] =
    [1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0, 9000.0, 10000.0, 11000.0, 12000.0];
/// Load levels as fractions of the envelope torque at each map speed.
pub const LOAD_LEVELS: [f64; 10] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
/// Load levels of the three extra points at 500 rpm.
pub const LOW_SPEED_LOADS: [f64; 3] = [0.25, 0.5, 1.0];

/// One datasheet row: speed [rpm], torque [N·m], efficiency [%].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatasheetPoint {
    /// Speed [rpm].
    pub speed_rpm: f64,
    /// Torque [N·m]: negative when generating.
    pub torque_nm: f64,
    /// Efficiency [%], rounded to 0.01.
    pub efficiency_pct: f64,
}

fn round_to(value: f64, step: f64) -> f64 {
    (value / step).round() * step
}

/// The stand-in envelope as an evld envelope.
pub fn standin_envelope() -> MotorEnvelope {
    let (w, t): (Vec<f64>, Vec<f64>) = ENVELOPE_RPM_NM.iter().map(|&(n, t)| (rpm_to_radps(n), t)).unzip();
    MotorEnvelope::new(w, t).unwrap_or_else(|e| unreachable!("the bundled envelope is valid: {e}"))
}

fn efficiency_pct(loss: &LossModel, speed_rpm: f64, torque_nm: f64) -> f64 {
    let w = rpm_to_radps(speed_rpm);
    let eta = evld_sim::motor_efficiency_frac(torque_nm * w, loss.total_w(torque_nm, w)).unwrap_or(0.0);
    round_to(eta * 100.0, 0.01)
}

/// The map points of one quadrant (`sign` = +1 motoring, −1 generating), in datasheet order.
///
/// Generating points where the loss exceeds the braking power (η ≤ 0: high speed, light
/// load) are left out, as a datasheet would: no energy reaches the battery there.
pub fn standin_points(sign: f64) -> Vec<DatasheetPoint> {
    let envelope = standin_envelope();
    let loss = LossModel::THESIS;
    let grid = LOW_SPEED_LOADS
        .iter()
        .map(|&l| (500.0, l))
        .chain(MAP_SPEEDS_RPM.iter().flat_map(|&n| LOAD_LEVELS.iter().map(move |&l| (n, l))));
    grid.map(|(speed_rpm, load)| {
        let max_torque = envelope.torque_at(rpm_to_radps(speed_rpm), Interpolation::Linear);
        let torque_nm = sign * round_to(load * max_torque, 0.001);
        DatasheetPoint { speed_rpm, torque_nm, efficiency_pct: efficiency_pct(&loss, speed_rpm, torque_nm) }
    })
    .filter(|p| p.efficiency_pct > 0.0)
    .collect()
}

/// `s3m3_standin_envelope.csv`.
pub fn envelope_csv() -> Vec<u8> {
    let mut s = String::from("speed_rpm,max_torque_nm\n");
    for (n, t) in ENVELOPE_RPM_NM {
        s.push_str(&format!("{n},{t:.3}\n").replace(".000\n", "\n"));
    }
    // Keep the source file's spelling: 80.874, 30.230, 0.
    s.into_bytes()
}

/// `s3m3_standin_map.csv`: both quadrants, long format.
pub fn map_csv() -> Vec<u8> {
    use std::fmt::Write as _;
    let mut s = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    for p in standin_points(1.0).into_iter().chain(standin_points(-1.0)) {
        let _ = writeln!(s, "{},{:.3},{:.2}", p.speed_rpm, p.torque_nm, p.efficiency_pct);
    }
    s.into_bytes()
}

fn xlsx_error(path: &Path) -> impl Fn(XlsxError) -> IoError + '_ {
    move |e| IoError::Workbook { path: path.to_owned(), reason: e.to_string() }
}

/// `s3m3_standin.xlsx` in the thesis layout; `path` is for messages.
pub fn standin_xlsx(path: &Path) -> Result<Vec<u8>, IoError> {
    let err = xlsx_error(path);
    let mut workbook = Workbook::new();
    // A fixed creation date keeps the file byte-for-byte reproducible.
    let created = ExcelDateTime::from_ymd(2019, 10, 1).map_err(&err)?;
    workbook.set_properties(
        &DocProperties::new()
            .set_title("evld stand-in for S3M3_efficiency.xlsx")
            .set_creation_datetime(&created),
    );
    let bold = Format::new().set_bold();
    for (sheet_name, sign) in [(MAP_SHEET, 1.0), (GENERATING_SHEET, -1.0)] {
        let sheet = workbook.add_worksheet();
        sheet.set_name(sheet_name).map_err(&err)?;
        for (c, h) in ["speed [rpm]", "torque [Nm]", "efficiency [%]"].iter().enumerate() {
            sheet.write_string_with_format(0, c as u16, *h, &bold).map_err(&err)?;
        }
        for (r, p) in standin_points(sign).iter().enumerate() {
            let row = r as u32 + 1;
            sheet.write_number(row, 0, p.speed_rpm).map_err(&err)?;
            sheet.write_number(row, 1, p.torque_nm).map_err(&err)?;
            sheet.write_number(row, 2, p.efficiency_pct).map_err(&err)?;
        }
        if sheet_name == MAP_SHEET {
            // The thesis layout: `map` then `mechanical behaviour`; generating last.
            let sheet = workbook.add_worksheet();
            sheet.set_name(ENVELOPE_SHEET).map_err(&err)?;
            for (c, h) in ["speed [rpm]", "max torque [Nm]", "max power [W]", "efficiency at max torque [%]"]
                .iter()
                .enumerate()
            {
                sheet.write_string_with_format(0, c as u16, *h, &bold).map_err(&err)?;
            }
            let loss = LossModel::THESIS;
            for (r, &(n, t)) in ENVELOPE_RPM_NM.iter().enumerate() {
                let row = r as u32 + 1;
                sheet.write_number(row, 0, n).map_err(&err)?;
                sheet.write_number(row, 1, t).map_err(&err)?;
                sheet.write_number(row, 2, round_to(t * rpm_to_radps(n), 0.1)).map_err(&err)?;
                let eta = if n > 0.0 { efficiency_pct(&loss, n, t) } else { 0.0 };
                sheet.write_number(row, 3, eta).map_err(&err)?;
            }
        }
    }
    // Worksheet order: map, mechanical behaviour, map generating.
    workbook.save_to_buffer().map_err(&err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standin_has_the_thesis_layout_counts() {
        assert_eq!(standin_points(1.0).len(), 123);
        assert!(standin_points(-1.0).iter().all(|p| p.efficiency_pct > 0.0 && p.torque_nm < 0.0));
        assert_eq!(envelope_csv(), include_bytes!("../../../data/motors/s3m3_standin_envelope.csv"));
    }
}
