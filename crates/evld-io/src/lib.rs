//! # evld-io — the edge where files and units meet evld's SI models
//!
//! Readers for driving cycles (CSV `time_s,speed_kmh|speed_mps|speed_mph`, workbooks),
//! motor efficiency maps (the thesis workbook with sheets `map`, `mechanical behaviour` and
//! `map generating`; CSV long `speed_rpm,torque_nm,efficiency_pct|efficiency`; CSV grid),
//! torque envelopes and vehicle files (TOML), and the writers of evld's outputs. Units are
//! declared by header names, never guessed, and convert to SI here and only here
//! ([`units`]). Every error names the file, sheet, row and column, or the parameter.
#![warn(missing_docs)]
#![deny(clippy::float_cmp)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod cells;
mod csv_records;
mod cycle;
mod dialect;
mod epa_test_cars;
mod error;
#[cfg(feature = "fit-files")]
pub mod export;
#[cfg(feature = "fit-files")]
mod fit_json;
#[cfg(feature = "fit-files")]
pub mod fit_model;
mod grid;
mod input;
mod long_table;
mod machines;
mod map_columns;
mod motor;
mod output;
mod power_curve;
pub mod source;
pub mod standin;
mod table;
pub mod units;
mod vehicle;
pub mod vocabulary;
mod workbook;

pub use cycle::{parse_cycle_csv, read_cycle, read_cycle_noted};
pub use epa_test_cars::{EpaCycle, TestCarList, TestCarRow, parse_test_car_list, read_test_car_list};
pub use error::{IoError, Location, column_letters};
#[cfg(feature = "fit-files")]
pub use fit_json::{
    FitFile, MotorMapFile, ScaledFrom, parse_fit_file, parse_fit_json, read_fit_file, read_fit_json,
};
#[cfg(feature = "fit-files")]
pub use fit_model::{COPPER_TEMP_COEFFICIENT_PER_K, FIT_SCHEMA_VERSION, FitModel, winding_resistance_ratio};
pub use input::{max_input_bytes, read_input_bytes, read_input_text, set_max_input_bytes};
pub use machines::{CurveEnvelope, DriveSpec, DrivenAxles, MachineSource, MachineSpec};
pub use map_columns::{Duplicates, MapFormat, MapReadOptions};
pub use motor::{
    ARRAYS_LABEL, ENVELOPE_SHEET, GENERATING_SHEET, LeftOut, MAP_SHEET, MapLayout, MotorMapInput,
    NO_LOAD_TORQUE_FRACTION, PointSources, motor_map_from_arrays, read_envelope, read_envelope_with,
    read_motor_map, read_motor_map_with,
};
pub use output::{
    OutputSet, TRACE_COLUMNS, TraceFormat, efficiency_map_csv, envelope_csv, push_fixed,
    remove_staged_temporaries, trace_columns, trace_csv,
};
pub use power_curve::{PowerCurveFile, read_power_curve};
pub use table::normalize_header;
pub use vehicle::{
    VehicleSpec, parse_vehicle, parse_vehicle_and_machines, read_terms_toml, read_vehicle,
    read_vehicle_and_machines,
};

/// SHA-256 of a file, hex.
pub fn sha256_hex(path: &std::path::Path) -> Result<String, IoError> {
    use sha2::{Digest, Sha256};
    let open = |source| IoError::Open { path: path.to_owned(), source };
    input::check_regular(path)?;
    if let Some(held) = source::held_bytes(path)? {
        return Ok(sha256_hex_of(held.as_slice()));
    }
    // Streamed: a big map is not held a second time while it is parsed.
    let mut file = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(path).map_err(open)?);
    let mut hasher = Sha256::new();
    std::io::copy(&mut file, &mut hasher).map_err(open)?;
    Ok(hex(&hasher.finalize()))
}

/// The SHA-256 of a map's points as read, in SI and in their order (each point's speed
/// [rad/s], torque [N·m] and efficiency as little-endian f64 bits): the same table in another
/// file format (an xlsx and its CSV) has the same fingerprint, where the files' bytes differ.
pub fn map_points_sha256(map: &evld_sim::EfficiencyMap) -> String {
    let mut bytes = Vec::with_capacity(24 * map.len());
    for p in map.points() {
        for x in [p.shaft_speed_radps, p.torque_nm, p.efficiency_frac] {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    sha256_hex_of(&bytes)
}

/// The SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex_of(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    hex(&Sha256::digest(bytes))
}

fn hex(digest: &[u8]) -> String {
    digest.iter().fold(String::with_capacity(64), |mut s, b| {
        use std::fmt::Write as _;
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// A fitted model on a regular grid, as the thesis's `Motor_Efficiency_map` and
/// `Power_loss_map` datasheets: speeds down the first column, torques across the first row.
#[derive(Debug, Clone, PartialEq)]
pub struct GridDatasheet {
    /// Sheet name.
    pub sheet: String,
    /// Top-left cell, saying what the cells are (e.g. "efficiency [%]").
    pub corner: String,
    /// Row speeds [rpm].
    pub speeds_rpm: Vec<f64>,
    /// Column torques [N·m].
    pub torques_nm: Vec<f64>,
    /// `cells[row][column]`; `None` outside the envelope.
    pub cells: Vec<Vec<Option<f64>>>,
}

/// Sheet column `c` (0-based) of a workbook evld writes to `path`, refused past an xlsx
/// sheet's last column (16 384 columns) rather than wrapped.
pub(crate) fn xlsx_column(path: &std::path::Path, c: usize) -> Result<u16, IoError> {
    match u16::try_from(c) {
        Ok(column) if c < csv_records::MAX_COLUMNS => Ok(column),
        _ => Err(IoError::Workbook {
            path: path.to_owned(),
            reason: format!(
                "{} columns, more than an xlsx sheet holds ({}): take larger grid steps",
                c + 1,
                csv_records::MAX_COLUMNS
            ),
        }),
    }
}

/// A workbook whose properties carry a fixed date, so that the same content gives the same
/// bytes.
pub(crate) fn reproducible_workbook() -> Result<rust_xlsxwriter::Workbook, rust_xlsxwriter::XlsxError> {
    use rust_xlsxwriter::{DocProperties, ExcelDateTime, Workbook};
    let mut workbook = Workbook::new();
    let created = ExcelDateTime::from_ymd(2019, 10, 1)?;
    workbook
        .set_properties(&DocProperties::new().set_creation_datetime(&created).set_comment("written by evld"));
    Ok(workbook)
}

/// Serialise grid datasheets as one workbook (one sheet each); `path` is for messages.
pub fn grid_xlsx(path: &std::path::Path, sheets: &[GridDatasheet]) -> Result<Vec<u8>, IoError> {
    use rust_xlsxwriter::Format;
    let err =
        |e: rust_xlsxwriter::XlsxError| IoError::Workbook { path: path.to_owned(), reason: e.to_string() };
    let mut workbook = reproducible_workbook().map_err(err)?;
    let bold = Format::new().set_bold();
    for grid in sheets {
        let sheet = workbook.add_worksheet();
        sheet.set_name(&grid.sheet).map_err(err)?;
        sheet.write_string_with_format(0, 0, &grid.corner, &bold).map_err(err)?;
        for (c, t) in grid.torques_nm.iter().enumerate() {
            sheet.write_number_with_format(0, xlsx_column(path, c + 1)?, *t, &bold).map_err(err)?;
        }
        for (r, (speed, row)) in grid.speeds_rpm.iter().zip(&grid.cells).enumerate() {
            let xr = r as u32 + 1;
            sheet.write_number_with_format(xr, 0, *speed, &bold).map_err(err)?;
            for (c, cell) in row.iter().enumerate() {
                if let Some(v) = cell {
                    sheet.write_number(xr, xlsx_column(path, c + 1)?, *v).map_err(err)?;
                }
            }
        }
    }
    workbook.save_to_buffer().map_err(err)
}
