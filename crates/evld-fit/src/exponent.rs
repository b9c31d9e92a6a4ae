//! Non-linear searches around the convex fit (argmin): the iron-loss exponent i, and the
//! region boundary ω_base.

use crate::basis::Family;
use crate::calibrate::{Calibration, FitSettings, Regions, calibrate};
use crate::error::FitError;
use crate::sem::LossMap;
use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::brent::BrentOpt;

/// The inner QP's optimum as a function of one scalar.
struct Inner<'a, F: Fn(f64) -> Result<Calibration, FitError>> {
    fit: &'a F,
}

impl<F: Fn(f64) -> Result<Calibration, FitError>> CostFunction for Inner<'_, F> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, x: &f64) -> Result<f64, Error> {
        // A failed inner fit is a very bad point, not an abort: Brent then moves away.
        Ok((self.fit)(*x).map_or(f64::MAX, |c| c.diagnostics.objective))
    }
}

fn brent(
    range: (f64, f64),
    fit: &impl Fn(f64) -> Result<Calibration, FitError>,
    what: &'static str,
) -> Result<f64, FitError> {
    let solver = BrentOpt::new(range.0, range.1).set_tolerance(1e-10, 1e-12);
    let result =
        Executor::new(Inner { fit }, solver).configure(|state| state.max_iters(200)).run().map_err(|e| {
            FitError::Search { method: "Brent search", what, detail: e.to_string(), iterations: 0 }
        })?;
    result.state().get_best_param().copied().ok_or_else(|| FitError::Search {
        method: "Brent search",
        what,
        detail: "no point found".to_owned(),
        iterations: result.state().get_iter() as u32,
    })
}

/// Fit the iron-loss exponent i ∈ `range` of `family` (thesis or thesis+fw) by Brent's
/// method on the calibration's weighted sum of squares. Returns (i, the calibration at i).
pub fn fit_iron_exponent(
    loss_map: &LossMap,
    family: Family,
    settings: &FitSettings,
    range: (f64, f64),
) -> Result<(f64, Calibration), FitError> {
    if !(range.0.is_finite() && range.1.is_finite() && 0.0 < range.0 && range.0 < range.1) {
        return Err(FitError::BadSetting {
            name: "iron exponent range",
            value: range.0,
            rule: "must be finite with 0 < low < high",
        });
    }
    let fit = |i: f64| calibrate(loss_map, &family.basis(i, 1.0, 1.0), settings);
    let i = brent(range, &fit, "the iron exponent")?;
    Ok((i, fit(i)?))
}

/// Fit the region boundary ω_base ∈ `range` [rad/s] of a two-region calibration by Brent's
/// method. The objective is piecewise smooth in ω_base (it jumps where a speed line changes
/// region), so the result is a local optimum within `range`.
pub fn fit_base_speed(
    loss_map: &LossMap,
    basis: &crate::LossBasis,
    settings: &FitSettings,
    range: (f64, f64),
) -> Result<(f64, Calibration), FitError> {
    let Regions::Two { continuity, .. } = settings.regions else {
        return Err(FitError::BadSetting {
            name: "regions",
            value: 1.0,
            rule: "a base-speed search needs two regions",
        });
    };
    if !(range.0.is_finite() && range.1.is_finite() && 0.0 < range.0 && range.0 < range.1) {
        return Err(FitError::BadSetting {
            name: "base speed range",
            value: range.0,
            rule: "must be finite with 0 < low < high",
        });
    }
    let fit = |wb: f64| {
        let mut s = settings.clone();
        s.regions = Regions::Two { base_speed_radps: wb, continuity };
        calibrate(loss_map, basis, &s)
    };
    let wb = brent(range, &fit, "the base speed")?;
    Ok((wb, fit(wb)?))
}
