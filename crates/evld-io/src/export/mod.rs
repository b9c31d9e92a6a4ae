//! `evld export`: the fitted model where engineers use it next — MATLAB/Octave, Python, a
//! Simulink 2-D lookup table (CSV or xlsx), FASTSim's motor efficiency map, or the model
//! alone as JSON. Every output names the source map's SHA-256, evld's version and the fit.

mod code;
mod fastsim;
mod lut;

pub use code::{matlab, python};
pub use fastsim::{FASTSIM_POWER_FRACTIONS, FastsimMotor, FastsimWeighting, fastsim, fastsim_by_use};
pub use lut::{LookupTable, LutGrid, lut_csv_files, lut_xlsx};

use crate::fit_json::FitFile;
use serde_json::Value;

/// What every export says about where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportHeader {
    /// evld's version writing the export.
    pub evld_version: String,
    /// The fit.json's evld version.
    pub fitted_with: String,
    /// The map fitted and its SHA-256.
    pub input_path: String,
    /// SHA-256 of the map.
    pub input_sha256: String,
    /// The fit's settings, one `key = value` each.
    pub settings: Vec<(String, String)>,
}

impl ExportHeader {
    /// The header of an export of `fit`.
    pub fn of(fit: &FitFile) -> Self {
        let settings = match &fit.settings {
            Value::Object(map) => map
                .iter()
                .map(|(k, v)| (k.clone(), v.as_str().map_or_else(|| v.to_string(), str::to_owned)))
                .collect(),
            _ => Vec::new(),
        };
        Self {
            evld_version: env!("CARGO_PKG_VERSION").to_owned(),
            fitted_with: fit.evld_version.clone(),
            input_path: fit.input_path.clone(),
            input_sha256: fit.input_sha256.clone(),
            settings,
        }
    }

    /// The header as comment lines (without the comment marker).
    pub fn lines(&self) -> Vec<String> {
        let mut lines = vec![
            format!("Exported by evld {} from a fit made by evld {}.", self.evld_version, self.fitted_with),
            format!("Motor map: {} (SHA-256 {}).", self.input_path, self.input_sha256),
        ];
        lines.extend(self.settings.iter().map(|(k, v)| format!("Fit setting {k} = {v}")));
        lines
    }
}

/// A number as the shortest text that reads back to the same f64 (`Inf`, `-Inf`, `NaN` as
/// MATLAB and Python spell them are never needed: the model's numbers are finite).
pub(crate) fn number(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}
