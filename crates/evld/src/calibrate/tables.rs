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
