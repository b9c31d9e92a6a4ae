//! The calibrate report's efficiency maps, computed once for all its figures: the fitted
//! field, the measured map and the fit's error interpolated over one triangulation of the
//! points, their shared bands and the fitted peak.

use super::CalibrateReport;
use crate::bands::Bands;
use crate::envelope::DrawnEnvelope;
use crate::field::Field;

/// The three efficiency maps' data: the fitted and the measured field on one grid, their
/// difference, the shared bands and the fitted model's peak inside the envelope. Computed once
/// for a report's figures: the measured map and the difference share one triangulation of the
/// points.
pub(crate) struct EfficiencyMaps {
    pub(super) fitted: Field,
    pub(super) measured: Field,
    pub(super) difference: Field,
    pub(super) bands: Bands,
    pub(super) peak: Option<(f64, f64, f64)>,
}

impl EfficiencyMaps {
    pub(crate) fn of(r: &CalibrateReport) -> Self {
        let f = &r.efficiency_field;
        // The measured efficiency, and the fit's error, interpolated over the points'
        // triangulation on the fitted field's grid, within the points' coverage. The fit's
        // error is known exactly at the points: interpolated between them like the measured
        // map (the fitted field minus the interpolated map would show the interpolation's
        // error, several pp where efficiency bends near zero torque).
        let xy: Vec<(f64, f64)> = r.points.iter().map(|p| (p.speed_rpm, p.torque_nm)).collect();
        let measured: Vec<f64> = r.points.iter().map(|p| p.efficiency_pct).collect();
        let error: Vec<f64> = r.points.iter().map(|p| p.fitted_efficiency_pct - p.efficiency_pct).collect();
        let [measured, mut difference]: [Field; 2] = f
            .triangulated_each(&xy, &[&measured, &error], &r.coverage)
            .try_into()
            .unwrap_or_else(|_| unreachable!("one field per value set"));
        let drawn = DrawnEnvelope::new(&r.envelope);
        let inside = |n: f64, t: f64| drawn.contains(n, t);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut peak: Option<(f64, f64, f64)> = None;
        let nx = f.speeds_rpm.len();
        for (k, &v) in f.values.iter().enumerate() {
            let (n, t) = (f.speeds_rpm[k % nx], f.torques_nm[k / nx]);
            if !inside(n, t) {
                difference.values[k] = f64::NAN;
                continue;
            }
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
                if peak.is_none_or(|p| v > p.2) {
                    peak = Some((n, t, v));
                }
            }
        }
        for p in r.points.iter().map(|p| p.efficiency_pct).filter(|v| v.is_finite()) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 100.0);
        }
        // A scale the user fixed: the fields held to it, so values beyond take its end colours.
        let (mut fitted, mut measured) = (f.clone(), measured);
        if let Some((a, b)) = r.efficiency_range_pct {
            (lo, hi) = (a, b);
            for v in fitted.values.iter_mut().chain(measured.values.iter_mut()) {
                if v.is_finite() {
                    *v = v.clamp(a, b);
                }
            }
        }
        // Errors a millionth of the scale's end are rounding (an exact fit's 1e-13 pp): shown
        // as 0, they trace no contour of their signs.
        let end = super::efficiency_errors(r).0.max(super::EFFICIENCY_ERROR_SCALE_MIN_PP);
        for v in &mut difference.values {
            if v.abs() <= 1e-6 * end {
                *v = 0.0;
            }
        }
        Self { fitted, measured, difference, bands: Bands::efficiency(lo, hi), peak }
    }
}
