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

mod cycle;
mod error;
mod motor;
mod output;
pub mod standin;
mod table;
pub mod units;
mod vehicle;

pub use cycle::read_cycle;
pub use error::{IoError, Location, column_letters};
pub use motor::{
    ENVELOPE_SHEET, GENERATING_SHEET, MAP_SHEET, MapLayout, MotorMapInput, read_envelope, read_motor_map,
};
pub use output::{OutputSet, trace_csv};
pub use table::normalize_header;
pub use vehicle::{parse_vehicle, read_vehicle};

/// SHA-256 of a file, hex.
pub fn sha256_hex(path: &std::path::Path) -> Result<String, IoError> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    let digest = Sha256::digest(&bytes);
    Ok(digest.iter().fold(String::with_capacity(64), |mut s, b| {
        use std::fmt::Write as _;
        let _ = write!(s, "{b:02x}");
        s
    }))
}
