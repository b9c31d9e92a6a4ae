//! A calibration's tables as text cells, for the console and the report: coefficients,
//! statistics, the model selection.

use super::model::Searches;
use crate::text::format_coefficient;
use evld_fit::Calibration;
/// One row per region and coefficient: region, name, value, ± 95 % CI, bound, unconstrained.
pub fn coefficient_rows(fit: &Calibration) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for r in &fit.regions {
        for (j, term) in fit.basis.terms.iter().enumerate() {
            rows.push(vec![
                r.region.as_str().to_owned(),
                term.name.clone(),
                format_coefficient(r.coefficients[j]),
                r.ci95[j].map_or_else(|| "—".into(), format_coefficient),
                if r.at_bound[j] { "active (= 0)".into() } else { String::new() },
                format_coefficient(r.unconstrained[j]),
            ]);
        }
    }
    rows
}

/// One row per region: region, points, RMSE, R², max |residual|, efficiency RMSE and max.
pub fn statistics_rows(fit: &Calibration) -> Vec<Vec<String>> {
    fit.regions
        .iter()
        .map(|r| {
            vec![
                r.region.as_str().to_owned(),
                r.points.to_string(),
                format!("{:.3}", r.rmse_w),
                format!("{:.6}", r.r_squared),
                format!("{:.3}", r.max_abs_residual_w),
                format!("{:.4}", r.efficiency_rmse_pct_points),
                format!("{:.4}", r.efficiency_max_abs_error_pct_points),
            ]
        })
        .collect()
}

/// An optional number at `decimals`, "—" when absent.
pub fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |x| format!("{x:.decimals$}"))
}

/// The model-selection table (text cells), when there was a selection.
pub fn selection_table(searches: &Searches) -> Option<evld_report::Table> {
    let (scores, chosen) = searches.selection.as_ref()?;
    let mut t = evld_report::Table::new(
        "Model selection (among the models physical under the envelope, the lowest k-fold CV efficiency RMSE wins; ties to 1e-9 go to fewer parameters, then the name)",
        &[
            "model",
            "regions",
            "parameters",
            "RMSE [W]",
            "CV RMSE [W]",
            "η RMSE [pp]",
            "CV η RMSE [pp]",
            "min loss [W]",
            "AIC",
            "BIC",
            "chosen",
        ],
    );
    for (i, s) in scores.iter().enumerate() {
        let verdict = if i == *chosen {
            if s.tied { "✔ (tie)".into() } else { "✔".into() }
        } else if let Some(e) = &s.error {
            format!("failed: {e}")
        } else if !s.valid {
            "not physical".into()
        } else if s.tied {
            "tie".into()
        } else {
            String::new()
        };
        t.row(vec![
            s.model.clone(),
            s.regions.to_string(),
            s.parameters.to_string(),
            opt(s.rmse_w, 3),
            opt(s.cv_rmse_w, 3),
            opt(s.efficiency_rmse_pct_points, 4),
            opt(s.cv_efficiency_rmse_pct_points, 4),
            opt(s.min_loss_w, 1),
            opt(s.aic, 1),
            opt(s.bic, 1),
            verdict,
        ]);
    }
    Some(t)
}

/// The efficiencies the area table counts at or above [%].
const AREA_LEVELS_PCT: [f64; 4] = [80.0, 90.0, 93.0, 95.0];

/// The share of the envelope's area (motoring) at or above each of [`AREA_LEVELS_PCT`], as a
/// motor designer reads a map: the fitted model over the whole envelope and over the region
/// the measured points cover, and the measured map (interpolated) over that region, each on
/// the 160 × 80 cell centres under the envelope; `None` without motoring points.
pub fn efficiency_area_table(
    fit: &Calibration,
    envelope: &evld_sim::MotorEnvelope,
    coverage: &evld_fit::PointCoverage,
    map: Option<&evld_fit::LossInterpolator>,
) -> Option<evld_report::Table> {
    let interpolator = map?;
    let efficiency = |t: f64, w: f64, loss_w: f64| {
        evld_sim::motor_efficiency_frac(t * w, loss_w).map_or(f64::NAN, |e| 100.0 * e)
    };
    // (fitted, covered, fitted where covered, measured where covered) per cell.
    let mut cells: Vec<(f64, bool, f64)> = Vec::new();
    for (w, t) in envelope.cell_centres_under(160, 80) {
        let covered = coverage.covers(t, w);
        let measured = if covered { efficiency(t, w, interpolator.loss_w(t, w)) } else { f64::NAN };
        cells.push((efficiency(t, w, fit.loss_w(t, w)), covered, measured));
    }
    let covered: Vec<&(f64, bool, f64)> = cells.iter().filter(|c| c.1).collect();
    if cells.is_empty() || covered.is_empty() {
        return None;
    }
    let share = |n: usize, of: usize| format!("{:.1}", 100.0 * n as f64 / of as f64);
    let mut t = evld_report::Table::new(
        format!(
            "Efficiency by area: the share of the envelope's motoring area at or above each efficiency (160 × 80 cells; the measured points cover {} % of it)",
            share(covered.len(), cells.len())
        ),
        &[
            "efficiency at or above",
            "fitted, whole envelope [%]",
            "fitted, where measured [%]",
            "measured map, where measured [%]",
        ],
    );
    for level in AREA_LEVELS_PCT {
        let fitted_all = cells.iter().filter(|c| c.0 >= level).count();
        let fitted_covered = covered.iter().filter(|c| c.0 >= level).count();
        let measured = covered.iter().filter(|c| c.2 >= level).count();
        t.row(vec![
            format!("{level:.0} %"),
            share(fitted_all, cells.len()),
            share(fitted_covered, covered.len()),
            share(measured, covered.len()),
        ]);
    }
    Some(t)
}
