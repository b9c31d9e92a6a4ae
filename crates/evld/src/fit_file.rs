//! Reading a calibration's fit.json back as the loss model it states (for `simulate
//! --losses FIT.json`): its basis terms with their exponents and normalisations, each
//! region's coefficients by term name, and the base speed between two regions.

use evld_fit::{FIT_SCHEMA_VERSION, FitModel};
use evld_fit::{FittedLosses, LossBasis, Term};
use evld_io::IoError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A fit.json of schema version 1 or later: the model and what it was fitted from.
#[derive(Debug, Clone, PartialEq)]
pub struct FitFile {
    /// fit.json's `schema_version`.
    pub schema_version: u32,
    /// The evld version that wrote it.
    pub evld_version: String,
    /// The map fitted, as given.
    pub input_path: String,
    /// SHA-256 of the map's bytes.
    pub input_sha256: String,
    /// SHA-256 of the map's points as read ([`evld_io::map_points_sha256`]), when recorded.
    pub input_points_sha256: Option<String>,
    /// The fit's settings (fit.json's `settings` object).
    pub settings: Value,
    /// The model.
    pub model: FitModel,
    /// For a motor `evld scale` made: what it was scaled from, and its own map and envelope.
    pub scaled: Option<ScaledFrom>,
    /// The fit's standing: `good`, `acceptable`, `poor` (fit.json's `standing`, from the
    /// verdict), `None` when not recorded.
    pub standing: Option<String>,
    /// The caveats' kinds, in order (fit.json's `caveats`).
    pub caveat_kinds: Vec<String>,
}

/// fit.json's `scaled_from`: the source fit, the factors, and the scaled motor's own files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaledFrom {
    /// The source fit.json, as given to `evld scale`.
    pub fit: String,
    /// SHA-256 of the source fit.json's bytes.
    pub sha256: String,
    /// s_T of this scaling.
    pub torque_factor: f64,
    /// s_ω of this scaling.
    pub speed_factor: f64,
    /// s_T from the measured map (`input`) to this motor (several scalings multiplied).
    #[serde(default)]
    pub map_torque_factor: Option<f64>,
    /// s_ω from the measured map to this motor.
    #[serde(default)]
    pub map_speed_factor: Option<f64>,
    /// A moved corner: the source's base speed and the scaled motor's [rad/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corner_radps: Option<[f64; 2]>,
    /// The scaled map, beside fit.json (its file name), when the measured map could be read.
    #[serde(default)]
    pub map: Option<String>,
    /// SHA-256 of the scaled map's bytes.
    #[serde(default)]
    pub map_sha256: Option<String>,
    /// SHA-256 of the scaled map's points ([`evld_io::map_points_sha256`]).
    #[serde(default)]
    pub map_points_sha256: Option<String>,
    /// The scaled envelope, beside fit.json (its file name).
    #[serde(default)]
    pub envelope: Option<String>,
    /// What the scaling means.
    #[serde(default)]
    pub note: String,
}

impl ScaledFrom {
    /// (s_T, s_ω) from the measured map to this motor.
    pub fn map_factors(&self) -> (f64, f64) {
        (
            self.map_torque_factor.unwrap_or(self.torque_factor),
            self.map_speed_factor.unwrap_or(self.speed_factor),
        )
    }
}

/// The map of a fitted motor: its file and the SHA-256 of its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MotorMapFile {
    /// The file (for a scaled motor, beside its fit.json).
    pub path: PathBuf,
    /// SHA-256 of its bytes, as fit.json records it.
    pub sha256: String,
    /// SHA-256 of its points as read ([`evld_io::map_points_sha256`]), when recorded.
    pub points_sha256: Option<String>,
}

/// The name a fit.json's losses carry in messages: `fit.json: thesis, 1 region`.
fn losses_label(path: &Path, family: &str, regions: usize) -> String {
    let file_name =
        path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    format!("{file_name}: {family}, {regions} region{}", if regions == 1 { "" } else { "s" })
}

/// `model`'s losses, named after the fit.json at `path` ([`losses_label`]).
fn model_losses(model: &FitModel, path: &Path) -> Result<FittedLosses, IoError> {
    let name = losses_label(path, &model.family, model.regions.len());
    model.losses(name).map_err(|e| IoError::Format { path: path.to_owned(), reason: format!("`model`: {e}") })
}

impl FitFile {
    /// The model's losses, as [`parse_fit_json`] gives them for the fit.json at `path` (its
    /// name in messages).
    ///
    /// # Errors
    /// When the model states no loss model ([`FitModel::losses`]).
    pub fn losses(&self, path: &Path) -> Result<FittedLosses, IoError> {
        model_losses(&self.model, path)
    }

    /// The map of this fit's motor, read from `fit_path`: the map fitted (`input`), or for a
    /// scaled motor the scaled map beside fit.json; `None` for a scaled motor whose source
    /// map could not be read when it was scaled.
    pub fn motor_map(&self, fit_path: &Path) -> Option<MotorMapFile> {
        match &self.scaled {
            None => Some(MotorMapFile {
                path: PathBuf::from(&self.input_path),
                sha256: self.input_sha256.clone(),
                points_sha256: self.input_points_sha256.clone(),
            }),
            Some(scaled) => {
                let map = scaled.map.as_ref()?;
                let dir = fit_path.parent().unwrap_or_else(|| Path::new(""));
                Some(MotorMapFile {
                    path: dir.join(map),
                    sha256: scaled.map_sha256.clone().unwrap_or_default(),
                    points_sha256: scaled.map_points_sha256.clone(),
                })
            }
        }
    }

    /// The motor in words: the measured map's file name, and for a scaled motor its factors
    /// (`advisor_mc_pm100_uqm_grid.csv × 0.6470 torque × 3.6400 speed`).
    pub fn motor_name(&self) -> String {
        let name = Path::new(&self.input_path)
            .file_name()
            .map_or_else(|| self.input_path.clone(), |n| n.to_string_lossy().into_owned());
        match &self.scaled {
            None => name,
            Some(s) => {
                let (t, w) = s.map_factors();
                let rpm = evld_io::units::radps_to_rpm;
                match s.corner_radps {
                    None => format!("{name} × {t:.4} torque × {w:.4} speed"),
                    Some([from, to]) => format!(
                        "{name} × {t:.4} torque × {w:.4} top speed, base speed {:.0} → {:.0} rpm",
                        rpm(from),
                        rpm(to)
                    ),
                }
            }
        }
    }
}

/// The fit.json at `path`, with its `model` (schema version 1 or later).
///
/// # Errors
/// [`IoError::Open`] when the file cannot be read; [`IoError::Format`] naming the key when it
/// is not a fit.json evld wrote, has no `model` (written before schema version 1: calibrate
/// again), or its model is not valid.
pub fn read_fit_file(path: &Path) -> Result<FitFile, IoError> {
    let text = evld_io::read_input_text(path)?;
    parse_fit_file(&text, path)
}

/// [`read_fit_file`] of the text `text`, which `path` names in errors.
///
/// # Errors
/// As [`read_fit_file`], but for the opening.
pub fn parse_fit_file(text: &str, path: &Path) -> Result<FitFile, IoError> {
    let format = |reason: String| IoError::Format { path: path.to_owned(), reason };
    let root = parse_root(text, path)?;
    let schema_version = root.get("schema_version").and_then(Value::as_u64).unwrap_or(0);
    let Some(model) = root.get("model") else {
        return Err(format(if schema_version == 0 && root.get("basis_terms").is_some() {
            format!(
                "no `model`: written before schema version {FIT_SCHEMA_VERSION}, which carries the model stated completely: calibrate again with this evld"
            )
        } else {
            NOT_A_FIT.to_owned()
        }));
    };
    let model: FitModel =
        serde_json::from_value(model.clone()).map_err(|e| format(format!("`model`: {e}")))?;
    model.losses("").map_err(|e| format(format!("`model`: {e}")))?;
    check_file(&root, &model, path)?;
    let text_at =
        |pointer: &str| root.pointer(pointer).and_then(Value::as_str).unwrap_or_default().to_owned();
    let scaled = match root.get("scaled_from") {
        None | Some(Value::Null) => None,
        Some(v) => Some(
            serde_json::from_value::<ScaledFrom>(v.clone())
                .map_err(|e| format(format!("`scaled_from`: {e}")))?,
        ),
    };
    if let Some(s) = &scaled {
        let (t, w) = s.map_factors();
        if ![s.torque_factor, s.speed_factor, t, w].iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(format("`scaled_from`: its factors must be finite numbers above 0".into()));
        }
        for name in [&s.map, &s.envelope].into_iter().flatten() {
            if Path::new(name).components().count() != 1 || name.contains(['/', '\\']) || name == ".." {
                return Err(format(format!(
                    "`scaled_from`: `{name}` is not a file name beside fit.json (evld scale writes its files there)"
                )));
            }
        }
    }
    let caveat_kinds = root
        .get("caveats")
        .and_then(Value::as_array)
        .map(|v| v.iter().filter_map(|c| c.get("kind").and_then(Value::as_str).map(str::to_owned)).collect())
        .unwrap_or_default();
    Ok(FitFile {
        schema_version: u32::try_from(schema_version).unwrap_or(u32::MAX),
        evld_version: text_at("/evld_version"),
        input_path: text_at("/input/path"),
        input_sha256: text_at("/input/sha256"),
        input_points_sha256: root.pointer("/input/points_sha256").and_then(Value::as_str).map(str::to_owned),
        settings: root.get("settings").cloned().unwrap_or(Value::Null),
        model,
        scaled,
        standing: root.get("standing").and_then(Value::as_str).map(str::to_owned),
        caveat_kinds,
    })
}

/// The loss model of the fit.json at `path`.
///
/// # Errors
/// [`IoError::Open`] when the file cannot be read, [`IoError::Format`] naming the key when
/// it is not a fit.json evld wrote (or one of its numbers is not finite).
pub fn read_fit_json(path: &Path) -> Result<FittedLosses, IoError> {
    let text = evld_io::read_input_text(path)?;
    parse_fit_json(&text, path)
}

/// The checks of a fit.json with a `model` beyond the model's own: its schema version, and
/// that the top-level `regions[].coefficients` (the statistics' copy) agree with the
/// model's, for a calibration (a scaled fit.json keeps its source's statistics).
fn check_file(root: &Value, model: &FitModel, path: &Path) -> Result<(), IoError> {
    let format = |reason: String| IoError::Format { path: path.to_owned(), reason };
    match root.get("schema_version") {
        Some(v) if v.as_u64() == Some(u64::from(FIT_SCHEMA_VERSION)) => {}
        Some(v) => {
            return Err(format(format!(
                "`schema_version` {v}: this evld reads fit.json of schema version {FIT_SCHEMA_VERSION} (the number), as `evld calibrate` writes it"
            )));
        }
        None => {
            return Err(format(format!(
                "no `schema_version`: this evld reads fit.json of schema version {FIT_SCHEMA_VERSION}, as `evld calibrate` writes it"
            )));
        }
    }
    if root.get("scaled_from").is_some_and(|v| !v.is_null()) {
        return Ok(());
    }
    let Some(copies) = root.get("regions").and_then(Value::as_array) else { return Ok(()) };
    for (i, (copy, region)) in copies.iter().zip(&model.regions).enumerate() {
        let Some(values) = copy.get("coefficients").and_then(Value::as_object) else { continue };
        for (name, &c) in &region.coefficients {
            let Some(other) = values.get(name).and_then(Value::as_f64) else { continue };
            if (other - c).abs() > 1e-12 * c.abs().max(other.abs()) {
                return Err(format(format!(
                    "`regions[{i}].coefficients.{name}` = {other} but `model.regions[{i}].coefficients.{name}` = {c}: the two copies of the fit disagree (the model's is the one evaluated); calibrate again, or correct both"
                )));
            }
        }
    }
    Ok(())
}

/// What a JSON file without a model (nor the terms of files before schema version 1) is.
const NOT_A_FIT: &str = "no `model` (nor the `basis_terms` of files before schema version 1): not a fit.json written by `evld calibrate`";

fn parse_root(text: &str, path: &Path) -> Result<Value, IoError> {
    serde_json::from_str(text).map_err(|e| IoError::Format {
        path: path.to_owned(),
        reason: format!("not JSON ({e}); expected a fit.json written by `evld calibrate`"),
    })
}

/// [`read_fit_json`] of the text `text`, which `path` names in errors: its `model` (schema
/// version 1), or the top-level `basis_terms` and `regions` of earlier files.
///
/// # Errors
/// As [`read_fit_json`].
pub fn parse_fit_json(text: &str, path: &Path) -> Result<FittedLosses, IoError> {
    let format = |reason: String| IoError::Format { path: path.to_owned(), reason };
    let root = parse_root(text, path)?;
    if let Some(model) = root.get("model") {
        let model: FitModel =
            serde_json::from_value(model.clone()).map_err(|e| format(format!("`model`: {e}")))?;
        let losses = model_losses(&model, path)?;
        check_file(&root, &model, path)?;
        return Ok(losses);
    }
    let terms: Vec<Term> = root
        .get("basis_terms")
        .cloned()
        .ok_or_else(|| format(NOT_A_FIT.into()))
        .and_then(|v| serde_json::from_value(v).map_err(|e| format(format!("`basis_terms`: {e}"))))?;
    let family =
        root.pointer("/settings/chosen_model").and_then(Value::as_str).unwrap_or("fitted").to_owned();
    let regions =
        root.get("regions").and_then(Value::as_array).ok_or_else(|| format("no `regions` list".into()))?;
    let mut coefficients = Vec::with_capacity(regions.len());
    for (i, region) in regions.iter().enumerate() {
        let values = region
            .get("coefficients")
            .and_then(Value::as_object)
            .ok_or_else(|| format(format!("`regions[{i}]` has no `coefficients`")))?;
        let row = terms
            .iter()
            .map(|t| {
                values.get(&t.name).and_then(Value::as_f64).ok_or_else(|| {
                    format(format!("`regions[{i}].coefficients` has no number for the term `{}`", t.name))
                })
            })
            .collect::<Result<Vec<f64>, IoError>>()?;
        coefficients.push(row);
    }
    let base_speed_radps = match (root.get("base_speed_radps").and_then(Value::as_f64), regions.len()) {
        (_, 1) => None,
        (Some(w), _) => Some(w),
        // fit.json before it carried the base speed in rad/s.
        (None, _) => root.get("base_speed_rpm").and_then(Value::as_f64).map(evld_io::units::rpm_to_radps),
    };
    let name = losses_label(path, &family, regions.len());
    let basis = LossBasis { name: family, terms };
    FittedLosses::new(basis, coefficients, base_speed_radps, name).map_err(|e| format(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-region model with awkward numbers: read back to the bit, the regions split at
    /// the base speed (the constant-torque region holds it), the keys named in errors.
    #[test]
    fn a_fit_json_reads_back_to_the_bit() {
        let terms = vec![
            Term::physical("p_base_w", 0.0, 0.0),
            Term::physical("k_t", 2.0, 0.0),
            Term::physical("k_i", 0.0, 1.37),
        ];
        let (ct, cp) =
            ([0.1 + 0.2, 0.349_999_597_574_471_3, 1e-300], [300.032_824_417_516_7, 2.0 / 3.0, 1.5]);
        let json = serde_json::json!({
            "basis_terms": terms,
            "settings": { "chosen_model": "thesis" },
            "regions": [
                { "coefficients": { "p_base_w": ct[0], "k_t": ct[1], "k_i": ct[2] } },
                { "coefficients": { "p_base_w": cp[0], "k_t": cp[1], "k_i": cp[2] } }
            ],
            "base_speed_rpm": 3000.0,
            "base_speed_radps": 314.159_265_358_979_3
        });
        let text = serde_json::to_string_pretty(&json).unwrap();
        let fitted = parse_fit_json(&text, Path::new("fit.json")).unwrap();
        let basis = fitted.basis().clone();
        for (t, w, c) in [(50.0, 100.0, &ct), (50.0, 314.159_265_358_979_3, &ct), (-20.0, 400.0, &cp)] {
            assert_eq!(fitted.loss_w(t, w).to_bits(), basis.loss_w(c, t, w).to_bits(), "{t} {w}");
        }
        let e =
            parse_fit_json(&text.replace("\"k_i\": 1.5", "\"k_j\": 1.5"), Path::new("fit.json")).unwrap_err();
        assert!(e.to_string().contains("`regions[1].coefficients` has no number for the term `k_i`"), "{e}");
        let e = parse_fit_json("[1, 2]", Path::new("x.json")).unwrap_err();
        assert!(e.to_string().starts_with("x.json: no `model` (nor the `basis_terms`"), "{e}");
    }
}
