//! `evld.certify`: EPA's procedure for one car or a test car list, results as columns.

use crate::convert::evld_error;
use crate::{EvldError, commit};
use evld::certify::car::{CarCertification, CarSettings, certify_car};
use evld::certify::list::{ListCertification, ListSettings, certify_list};
use evld::certify::{Certification, CycleFigures, mpge_of};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A list run.
#[pyclass(module = "evld._native", frozen)]
pub(crate) struct NativeListCertification {
    done: ListCertification,
    report: bool,
}

#[pymethods]
impl NativeListCertification {
    /// certify.csv's columns at full precision: numbers as NumPy arrays (NaN where a row has
    /// none), text as lists.
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.done.rows;
        let d = PyDict::new(py);
        let text =
            |f: &dyn Fn(&evld::certify::fleet::CertifyRow) -> String| r.iter().map(f).collect::<Vec<_>>();
        let num = |f: &dyn Fn(&evld::certify::fleet::CertifyRow) -> f64| r.iter().map(f).collect::<Vec<_>>();
        d.set_item("vehicle_id", text(&|x| x.vehicle_id.clone()))?;
        d.set_item("make", text(&|x| x.make.clone()))?;
        d.set_item("model", text(&|x| x.model.clone()))?;
        d.set_item("configuration", text(&|x| x.configuration.clone()))?;
        d.set_item("drive_system", text(&|x| x.drive_system.clone()))?;
        d.set_item("cycle", text(&|x| x.cycle.code().to_owned()))?;
        d.set_item("epa_result", num(&|x| x.epa_result).into_pyarray(py))?;
        d.set_item("epa_unit", text(&|x| x.epa_unit.clone()))?;
        d.set_item("epa_wh_per_km_ac", num(&|x| x.epa_wh_per_km_ac).into_pyarray(py))?;
        d.set_item("evld_wh_per_km_ac", num(&|x| x.evld_wh_per_km_ac).into_pyarray(py))?;
        d.set_item("error_pct", num(&|x| x.error_pct).into_pyarray(py))?;
        d.set_item("cv_error_pct", num(&|x| x.cv_error_pct.unwrap_or(f64::NAN)).into_pyarray(py))?;
        d.set_item("variant_of", text(&|x| x.variant_of.clone().unwrap_or_default()))?;
        d.set_item("variant_error_pct", num(&|x| x.variant_error_pct.unwrap_or(f64::NAN)).into_pyarray(py))?;
        d.set_item("flag", text(&|x| x.flags.join(";")))?;
        d.set_item("flag_reason", text(&|x| x.flag_reasons.join("; ")))?;
        d.set_item("rated_power_kw", num(&|x| x.rated_power_kw).into_pyarray(py))?;
        d.set_item("test_weight_kg", num(&|x| x.test_weight_kg).into_pyarray(py))?;
        d.set_item("road_share_of_ac", num(&|x| x.road_share_of_ac).into_pyarray(py))?;
        Ok(d)
    }

    /// The statistics: (set, cycle, count, median |e| %, mean |e| %, bias %, within ±5 %,
    /// within ±10 %), the set `evld − EPA`, `leave one car out` or `variants`.
    #[getter]
    #[allow(clippy::type_complexity, reason = "a tuple the Python wrapper unpacks")]
    fn stats(&self) -> Vec<(String, String, usize, f64, f64, f64, f64, f64)> {
        let mut out = Vec::new();
        let sets = [
            ("evld − EPA", Some(&self.done.stats)),
            ("leave one car out", self.done.cv_stats.as_ref()),
            ("variants", self.done.variant_stats.as_ref()),
        ];
        for (name, stats) in sets {
            for (cycle, s) in stats.into_iter().flatten() {
                out.push((
                    name.to_owned(),
                    cycle.code().to_owned(),
                    s.count,
                    s.median_abs_error_pct,
                    s.mean_abs_error_pct,
                    s.bias_pct,
                    s.within_5_pct,
                    s.within_10_pct,
                ));
            }
        }
        out
    }

    /// The calibration run with: (accessory power [W], wall-to-battery efficiency, motor-loss
    /// scale, where it came from).
    #[getter]
    fn calibration(&self) -> (f64, f64, f64, String) {
        let c = self.done.calibration;
        (
            c.accessory_power_w,
            c.charger_efficiency_frac,
            c.motor_loss_scale,
            self.done.calibration_source.clone(),
        )
    }

    /// The list's rows that could not be read, each with its cell.
    #[getter]
    fn unreadable(&self) -> Vec<String> {
        self.done.unreadable.iter().map(|t| crate::convert::python_text(t)).collect()
    }

    /// Write certify.csv, certify.json and (unless turned off) the report under `folder`.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf) -> PyResult<Vec<PathBuf>> {
        py.detach(|| commit(self.done.outputs(&folder, self.report).map_err(|e| evld_error(&e))?))
    }
}

/// Run EPA's test car list at `path`.
#[pyfunction]
#[pyo3(signature = (path, calibrate=false, calibration=None, variants=false, report=true))]
pub(crate) fn certify_list_native(
    py: Python<'_>,
    path: PathBuf,
    calibrate: bool,
    calibration: Option<PathBuf>,
    variants: bool,
    report: bool,
) -> PyResult<NativeListCertification> {
    if calibrate && calibration.is_some() {
        return Err(EvldError::new_err(
            "calibrate=True fits the calibration: give it, or calibration=FILE, not both",
        ));
    }
    let settings = ListSettings { calibrate, calibration, variants };
    let done = py.detach(|| certify_list(&path, &settings)).map_err(|e| evld_error(&e))?;
    Ok(NativeListCertification { done, report })
}

/// One car certified.
#[pyclass(module = "evld._native", frozen)]
pub(crate) struct NativeCarCertification {
    done: CarCertification,
}

fn cycle_row(name: &str, f: &CycleFigures) -> (String, f64, f64, f64, f64, f64, f64) {
    let ac = f.ac_wh_per_km();
    (
        name.to_owned(),
        f.dc_wh_per_km(),
        ac,
        mpge_of(ac),
        mpge_of(Certification::label_wh_per_km(f)),
        f.distance_m / 1000.0,
        f.time_off_trace_s,
    )
}

#[pymethods]
impl NativeCarCertification {
    /// Per cycle: (cycle, DC Wh/km, AC Wh/km, MPGe, label MPGe, distance [km], time off the
    /// trace [s]).
    #[getter]
    #[allow(clippy::type_complexity, reason = "a tuple the Python wrapper unpacks")]
    fn cycles(&self) -> Vec<(String, f64, f64, f64, f64, f64, f64)> {
        let c = &self.done.certification;
        vec![cycle_row("udds", &c.udds), cycle_row("hwy", &c.hwy)]
    }

    /// The combined (55/45) label AC energy per km [Wh/km].
    #[getter]
    fn combined_label_wh_per_km(&self) -> f64 {
        self.done.certification.combined_label_wh_per_km()
    }

    /// Range on the usable energy at the combined label consumption [km].
    #[getter]
    fn range_km(&self) -> f64 {
        self.done.certification.range_km()
    }

    /// The motor in words.
    #[getter]
    fn motor(&self) -> String {
        self.done.motor_text.clone()
    }

    /// The warnings: (kind, text) pairs.
    #[getter]
    fn warnings(&self) -> Vec<(String, String)> {
        crate::convert::warnings_of(self.done.warnings.iter())
    }

    /// Write certify.json under `folder`.
    fn write_outputs(&self, py: Python<'_>, folder: PathBuf) -> PyResult<Vec<PathBuf>> {
        py.detach(|| commit(self.done.outputs(&folder).map_err(|e| evld_error(&e))?))
    }
}

/// Certify the car of the vehicle file `vehicle`.
#[pyfunction]
#[pyo3(signature = (vehicle, rated_power_kw=None, losses=None, motor=None, envelope=None))]
pub(crate) fn certify_car_native(
    py: Python<'_>,
    vehicle: PathBuf,
    rated_power_kw: Option<f64>,
    losses: Option<PathBuf>,
    motor: Option<PathBuf>,
    envelope: Option<PathBuf>,
) -> PyResult<NativeCarCertification> {
    let settings = CarSettings { vehicle, rated_power_kw, losses, motor, envelope };
    let done = py.detach(|| certify_car(&settings)).map_err(|e| evld_error(&e))?;
    Ok(NativeCarCertification { done })
}
