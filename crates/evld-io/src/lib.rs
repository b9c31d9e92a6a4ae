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
mod grid;
mod input;
mod long_table;
mod machines;
mod map_columns;
mod motor;
mod output;
mod power_curve;
mod sheets;
pub mod source;
pub mod standin;
mod table;
/// The unit conversions (evld-sim's: the one home of every factor).
pub use evld_sim::units;
mod vehicle;
pub mod vocabulary;
mod workbook;

pub use cycle::{parse_cycle_csv, read_cycle, read_cycle_noted};
pub use epa_test_cars::{EpaCycle, TestCarList, TestCarRow, parse_test_car_list, read_test_car_list};
pub use error::{IoError, Location, column_letters};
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
pub use sheets::{GridDatasheet, Sheet, SheetCell, grid_xlsx, sheets_xlsx};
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
