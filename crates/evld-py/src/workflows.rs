//! `evld.export`, `evld.scale`, `evld.tune`, `evld.sweep` and the batch of `evld.calibrate`:
//! the CLI's other commands, each the library's function with the Python values converted.

use crate::convert::{evld_error, simulate_settings, warnings_of};
use crate::{EvldError, NativeCalibration, commit};
use evld::export::{ExportFormat, ExportSettings, FastsimWeighting};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// The fit a function was given: a fit.json file, or a calibration made in Python.
fn fit_source(
    path: Option<PathBuf>,
    calibration: Option<&NativeCalibration>,
) -> PyResult<(PathBuf, Option<&NativeCalibration>)> {
    match (path, calibration) {
        (Some(p), None) => Ok((p, None)),
        (None, Some(c)) => Ok((PathBuf::from(&c.name), Some(c))),
        _ => Err(EvldError::new_err("fit: give a fit.json path or a Calibration")),
    }
}

/// The export format by its CLI name.
fn export_format(value: &str) -> PyResult<ExportFormat> {
    Ok(match value {
        "matlab" => ExportFormat::Matlab,
        "python" => ExportFormat::Python,
        "lut-csv" => ExportFormat::LutCsv,
        "lut-xlsx" => ExportFormat::LutXlsx,
        "mat" => ExportFormat::Mat,
        "fastsim" => ExportFormat::Fastsim,
        "fastsim3" => ExportFormat::Fastsim3,
        "json" => ExportFormat::Json,
        other => {
            return Err(EvldError::new_err(format!(
                "to={other:?}: one of 'matlab', 'python', 'lut-csv', 'lut-xlsx', 'mat', 'fastsim', 'fastsim3', 'json'"
            )));
        }
    })
}

/// Export a fit (a fit.json `path` or a `calibration`) `to` a format, written to `out`
/// (default beside the fit.json); the files written.
#[pyfunction]
#[pyo3(signature = (path, calibration, to, out, grid_step_rpm, grid_step_nm, weighting, vehicle, cycle, base_vehicle))]
#[allow(clippy::too_many_arguments, reason = "the CLI's export flags, one argument each")]
pub fn export(
    py: Python<'_>,
    path: Option<PathBuf>,
    calibration: Option<PyRef<'_, NativeCalibration>>,
    to: &str,
    out: Option<PathBuf>,
    grid_step_rpm: f64,
    grid_step_nm: f64,
    weighting: &str,
    vehicle: Option<PathBuf>,
    cycle: Option<PathBuf>,
    base_vehicle: Option<PathBuf>,
) -> PyResult<Vec<PathBuf>> {
    let (name, calibration) = fit_source(path, calibration.as_deref())?;
    let to = export_format(to)?;
    if calibration.is_some_and(|c| c.name == crate::CALIBRATION_NAME) && out.is_none() {
        return Err(EvldError::new_err(
            "out: a Calibration made in Python has no fit.json to write beside: give out=",
        ));
    }
    let weighting = match weighting {
        "use" => FastsimWeighting::Use,
        "envelope" => FastsimWeighting::Envelope,
        other => return Err(EvldError::new_err(format!("weighting={other:?}: one of 'use', 'envelope'"))),
    };
    let settings = ExportSettings {
        out,
        grid_step_rpm,
        grid_step_nm,
        weighting,
        vehicle,
        cycle,
        base_vehicle,
        ..ExportSettings::new(name, to)
    };
    py.detach(|| {
        let set = match calibration {
            Some(c) => evld::export::export_fit(&c.file, &settings),
            None => evld::export::export(&settings),
        }
        .map_err(|e| evld_error(&e))?;
        commit(set)
    })
}

/// A scaled motor: its fit.json, the factors, and its files.
#[pyclass(module = "evld._native", frozen)]
pub struct NativeScaled {
    scaled: evld::scale::Scaled,
}

#[pymethods]
impl NativeScaled {
    /// The scaled motor as a calibration (its model, envelope and fit.json).
    fn calibration(&self) -> PyResult<NativeCalibration> {
        let text = String::from_utf8(self.scaled.fit_json_bytes().map_err(|e| evld_error(&e))?)
            .map_err(|e| EvldError::new_err(e.to_string()))?;
        NativeCalibration::new(text, "the scaled fit.json", None, Vec::new())
    }

    /// (s_T, s_ω): the torque factor up to the corner and the top speed's factor.
    #[getter]
    fn factors(&self) -> (f64, f64) {
        (self.scaled.torque_factor, self.scaled.speed_factor)
    }

    /// s_P: the mechanical power's (and losses') factor at corresponding points.
    #[getter]
    fn power_factor(&self) -> f64 {
        self.scaled.law.power_factor()
    }

    /// The corner moved, when it was: (source base speed, scaled base speed) [rad/s].
    #[getter]
    fn corner_radps(&self) -> Option<(f64, f64)> {
        self.scaled.law.corner.map(|c| (c.from_radps, c.to_radps))
    }

    /// What scaling found: (kind, text) pairs.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        warnings_of(self.scaled.notes.iter())
    }

    /// Write fit.json, envelope.csv, map.csv (when the source map was read) and the report
    /// under `folder`; the files written.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf, report: bool) -> PyResult<Vec<PathBuf>> {
        py.detach(|| commit(self.scaled.outputs(&folder, report).map_err(|e| evld_error(&e))?))
    }
}

/// Scale a fit (a fit.json `path` or a `calibration`) by the targets, as `evld scale`.
#[pyfunction]
#[pyo3(signature = (path, calibration, torque_factor, speed_factor, peak_torque_nm, top_speed_rpm, peak_power_kw, base_speed_rpm))]
#[allow(clippy::too_many_arguments, reason = "the CLI's scale flags, one argument each")]
pub fn scale(
    py: Python<'_>,
    path: Option<PathBuf>,
    calibration: Option<PyRef<'_, NativeCalibration>>,
    torque_factor: Option<f64>,
    speed_factor: Option<f64>,
    peak_torque_nm: Option<f64>,
    top_speed_rpm: Option<f64>,
    peak_power_kw: Option<f64>,
    base_speed_rpm: Option<f64>,
) -> PyResult<NativeScaled> {
    let (name, calibration) = fit_source(path, calibration.as_deref())?;
    let targets = evld::scale::ScaleTargets {
        torque_factor,
        speed_factor,
        peak_torque_nm,
        top_speed_rpm,
        peak_power_kw,
        base_speed_rpm,
    };
    let scaled = py
        .detach(|| match calibration {
            Some(c) => evld::scale::scale_text(&c.fit_json, &name, &targets),
            None => evld::scale::scale(&name, &targets),
        })
        .map_err(|e| evld_error(&e))?;
    Ok(NativeScaled { scaled })
}

/// Tune the PID gains, as `evld tune`: `(start, tuned, iterations, fragment, warnings)`,
/// each set of gains `(kp, ki, kd, rms_error_mps, command_variation_per_step,
/// limited_steps, cost)`.
#[pyfunction]
#[pyo3(signature = (model, cycle, vehicle, motor, envelope, oscillation_weight, thesis))]
#[allow(clippy::too_many_arguments, reason = "the CLI's tune flags, one argument each")]
#[allow(clippy::type_complexity, reason = "a tuple the Python wrapper unpacks")]
pub fn tune(
    py: Python<'_>,
    model: u32,
    cycle: Option<PathBuf>,
    vehicle: Option<PathBuf>,
    motor: Option<PathBuf>,
    envelope: Option<PathBuf>,
    oscillation_weight: f64,
    thesis: bool,
) -> PyResult<(
    (f64, f64, f64, f64, f64, usize, f64),
    (f64, f64, f64, f64, f64, usize, f64),
    u64,
    String,
    Vec<(String, String)>,
)> {
    let model = match model {
        1 => evld::sim::DriverModel::Pedal,
        2 => evld::sim::DriverModel::Force,
        n => return Err(EvldError::new_err(format!("model={n}: one of 1 (pedal), 2 (force)"))),
    };
    let request =
        evld::tune::TuneRequest { model, cycle, vehicle, motor, envelope, oscillation_weight, thesis };
    let tuned = py.detach(|| evld::tune::tune(&request)).map_err(|e| evld_error(&e))?;
    let r = &tuned.result;
    let row = |g: evld::sim::PidGains, s: evld::sim::TrackingScore| {
        (g.kp, g.ki, g.kd, s.rms_error_mps, s.command_variation_per_step, s.limited_steps, s.cost)
    };
    Ok((
        row(r.start, r.start_score),
        row(r.tuned, r.tuned_score),
        r.iterations,
        tuned.fragment(),
        warnings_of(tuned.warnings.iter()),
    ))
}

/// A finished sweep: its points and what it needs for its report.
#[pyclass(module = "evld._native", frozen)]
pub struct NativeSweep {
    inputs: evld::simulate::SimInputs,
    axes: Vec<evld::sweep::SweepAxis>,
    points: Vec<evld::sweep::SweepPoint>,
}

#[pymethods]
impl NativeSweep {
    /// sweep.csv's columns: the variables', then the figures (NaN where a point did not
    /// run), `trace_misses` and `not_run` as text.
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (i, axis) in self.axes.iter().enumerate() {
            let values: Vec<f64> = self.points.iter().map(|p| p.values[i]).collect();
            dict.set_item(axis.variable.name(), values.into_pyarray(py))?;
        }
        let figure = |f: fn(&evld::sweep::SweepResult) -> f64| -> Vec<f64> {
            self.points.iter().map(|p| p.outcome.as_ref().map_or(f64::NAN, f)).collect()
        };
        dict.set_item("consumption_wh_per_km", figure(|r| r.consumption_wh_per_km).into_pyarray(py))?;
        dict.set_item("battery_energy_wh", figure(|r| r.battery_energy_wh).into_pyarray(py))?;
        dict.set_item("distance_km", figure(|r| r.distance_km).into_pyarray(py))?;
        dict.set_item("range_km", figure(|r| r.range_km.unwrap_or(f64::NAN)).into_pyarray(py))?;
        dict.set_item("limited_steps", figure(|r| r.limited_steps as f64).into_pyarray(py))?;
        let misses: Vec<String> = self
            .points
            .iter()
            .map(|p| p.outcome.as_ref().map(|r| r.trace_misses.join(";")).unwrap_or_default())
            .collect();
        dict.set_item("trace_misses", misses)?;
        let not_run: Vec<String> =
            self.points.iter().map(|p| p.outcome.as_ref().err().cloned().unwrap_or_default()).collect();
        dict.set_item("not_run", not_run)?;
        Ok(dict)
    }

    /// The point of lowest consumption among those that followed the cycle (else among all
    /// that ran): its index, and whether it followed.
    #[getter]
    fn best(&self) -> Option<(usize, bool)> {
        let (best, followed) = evld::sweep::best(&self.points)?;
        let index = self.points.iter().position(|p| std::ptr::eq(p, best))?;
        Some((index, followed))
    }

    /// The warnings of the base run's inputs: (kind, text) pairs.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        warnings_of(self.inputs.warnings.iter())
    }

    /// Write sweep.csv and (unless turned off) the report under `folder`; the files written.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf, report: bool) -> PyResult<Vec<PathBuf>> {
        py.detach(|| {
            let set = evld::sweep::sweep_outputs(&self.inputs, &self.axes, &self.points, &folder, report)
                .map_err(|e| evld_error(&e))?;
            commit(set)
        })
    }
}

/// Sweep the variables `axes` ((name, values) pairs, in order: their product) around the
/// simulation `options` describes, as `evld sweep`; `calibration` stands for `losses`, and
/// `vehicle` (a dict of the vehicle file's tables) for the file.
#[pyfunction]
#[pyo3(signature = (options, axes, calibration=None, vehicle=None))]
pub fn sweep(
    py: Python<'_>,
    options: &Bound<'_, PyDict>,
    axes: Vec<(String, Vec<f64>)>,
    calibration: Option<PyRef<'_, NativeCalibration>>,
    vehicle: Option<Bound<'_, PyDict>>,
) -> PyResult<NativeSweep> {
    let mut base = simulate_settings(options)?;
    if let Some(dict) = vehicle {
        base.given_vehicle = Some(crate::vehicle::spec_of(&dict)?);
    }
    if let Some(c) = calibration {
        base.losses = c.losses_setting();
    }
    let mut typed = Vec::with_capacity(axes.len());
    for (name, values) in axes {
        let variable = match name.as_str() {
            "gear_ratio" => evld::sweep::SweepVariable::GearRatio,
            "mass_kg" => evld::sweep::SweepVariable::MassKg,
            "torque_factor" => evld::sweep::SweepVariable::TorqueFactor,
            "speed_factor" => evld::sweep::SweepVariable::SpeedFactor,
            other => {
                return Err(EvldError::new_err(format!(
                    "sweep: unknown variable {other:?} (gear_ratio, mass_kg, torque_factor, speed_factor)"
                )));
            }
        };
        typed.push(evld::sweep::SweepAxis { variable, values });
    }
    let (inputs, points) =
        py.detach(|| evld::sweep::sweep(&base, &typed, &|| ())).map_err(|e| evld_error(&e))?;
    Ok(NativeSweep { inputs, axes: typed, points })
}

/// The default folder `evld scale` writes to for `fit` and its factors.
#[pyfunction]
pub fn scale_default_out(fit: PathBuf, torque_factor: f64, speed_factor: f64) -> PathBuf {
    evld::scale::default_out(Path::new(&fit), torque_factor, speed_factor)
}

/// The values `START:STOP:STEP` (or one number) names, as the CLI's sweep flags read them;
/// `name` is the variable, for messages.
#[pyfunction]
pub fn parse_range(name: &str, spec: &str) -> PyResult<Vec<f64>> {
    evld::sweep::parse_range(name, spec).map_err(|e| evld_error(&e))
}

/// Write `bytes` to `path` (a temporary file, then renamed); the path written.
#[pyfunction]
pub fn write_file(path: PathBuf, bytes: Vec<u8>) -> PyResult<Vec<PathBuf>> {
    let mut set = evld::io::OutputSet::new();
    set.add(path, bytes);
    commit(set)
}

/// A library message in the Python API's words ([`crate::convert::python_text`]).
#[pyfunction]
pub fn python_text(text: &str) -> String {
    crate::convert::python_text(text)
}

/// The limit on every input's size [MB] (`None`: leave it), as the CLI's `--max-input-mb`; the
/// limit in force.
#[pyfunction]
#[pyo3(signature = (mb=None))]
pub fn max_input_mb(mb: Option<u64>) -> PyResult<u64> {
    if let Some(mb) = mb {
        if mb == 0 {
            return Err(EvldError::new_err("max_input_mb=0: must be 1 or more"));
        }
        evld::io::set_max_input_bytes(mb.saturating_mul(1_000_000));
    }
    Ok(evld::io::max_input_bytes() / 1_000_000)
}
