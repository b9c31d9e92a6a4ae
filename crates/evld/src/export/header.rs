//! What every export says about where it comes from: the source map's SHA-256, evld's
//! version and the fit (its settings, standing and caveats).

use crate::fit_file::FitFile;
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
    /// A scaled motor's name with its factors (`pm100.csv × 1.3000 torque × 1.5000 speed`).
    pub scaled_motor: Option<String>,
    /// The fit's standing (`good`, `usable`, `poor`) and its caveats' kinds, when recorded.
    pub standing: Option<(String, Vec<String>)>,
}

impl ExportHeader {
    /// The header of an export of `fit`.
    pub fn of(fit: &FitFile) -> Self {
        let settings = match &fit.settings {
            Value::Object(map) => map
                .iter()
                .map(|(k, v)| {
                    let v = v.as_str().map_or_else(|| v.to_string(), str::to_owned);
                    // The quadrants asked for, and those the map's points had (a motoring
                    // map fitted with `both` is a motoring fit).
                    match k.as_str() {
                        "quadrants" if v != fit.model.quadrants => {
                            (k.clone(), format!("{v} (fitted: {})", fit.model.quadrants))
                        }
                        _ => (k.clone(), v),
                    }
                })
                .collect(),
            _ => Vec::new(),
        };
        Self {
            evld_version: env!("CARGO_PKG_VERSION").to_owned(),
            fitted_with: fit.evld_version.clone(),
            input_path: fit.input_path.clone(),
            input_sha256: fit.input_sha256.clone(),
            settings,
            scaled_motor: fit.scaled.as_ref().map(|_| fit.motor_name()),
            standing: fit.standing.clone().map(|s| (s, fit.caveat_kinds.clone())),
        }
    }

    /// The header as comment lines (without the comment marker).
    pub fn lines(&self) -> Vec<String> {
        let mut lines = vec![
            format!("Exported by evld {} from a fit made by evld {}.", self.evld_version, self.fitted_with),
            format!("Motor map: {} (SHA-256 {}).", self.input_path, self.input_sha256),
        ];
        if let Some(motor) = &self.scaled_motor {
            lines.push(format!(
                "Scaled motor: {motor} (the model, envelope and map of the measured motor scaled, efficiency kept at corresponding points)."
            ));
        }
        if let Some((standing, caveats)) = &self.standing {
            lines.push(match caveats.len() {
                0 => format!("Fit standing (evld calibrate's verdict): {standing}, no caveats."),
                n => format!(
                    "Fit standing (evld calibrate's verdict): {standing}, {n} caveat{}: {}.",
                    if n == 1 { "" } else { "s" },
                    caveats.join(", ")
                ),
            });
        }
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
