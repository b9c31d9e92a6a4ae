//! `evld._native`: the evld library for Python. The Python package `evld`
//! (python/evld/__init__.py) wraps these functions into its public API; every decision is
//! the library's, this module only converts Python values to its settings and its results to
//! Python values (NumPy arrays in and out). The GIL is released around the library's work.

#![allow(clippy::needless_pass_by_value, reason = "PyO3 functions take their arguments by value")]

mod certify;
mod convert;
mod table;
mod vehicle;
mod workflows;

use convert::{calibrate_settings, evld_error, simulate_settings, warnings_of};
use evld::calibrate::{Calibrated, MapInput};
use evld::fit::FittedLosses;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

pyo3::create_exception!(
    evld,
    EvldError,
    pyo3::exceptions::PyValueError,
    "An input or setting evld refuses; the message names the file, sheet, row and column."
);

/// Write an output set (temporary files, then renamed: all or nothing) and list the files.
pub(crate) fn commit(set: evld::io::OutputSet<'_>) -> PyResult<Vec<PathBuf>> {
    set.commit_with(None).map_err(|e| evld_error(&evld::Error::from(e)))
}

/// The files bundled into evld: (name, what it is, bytes) each.
#[pyfunction]
fn bundled_files(py: Python<'_>) -> Vec<(&'static str, &'static str, Bound<'_, pyo3::types::PyBytes>)> {
    evld::io::source::BUNDLED_FILES
        .iter()
        .map(|f| (f.name, f.what, pyo3::types::PyBytes::new(py, f.bytes)))
        .collect()
}

/// A map file's points as arrays: `(speed_rpm, torque_nm, efficiency, notes, warnings,
/// envelope, weights)`, the envelope `(speed_rpm, max_torque_nm)` or `None`, the weights the
/// points' own (a digitized map's contour lengths) or `None`.
#[pyfunction]
#[pyo3(signature = (path, sheet=None, columns=None, units=None, duplicates="error", format="auto", table=None))]
#[allow(clippy::type_complexity, reason = "a tuple the Python wrapper unpacks")]
#[allow(clippy::too_many_arguments, reason = "the CLI's reader flags, one argument each")]
fn read_map<'py>(
    py: Python<'py>,
    path: PathBuf,
    sheet: Option<String>,
    columns: Option<String>,
    units: Option<String>,
    duplicates: &str,
    format: &str,
    table: Option<table::Table<'py>>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Vec<String>,
    Vec<String>,
    Option<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)>,
    Option<Bound<'py, PyArray1<f64>>>,
)> {
    let reader = evld::calibrate::ReaderSettings {
        sheet,
        columns,
        units,
        duplicates: convert::duplicates(duplicates)?,
        format: convert::map_format(format)?,
    };
    let options = reader.options().map_err(|e| evld_error(&e))?;
    let map = match &table {
        Some(t) => table::map_from_table(py, &path.to_string_lossy(), t, &options)?,
        None => py
            .detach(|| evld::io::read_motor_map_with(&path, &options))
            .map_err(|e| evld_error(&evld::Error::from(e).context_of("reading the motor map")))?,
    };
    let points = map.map.points();
    let column = |f: fn(&evld::sim::MapPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
    let envelope = map.envelope.as_ref().map(|e| {
        let rpm: Vec<f64> = e.shaft_speed_radps().iter().map(|&w| evld::io::units::radps_to_rpm(w)).collect();
        (rpm.into_pyarray(py), e.max_torque_nm().to_vec().into_pyarray(py))
    });
    Ok((
        column(|p| evld::io::units::radps_to_rpm(p.shaft_speed_radps)).into_pyarray(py),
        column(|p| p.torque_nm).into_pyarray(py),
        column(|p| p.efficiency_frac).into_pyarray(py),
        map.notes.clone(),
        map.warnings.clone(),
        envelope,
        map.point_weights.clone().map(|w| w.into_pyarray(py)),
    ))
}

/// What a calibration made in Python is called in messages and in what reads it.
const CALIBRATION_NAME: &str = "the calibration";

/// A calibration: its fit.json (the text, and read once), the model it describes, and (when
/// calibrated here) what its report needs.
#[pyclass(module = "evld._native", frozen)]
struct NativeCalibration {
    fit_json: String,
    /// Its name in messages: the fit.json's path, or [`CALIBRATION_NAME`].
    name: String,
    file: evld::fit_file::FitFile,
    losses: FittedLosses,
    /// The envelope the model was fitted under (fit.json's `model.envelope`).
    envelope: evld::sim::MotorEnvelope,
    done: Option<Calibrated>,
    warnings: Vec<(String, String)>,
}

impl NativeCalibration {
    /// A calibration of fit.json's text (`name` for messages).
    fn new(
        fit_json: String,
        name: &str,
        done: Option<Calibrated>,
        warnings: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let path = Path::new(name);
        let fail = |e: evld::Error| evld_error(&e.context_of("reading the fitted model"));
        let file = evld::fit_file::parse_fit_file(&fit_json, path).map_err(|e| fail(e.into()))?;
        let losses = file.losses(path).map_err(|e| fail(e.into()))?;
        let envelope = file.model.motor_envelope().map_err(|e| fail(e.into()))?;
        Ok(Self { fit_json, name: name.to_owned(), file, losses, envelope, done, warnings })
    }

    /// The simulation's losses: this fit, read.
    fn losses_setting(&self) -> evld::simulate::Losses {
        evld::simulate::Losses::Fitted { file: Box::new(self.file.clone()), name: self.name.clone() }
    }

    /// `f` of each (torque, speed) point with the machine turned forwards (a point at −ω is the
    /// same machine turning backwards: (T, −ω) is (−T, ω)); NaN outside the envelope unless
    /// `extrapolate`.
    fn each<'py>(
        &self,
        py: Python<'py>,
        torque_nm: &PyReadonlyArray1<'py, f64>,
        shaft_speed_radps: &PyReadonlyArray1<'py, f64>,
        extrapolate: bool,
        f: impl Fn(f64, f64) -> f64 + Sync,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, w) = (torque_nm.as_slice()?, shaft_speed_radps.as_slice()?);
        let out: Vec<f64> = py.detach(|| {
            t.iter()
                .zip(w)
                .map(|(&t, &w)| {
                    if !extrapolate && !self.envelope.contains(t, w) {
                        return f64::NAN;
                    }
                    if w < 0.0 { f(-t, -w) } else { f(t, w) }
                })
                .collect()
        });
        Ok(out.into_pyarray(py))
    }
}

#[pymethods]
impl NativeCalibration {
    /// fit.json's text.
    #[getter]
    fn fit_json(&self) -> &str {
        &self.fit_json
    }

    /// The warnings: (kind, text) pairs, in order.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        self.warnings.clone()
    }

    /// The model's loss [W] at each (torque [N·m], shaft speed [rad/s]); NaN outside the
    /// envelope unless `extrapolate`.
    fn loss<'py>(
        &self,
        py: Python<'py>,
        torque_nm: PyReadonlyArray1<'py, f64>,
        shaft_speed_radps: PyReadonlyArray1<'py, f64>,
        extrapolate: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.each(py, &torque_nm, &shaft_speed_radps, extrapolate, |t, w| self.losses.loss_w(t, w))
    }

    /// The model's efficiency [fraction] at each point (motoring P/(P + loss), generating
    /// (|P| − loss)/|P| floored at 0; NaN where no power flows, and outside the envelope
    /// unless `extrapolate`).
    fn efficiency<'py>(
        &self,
        py: Python<'py>,
        torque_nm: PyReadonlyArray1<'py, f64>,
        shaft_speed_radps: PyReadonlyArray1<'py, f64>,
        extrapolate: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.each(py, &torque_nm, &shaft_speed_radps, extrapolate, |t, w| {
            evld::sim::motor_efficiency_frac(t * w, self.losses.loss_w(t, w)).unwrap_or(f64::NAN)
        })
    }

    /// Whether each point lies under the envelope (either direction, either quadrant).
    fn inside<'py>(
        &self,
        py: Python<'py>,
        torque_nm: PyReadonlyArray1<'py, f64>,
        shaft_speed_radps: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Vec<bool>> {
        let (t, w) = (torque_nm.as_slice()?, shaft_speed_radps.as_slice()?);
        Ok(py.detach(|| t.iter().zip(w).map(|(&t, &w)| self.envelope.contains(t, w)).collect()))
    }

    /// The envelope: (speed [rpm], max torque [N·m]).
    #[getter]
    fn envelope<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let rpm: Vec<f64> =
            self.envelope.shaft_speed_radps().iter().map(|&w| evld::io::units::radps_to_rpm(w)).collect();
        (rpm.into_pyarray(py), self.envelope.max_torque_nm().to_vec().into_pyarray(py))
    }

    /// Write fit.json to `path` (a temporary file, then renamed).
    fn write_json(&self, path: PathBuf) -> PyResult<()> {
        let mut set = evld::io::OutputSet::new();
        set.add(path, self.fit_json.clone().into_bytes());
        commit(set).map(|_| ())
    }

    /// Write every output of the calibration (fit.json, loss_map.csv, the datasheets and the
    /// HTML report) under `folder`; the files written.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf) -> PyResult<Vec<PathBuf>> {
        let Some(done) = &self.done else {
            return Err(EvldError::new_err(
                "this calibration was read from fit.json: its report needs the map; calibrate again to write one",
            ));
        };
        py.detach(|| {
            let set = done.outputs(&folder).map_err(|e| evld_error(&e))?;
            commit(set)
        })
    }

    /// A calibration from fit.json's text (`name` for messages).
    #[staticmethod]
    fn from_json(text: String, name: String) -> PyResult<Self> {
        Self::new(text, &name, None, Vec::new())
    }
}

/// Calibrate a map file (`path`) or a table (`table`: column names and columns, read as the
/// CSV file it would be, named `table_name`), with the settings of `options` (a dict); the
/// envelope likewise, a file or a table.
#[pyfunction]
#[pyo3(signature = (path, table, envelope_path, envelope_table, options, table_name="the map table"))]
fn calibrate(
    py: Python<'_>,
    path: Option<PathBuf>,
    table: Option<table::Table<'_>>,
    envelope_path: Option<PathBuf>,
    envelope_table: Option<table::Table<'_>>,
    options: &Bound<'_, PyDict>,
    table_name: &str,
) -> PyResult<NativeCalibration> {
    let mut settings = calibrate_settings(options)?;
    settings.envelope = envelope_path;
    let read_options = settings.reader.options().map_err(|e| evld_error(&e))?;
    let envelope = match &envelope_table {
        Some(t) => Some(table::envelope_from_table(py, "the envelope table", t, &read_options)?),
        None => None,
    };
    let input = match (path, table) {
        (Some(path), None) => {
            if envelope.is_some() {
                return Err(EvldError::new_err(
                    "envelope: with a map file, give the envelope as a file path (or none)",
                ));
            }
            MapInput::file(path)
        }
        (None, Some(t)) => {
            let mut map = table::map_from_table(py, table_name, &t, &read_options)?;
            if envelope.is_some() {
                map.envelope = envelope;
            }
            MapInput::Read { map: Box::new(map), name: table_name.to_owned() }
        }
        _ => return Err(EvldError::new_err("map: give a file path or a table, not both")),
    };
    let done = py.detach(|| evld::calibrate::calibrate(&input, &settings)).map_err(|e| evld_error(&e))?;
    NativeCalibration::of(done)
}

impl NativeCalibration {
    /// A calibration made here.
    fn of(done: Calibrated) -> PyResult<Self> {
        let fit_json = String::from_utf8(done.fit_json().map_err(|e| evld_error(&e))?)
            .map_err(|e| EvldError::new_err(e.to_string()))?;
        let warnings = warnings_of(done.run.warnings.iter().chain(&done.warnings));
        Self::new(fit_json, CALIBRATION_NAME, Some(done), warnings)
    }
}

/// One map of a batch: its path, and its calibration or the error's message.
type MapOutcome = (PathBuf, Option<NativeCalibration>, Option<String>);

/// Calibrate several map files (`given`: files and folders, expanded as `evld calibrate`
/// does, each map with its paired envelope unless `envelope_path` is given), in parallel:
/// per map its path and its calibration, or the error's message.
#[pyfunction]
#[pyo3(signature = (given, envelope_path, options))]
fn calibrate_many(
    py: Python<'_>,
    given: Vec<PathBuf>,
    envelope_path: Option<PathBuf>,
    options: &Bound<'_, PyDict>,
) -> PyResult<Vec<MapOutcome>> {
    use rayon::prelude::*;
    let mut settings = calibrate_settings(options)?;
    settings.envelope = envelope_path;
    let (maps, _) = evld::calibrate::expand_maps(&given).map_err(|e| evld_error(&e))?;
    let done: Vec<evld::Result<Calibrated>> = py.detach(|| {
        maps.par_iter()
            .map(|m| {
                let input = MapInput::File { path: m.path.clone(), paired_envelope: m.envelope.clone() };
                evld::calibrate::calibrate(&input, &settings)
            })
            .collect()
    });
    maps.into_iter()
        .zip(done)
        .map(|(m, d)| match d {
            Ok(done) => Ok((m.path, Some(NativeCalibration::of(done)?), None)),
            Err(e) => Ok((m.path, None, Some(convert::python_text(&e.chain_text())))),
        })
        .collect()
}

/// A finished simulation.
#[pyclass(module = "evld._native", frozen)]
struct NativeSimRun {
    run: evld::simulate::SimRun,
    report: bool,
}

#[pymethods]
impl NativeSimRun {
    /// summary.json's text.
    #[getter]
    fn summary_json(&self) -> PyResult<String> {
        let bytes = self.run.summary_json().map_err(|e| evld_error(&e))?;
        String::from_utf8(bytes).map_err(|e| EvldError::new_err(e.to_string()))
    }

    /// trace.csv's columns at full precision: a dict of NumPy arrays by column name.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, values) in evld::io::trace_columns(&self.run.trace) {
            dict.set_item(name, values.into_pyarray(py))?;
        }
        Ok(dict)
    }

    /// The warnings: (kind, text) pairs, in order.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        warnings_of(self.run.inputs.warnings.iter().chain(&self.run.warnings))
    }

    /// Write trace.csv, summary.json and (unless turned off) the report under `folder`.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf) -> PyResult<Vec<PathBuf>> {
        py.detach(|| {
            let set = self.run.outputs(&folder, self.report).map_err(|e| evld_error(&e))?;
            commit(set)
        })
    }
}

/// Simulate with the settings of `options` (a dict); `cycle_arrays` (time [s], speed [km/h])
/// and `vehicle` (a vehicle file's tables, as a dict) stand in for files; `calibration` is the
/// losses.
#[pyfunction]
#[pyo3(signature = (options, cycle_arrays=None, vehicle=None, calibration=None, motor_table=None, envelope_table=None))]
#[allow(clippy::too_many_arguments, reason = "each input a file or its in-memory form")]
fn simulate(
    py: Python<'_>,
    options: &Bound<'_, PyDict>,
    cycle_arrays: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, f64>)>,
    vehicle: Option<Bound<'_, PyDict>>,
    calibration: Option<PyRef<'_, NativeCalibration>>,
    motor_table: Option<table::Table<'_>>,
    envelope_table: Option<table::Table<'_>>,
) -> PyResult<NativeSimRun> {
    let mut settings = simulate_settings(options)?;
    // Tables are read as the CSV files they would be, by these names, through the readers.
    let mut held = Vec::new();
    if let Some(t) = &motor_table {
        let (name, bytes) = table::held_table("the motor table", t, "reading the motor map")?;
        settings.motor = Some(name.clone());
        held.push((name, bytes));
    }
    if let Some(t) = &envelope_table {
        let (name, bytes) = table::held_table("the envelope table", t, "reading the torque envelope")?;
        settings.envelope = Some(name.clone());
        held.push((name, bytes));
    }
    if let Some((time_s, speed_kmh)) = cycle_arrays {
        let speed_mps = speed_kmh.as_slice()?.iter().map(|&v| evld::sim::units::kmh_to_mps(v)).collect();
        let cycle = evld::sim::DriveCycle::new("the cycle arrays", time_s.as_slice()?.to_vec(), speed_mps)
            .map_err(|e| evld_error(&evld::Error::from(e).context_of("the cycle arrays")))?;
        settings.given_cycle = Some(cycle);
    }
    if let Some(dict) = vehicle {
        settings.given_vehicle = Some(vehicle::spec_of(&dict)?);
    }
    if let Some(calibration) = calibration {
        settings.losses = calibration.losses_setting();
    }
    let report = settings.report;
    let run = py
        .detach(|| table::with_held(&held, || evld::simulate::simulate(&settings)))
        .map_err(|e| evld_error(&e))?;
    Ok(NativeSimRun { run, report })
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("EvldError", m.py().get_type::<EvldError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(read_map, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_files, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_many, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_class::<NativeCalibration>()?;
    m.add_function(wrap_pyfunction!(workflows::export, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::scale, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::scale_default_out, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::tune, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::parse_range, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::python_text, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::max_input_mb, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::write_file, m)?)?;
    m.add_class::<workflows::NativeScaled>()?;
    m.add_class::<workflows::NativeSweep>()?;
    m.add_class::<NativeSimRun>()?;
    m.add_function(wrap_pyfunction!(certify::certify_list_native, m)?)?;
    m.add_function(wrap_pyfunction!(certify::certify_car_native, m)?)?;
    m.add_class::<certify::NativeListCertification>()?;
    m.add_class::<certify::NativeCarCertification>()?;
    Ok(())
}
