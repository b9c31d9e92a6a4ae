//! Python values to the library's settings and back: the keyword arguments of the Python
//! API, by the names of the CLI's flags (`regions=2` is `--regions 2`).

use crate::EvldError;
use evld::calibrate::{CalibrateSettings, ModelChoice, RegionCount, Weights};
use evld::simulate::{EfficiencySource, Gains, Losses, MissingQuadrant, SimulateSettings, TraceMissPolicy};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The CLI's switches (flags without a value) and the Python keyword each is.
const SWITCHES: [(&str, &str); 10] = [
    ("no-report", "report=False"),
    ("no-continuity", "continuity=False"),
    ("thesis", "thesis=True"),
    ("keep-off-envelope", "keep_off_envelope=True"),
    ("fit-base-speed", "fit_base_speed=True"),
    ("fit-iron-exponent", "fit_iron_exponent=True"),
    ("mix-motor", "mix_motor=True"),
    ("calibrate", "calibrate=True"),
    ("variants", "variants=True"),
    ("strict", "strict=True"),
];

/// CLI flags whose Python keyword is not the flag's name with underscores.
const RENAMED: [(&str, &str); 1] = [("envelope-tolerance", "envelope_tolerance_pct")];

/// The words that are a flag's value when they follow it (`--model auto`); any other word
/// after a flag is the sentence's (`--torque-factor scales …`).
const VALUE_WORDS: [&str; 43] = [
    "all",
    "auckland",
    "auto",
    "both",
    "clarabel",
    "custom",
    "cycle",
    "efficiency",
    "envelope",
    "error",
    "fastsim",
    "force",
    "generating",
    "ignore",
    "json",
    "lut-csv",
    "lut-xlsx",
    "map",
    "mat",
    "matlab",
    "mean",
    "mirror",
    "model",
    "monotone",
    "motoring",
    "none",
    "nonnegative",
    "pedal",
    "polito",
    "poly3",
    "python",
    "relative",
    "road-load",
    "road-load-inertia",
    "thesis",
    "thesis+fw",
    "tune",
    "uniform",
    "use",
    "vehicle",
    "warn",
    "wpd",
    "fastsim3",
];

/// A library message in the Python API's words: the library names a setting by its CLI flag,
/// the Python API by its keyword. `--name VALUE` is `name=VALUE`, a flag alone `name=`, a
/// switch `name=True` (`--no-report` is `report=False`).
pub fn python_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("--") {
        let before = rest[..i].chars().next_back();
        let after = &rest[i + 2..];
        let name_len = after
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
            .unwrap_or(after.len());
        let name = after[..name_len].trim_end_matches('-');
        let is_flag = !before.is_some_and(|c| c.is_alphanumeric() || c == '-' || c == '_')
            && name.starts_with(|c: char| c.is_ascii_lowercase());
        out.push_str(&rest[..i]);
        if !is_flag {
            out.push_str("--");
            rest = after;
            continue;
        }
        rest = &after[name.len()..];
        if let Some((_, keyword)) = SWITCHES.iter().find(|(flag, _)| *flag == name) {
            out.push_str(keyword);
            continue;
        }
        let keyword = RENAMED
            .iter()
            .find(|(flag, _)| *flag == name)
            .map_or_else(|| name.replace('-', "_"), |(_, k)| (*k).to_owned());
        out.push_str(&keyword);
        out.push('=');
        // A value after the flag joins it: `--losses FIT.json` is `losses=FIT.json`.
        if let Some(next) = rest.strip_prefix(' ') {
            let token = next.split(char::is_whitespace).next().unwrap_or("");
            let word = token.trim_end_matches(|c: char| ",.;:)`'\"".contains(c));
            let value_like = word.parse::<f64>().is_ok()
                || is_placeholder(word)
                || (word.contains(['=', ':', '.', '/', ',', '{']) && !word.starts_with(['(', '`']))
                || VALUE_WORDS.contains(&word);
            if !word.is_empty() && value_like {
                out.push_str(&python_value(word));
                rest = &next[word.len()..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Whether a flag's value is a placeholder for the user's (`FIT.json`, `θ_map`, `UNIT`).
fn is_placeholder(value: &str) -> bool {
    value.as_bytes().windows(2).any(|w| w[0].is_ascii_uppercase() && w[1].is_ascii_uppercase())
        || value.starts_with(|c: char| c.is_alphabetic() && !c.is_ascii())
}

/// A flag's value as Python writes it: a number or a placeholder (`FIT.json`, `θ_map`,
/// `START:STOP:STEP`) as it is, other text quoted (`model="auto"`).
fn python_value(value: &str) -> String {
    if value.parse::<f64>().is_ok() || is_placeholder(value) || value.starts_with(['"', '\'', '{']) {
        value.to_owned()
    } else {
        format!("\"{value}\"")
    }
}

/// The library's error as `EvldError`, its whole chain in the message (in the Python API's
/// words, [`python_text`]); a file that does not exist as `evld.EvldFileNotFoundError` (an
/// `EvldError` and a `FileNotFoundError`).
pub fn evld_error(e: &evld::Error) -> PyErr {
    let text = python_text(&e.chain_text());
    if is_missing_file(e) {
        let class = Python::attach(|py| {
            py.import("evld")
                .and_then(|m| m.getattr("EvldFileNotFoundError"))
                .and_then(|c| c.cast_into::<pyo3::types::PyType>().map_err(PyErr::from))
                .map(pyo3::Bound::unbind)
        });
        if let Ok(class) = class {
            return Python::attach(|py| PyErr::from_type(class.into_bound(py), text));
        }
    }
    EvldError::new_err(text)
}

/// Whether the error's chain holds a file that does not exist.
fn is_missing_file(e: &evld::Error) -> bool {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        // `evld::Error::Io` is transparent (its `source()` skips the IoError it holds), and a
        // step's cause is a boxed `evld::Error`.
        let error =
            c.downcast_ref::<evld::Error>().or_else(|| c.downcast_ref::<Box<evld::Error>>().map(|b| &**b));
        let io = c.downcast_ref::<evld::io::IoError>().or(match error {
            Some(evld::Error::Io(io)) => Some(io),
            _ => None,
        });
        if let Some(evld::io::IoError::Open { source, .. }) = io
            && source.kind() == std::io::ErrorKind::NotFound
        {
            return true;
        }
        cause = c.source();
    }
    false
}

/// (kind, text) pairs for Python's `warnings`.
pub fn warnings_of<'a>(warnings: impl Iterator<Item = &'a evld::Warning>) -> Vec<(String, String)> {
    warnings
        .map(|w| {
            let kind = serde_json::to_value(w.kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            (kind, python_text(&w.text))
        })
        .collect()
}

/// A refusal of a keyword's value, naming what is accepted.
fn bad(key: &str, value: &str, accepted: &str) -> PyErr {
    EvldError::new_err(format!("{key}={value:?}: one of {accepted}"))
}

/// The keyword `key`'s bad `value` as an `EvldError` naming the keyword (not Python's bare
/// `TypeError` or `OverflowError`), with the reason `error` gives.
fn named(key: &str, value: &Bound<'_, PyAny>, error: PyErr) -> PyErr {
    let given = value.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    let kind = value.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string());
    EvldError::new_err(format!("{key}={given} ({kind}): {}", error.value(value.py())))
}

/// `value.extract()` of a keyword, its error naming the keyword ([`named`]).
macro_rules! keyword {
    ($key:expr, $value:expr) => {
        $value.extract().map_err(|e| named($key, $value, PyErr::from(e)))
    };
    ($key:expr, $value:expr, $t:ty) => {
        $value.extract::<$t>().map_err(|e| named($key, $value, PyErr::from(e)))
    };
}

/// `duplicates="error"|"mean"`.
pub fn duplicates(value: &str) -> PyResult<evld::io::Duplicates> {
    match value {
        "error" => Ok(evld::io::Duplicates::Error),
        "mean" => Ok(evld::io::Duplicates::Mean),
        other => Err(bad("duplicates", other, "'error', 'mean'")),
    }
}

/// A map file's layout: detected, or a WebPlotDigitizer export.
pub fn map_format(value: &str) -> PyResult<evld::io::MapFormat> {
    match value {
        "auto" => Ok(evld::io::MapFormat::Auto),
        "wpd" => Ok(evld::io::MapFormat::Wpd),
        other => Err(bad("format", other, "'auto', 'wpd'")),
    }
}

fn quadrants(value: &str) -> PyResult<evld::fit::Quadrants> {
    match value {
        "both" => Ok(evld::fit::Quadrants::Both),
        "motoring" => Ok(evld::fit::Quadrants::Motoring),
        "generating" => Ok(evld::fit::Quadrants::Generating),
        other => Err(bad("quadrants", other, "'both', 'motoring', 'generating'")),
    }
}

/// The calibration's settings from the Python keywords (unknown ones are refused).
pub fn calibrate_settings(options: &Bound<'_, PyDict>) -> PyResult<CalibrateSettings> {
    let mut s = CalibrateSettings::default();
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        let text = || keyword!(&key, &value, String);
        match key.as_str() {
            "envelope_tolerance_pct" => s.envelope_tolerance_pct = keyword!(&key, &value)?,
            "envelope_sheet" => s.envelope_sheet = Some(keyword!(&key, &value)?),
            "keep_off_envelope" => s.keep_off_envelope = keyword!(&key, &value)?,
            "grid_step_rpm" => s.grid_step_rpm = Some(keyword!(&key, &value)?),
            "grid_step_nm" => s.grid_step_nm = Some(keyword!(&key, &value)?),
            "sheet" => s.reader.sheet = Some(text()?),
            "columns" => s.reader.columns = Some(text()?),
            "units" => s.reader.units = Some(text()?),
            "duplicates" => s.reader.duplicates = duplicates(&text()?)?,
            "format" => s.reader.format = map_format(&text()?)?,
            "regions" => {
                s.regions = Some(match keyword!(&key, &value, u32)? {
                    1 => RegionCount::One,
                    2 => RegionCount::Two,
                    n => return Err(bad("regions", &n.to_string(), "1, 2")),
                });
            }
            "continuity" => s.continuity = Some(keyword!(&key, &value)?),
            "base_speed_rpm" => s.base_speed_rpm = Some(keyword!(&key, &value)?),
            "weights" => {
                s.weights = match text()?.as_str() {
                    "uniform" => Weights::Uniform,
                    "relative" => Weights::Relative,
                    "efficiency" => Weights::Efficiency,
                    "cycle" => Weights::Cycle,
                    other => {
                        return Err(bad("weights", other, "'uniform', 'relative', 'efficiency', 'cycle'"));
                    }
                };
            }
            "cycle" => s.cycle = Some(keyword!(&key, &value, PathBuf)?),
            "vehicle" => s.vehicle = Some(keyword!(&key, &value, PathBuf)?),
            "quadrants" => s.quadrants = Some(quadrants(&text()?)?),
            "iron_exponent" => s.iron_exponent = keyword!(&key, &value)?,
            "model" => s.model = ModelChoice::from_name(&text()?).map_err(|e| evld_error(&e))?,
            "terms" => s.terms = Some(text()?),
            "fit_iron_exponent" => s.fit_iron_exponent = keyword!(&key, &value)?,
            "fit_base_speed" => s.fit_base_speed = keyword!(&key, &value)?,
            "shape" => {
                s.shape = match text()?.as_str() {
                    "none" => evld::fit::Shape::None,
                    "nonnegative" => evld::fit::Shape::Nonnegative,
                    "monotone" => evld::fit::Shape::Monotone,
                    other => return Err(bad("shape", other, "'none', 'nonnegative', 'monotone'")),
                };
            }
            "solver" => {
                s.solver = match text()?.as_str() {
                    "auto" => evld::fit::Solver::Auto,
                    "clarabel" => evld::fit::Solver::Clarabel,
                    other => return Err(bad("solver", other, "'auto', 'clarabel'")),
                };
            }
            "folds" => s.folds = Some(keyword!(&key, &value)?),
            "report" => s.report = keyword!(&key, &value)?,
            "map_winding_temp_c" => s.map_winding_temp_c = Some(keyword!(&key, &value)?),
            "efficiency_range" => {
                let range = match value.extract::<(f64, f64)>() {
                    Ok((lo, hi)) => format!("{lo}:{hi}"),
                    Err(_) => text()?,
                };
                s.efficiency_range_pct = Some(
                    evld::calibrate::parse_efficiency_range(&range)
                        .map_err(|e| EvldError::new_err(format!("efficiency_range={range:?}: {e}")))?,
                );
            }
            other => return Err(EvldError::new_err(format!("calibrate: unknown keyword {other:?}"))),
        }
    }
    Ok(s)
}

/// The simulation's settings from the Python keywords (unknown ones are refused).
pub fn simulate_settings(options: &Bound<'_, PyDict>) -> PyResult<SimulateSettings> {
    let mut s = SimulateSettings::default();
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        let text = || keyword!(&key, &value, String);
        match key.as_str() {
            "model" => {
                s.model = match keyword!(&key, &value, u32)? {
                    1 => evld::sim::DriverModel::Pedal,
                    2 => evld::sim::DriverModel::Force,
                    n => return Err(bad("model", &n.to_string(), "1 (pedal), 2 (force)")),
                };
            }
            "cycle" => s.cycle = Some(keyword!(&key, &value, PathBuf)?),
            "vehicle" => s.vehicle = Some(keyword!(&key, &value, PathBuf)?),
            "motor" => s.motor = Some(keyword!(&key, &value, PathBuf)?),
            "envelope" => s.envelope = Some(keyword!(&key, &value, PathBuf)?),
            "losses" => {
                s.losses = if let Ok(c) = value.extract::<(f64, f64, f64, f64)>() {
                    Losses::Coefficients(
                        evld::simulate::loss_model(&format!("{},{},{},{}", c.0, c.1, c.2, c.3))
                            .map_err(|e| evld_error(&e))?,
                    )
                } else {
                    let spec = keyword!(&key, &value, PathBuf)?;
                    Losses::parse(&spec.to_string_lossy()).map_err(|e| evld_error(&e))?
                };
            }
            "on_missing_quadrant" => {
                s.on_missing_quadrant = match text()?.as_str() {
                    "mirror" => MissingQuadrant::Mirror,
                    "error" => MissingQuadrant::Error,
                    other => return Err(bad("on_missing_quadrant", other, "'mirror', 'error'")),
                };
            }
            "thesis" => s.thesis = keyword!(&key, &value)?,
            "mix_motor" => s.mix_motor = keyword!(&key, &value)?,
            "feed_forward" => {
                s.feed_forward = match text()?.as_str() {
                    "road-load" => evld::sim::FeedForward::RoadLoad,
                    "road-load-inertia" => evld::sim::FeedForward::RoadLoadAndInertia,
                    other => return Err(bad("feed_forward", other, "'road-load', 'road-load-inertia'")),
                };
            }
            "gains" => {
                s.gains = match text()?.as_str() {
                    "vehicle" => Gains::Vehicle,
                    "tune" => Gains::Tune,
                    other => return Err(bad("gains", other, "'vehicle', 'tune'")),
                };
            }
            "on_trace_miss" => {
                s.on_trace_miss = match text()?.as_str() {
                    "warn" => TraceMissPolicy::Warn,
                    "error" => TraceMissPolicy::Error,
                    "ignore" => TraceMissPolicy::Ignore,
                    other => return Err(bad("on_trace_miss", other, "'warn', 'error', 'ignore'")),
                };
            }
            "efficiency_from" => {
                s.efficiency_from = match text()?.as_str() {
                    "model" => EfficiencySource::Model,
                    "map" => EfficiencySource::Map,
                    other => return Err(bad("efficiency_from", other, "'model', 'map'")),
                };
            }
            "winding_temp_c" => s.winding_temp_c = Some(keyword!(&key, &value)?),
            "gear_ratio" => {
                let spec = if let Ok(r) = value.extract::<f64>() { r.to_string() } else { text()? };
                s.gear_ratio = Some(evld::simulate::GearRatio::parse(&spec).map_err(|e| evld_error(&e))?);
            }
            "report" => s.report = keyword!(&key, &value)?,
            "strict" => s.strict = keyword!(&key, &value)?,
            other => return Err(EvldError::new_err(format!("simulate: unknown keyword {other:?}"))),
        }
    }
    Ok(s)
}
