//! The console's tables of a calibration: coefficients, statistics, the model selection.

use super::model::Searches;
use super::run::CalibrationRun;
use crate::text_table::TextTable;
use crate::text_table::format_coefficient;
use evld_fit::Calibration;
use evld_io::units::radps_to_rpm;
/// One row per region and coefficient: region, name, value, ± 95 % CI, bound, unconstrained.
pub(crate) fn coefficient_rows(fit: &Calibration) -> Vec<Vec<String>> {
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
pub(crate) fn statistics_rows(fit: &Calibration) -> Vec<Vec<String>> {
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

/// Print the coefficient table and fit statistics.
pub(crate) fn print_fit(run: &CalibrationRun, fit: &Calibration) {
    let left = &run.loss_map.left_out;
    crate::say!(
        "map: {} ({} points; {} used; left out: {} at zero speed, {} at zero torque, {} in the other quadrant, {} above the envelope)",
        run.map_path.display(),
        run.map.map.len(),
        run.loss_map.points.len(),
        left.zero_speed,
        left.zero_torque,
        left.other_quadrant,
        left.above_envelope
    );
    crate::say!("envelope: {}", run.envelope_source);
    if let Some(wb) = fit.base_speed_radps() {
        crate::say!("base speed: {:.1} rpm ({:.2} rad/s)", radps_to_rpm(wb), wb);
    }
    crate::say!("model: {}: P_loss = {}; weights: {}", fit.basis.name, fit.basis.formula(), fit.weighting);
    let mut t = TextTable::new(&["region", "coefficient", "value", "± 95 % CI", "bound"]);
    for mut row in coefficient_rows(fit) {
        row.truncate(5);
        t.row(row);
    }
    crate::say!("{}", t.render().trim_end());
    let mut s = TextTable::new(&[
        "region",
        "points",
        "RMSE [W]",
        "R²",
        "max |res| [W]",
        "η RMSE [pp]",
        "η max [pp]",
        "cond",
    ]);
    for (mut row, r) in statistics_rows(fit).into_iter().zip(&fit.regions) {
        row.push(format!("{:.3e}", r.condition_number));
        s.row(row);
    }
    crate::say!("{}", s.render().trim_end());
    if let Some(gap) = fit.diagnostics.continuity_max_gap_w {
        crate::say!("continuity at the base speed: largest loss gap {gap:.3e} W");
    }
}

pub(crate) fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".to_owned(), |x| format!("{x:.decimals$}"))
}

/// The model-selection table (text cells), when there was a selection.
pub(crate) fn selection_table(searches: &Searches) -> Option<evld_report::Table> {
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

pub(crate) fn print_searches(searches: &Searches) {
    if let Some(t) = selection_table(searches) {
        let mut text = TextTable::new(&t.header.iter().map(String::as_str).collect::<Vec<_>>());
        for row in t.rows {
            text.row(
                row.into_iter()
                    .map(|c| {
                        if c.len() > 60 {
                            format!("{}…", &c[..c.char_indices().nth(57).map_or(c.len(), |(i, _)| i)])
                        } else {
                            c
                        }
                    })
                    .collect(),
            );
        }
        crate::say!("{}", text.render().trim_end());
    }
    if let Some(i) = searches.iron_exponent {
        crate::say!("fitted iron exponent i = {i:.4} (Brent's method on [1, 2])");
    }
    if let Some(wb) = searches.base_speed_radps {
        crate::say!("fitted base speed {:.1} rpm ({wb:.2} rad/s, Brent's method)", radps_to_rpm(wb));
    }
}
