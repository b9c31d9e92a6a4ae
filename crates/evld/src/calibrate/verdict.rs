//! The calibrate report's verdict: the model, its coefficients, how well it fits, the cycle
//! check and every caveat with what to do about it — the page's first section.

use super::fit_json::CycleCheckRecord;
use super::inputs::CalibrationRun;
use super::model::Searches;
use super::settings::ModelChoice;
use evld_fit::{Calibration, CaveatKind, Term};
use evld_io::units::radps_to_rpm;
use evld_report::{Caveat, Table, Verdict};
use evld_sim::exact::{is_nonzero, is_zero, same_bits};

/// A value with 4 significant figures (SI), as the verdict states coefficients.
pub(crate) fn sig4(v: f64) -> String {
    if is_zero(v) || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A coefficient's SI unit: W over its term's torque and speed powers (W alone for a
/// normalised term, whose variables are ratios).
pub(crate) fn coefficient_unit(term: &Term) -> String {
    let normalised = !(same_bits(term.torque_scale_nm, 1.0) && same_bits(term.speed_scale_radps, 1.0));
    let power = |e: f64| {
        if same_bits(e, 1.0) {
            String::new()
        } else if same_bits(e, 2.0) {
            "²".to_owned()
        } else if same_bits(e, 3.0) {
            "³".to_owned()
        } else {
            format!("^{e}")
        }
    };
    let mut denominator = Vec::new();
    if is_nonzero(term.torque_exponent) && !normalised {
        denominator.push(format!("(N·m){}", power(term.torque_exponent)));
    }
    if is_nonzero(term.speed_exponent) && !normalised {
        denominator.push(format!("(rad/s){}", power(term.speed_exponent)));
    }
    match denominator.len() {
        0 => "W".to_owned(),
        1 => format!("W/{}", denominator[0]),
        _ => format!("W/({})", denominator.join("·")),
    }
}

/// The verdict of `fit` on `run`'s map.
pub(crate) fn verdict(
    run: &CalibrationRun,
    fit: &Calibration,
    searches: &Searches,
    check: &CycleCheckRecord,
) -> Verdict {
    let auto = run.model == ModelChoice::Auto;
    let regions = match fit.base_speed_radps() {
        Some(wb) => {
            format!("2 regions: constant torque up to {:.0} rpm, constant power above", radps_to_rpm(wb))
        }
        None => "1 region".to_owned(),
    };
    // The headline is the whole map's: two regions' errors pooled (each region's in the table).
    let (eta_rmse, eta_max) = fit.pooled_efficiency_error_pct_points();
    let cycle = match (check.energy_deviation_frac, &check.skipped) {
        (Some(d), _) => format!("{:+.2} % battery energy against the map's own losses", 100.0 * d),
        (None, Some(_)) => "skipped (see the caveats)".to_owned(),
        (None, None) => "not run".to_owned(),
    };
    let headline = format!(
        "{}. {}, {}{}: efficiency error {:.2} pp RMSE, {:.2} pp at worst; cycle check {}.",
        evld_fit::Standing::of(searches.fit_caveats.iter().map(|c| c.kind)).headline(),
        fit.basis.name,
        regions,
        if auto { ", chosen by cross-validation" } else { "" },
        eta_rmse,
        eta_max,
        match check.energy_deviation_frac {
            Some(d) => format!("{:+.2} % energy", 100.0 * d),
            None => cycle.clone(),
        }
    );
    let per_region = |f: &dyn Fn(&evld_fit::RegionFit) -> String| {
        if fit.regions.len() == 1 {
            f(&fit.regions[0])
        } else {
            fit.regions
                .iter()
                .map(|r| format!("{} {}", r.region.as_str().replace('_', " "), f(r)))
                .collect::<Vec<_>>()
                .join("; ")
        }
    };
    let (speeds, torques) = point_ranges(run);
    let facts = vec![
        ("model".to_owned(), format!("{}: P_loss = {}", fit.basis.name, fit.basis.formula())),
        ("regions".to_owned(), regions.clone()),
        // The standing's figures first; the loss figures are diagnostics (issue 37).
        (
            "efficiency error RMSE / max [pp]".to_owned(),
            per_region(&|r| {
                format!("{:.3} / {:.3}", r.efficiency_rmse_pct_points, r.efficiency_max_abs_error_pct_points)
            }),
        ),
        ("loss RMSE [W] (diagnostic)".to_owned(), per_region(&|r| format!("{:.4}", r.rmse_w))),
        ("loss R² (diagnostic)".to_owned(), per_region(&|r| format!("{:.6}", r.r_squared))),
        (
            "standing rule".to_owned(),
            format!(
                "poor when the efficiency error over every point is above {} pp RMSE or {} pp at worst, or the cycle check beyond ±{} %; usable with a caveat below that limits use",
                evld_fit::MAX_EFFICIENCY_RMSE_PCT_POINTS,
                evld_fit::MAX_EFFICIENCY_ERROR_PCT_POINTS,
                100.0 * evld_fit::MAX_CYCLE_DEVIATION
            ),
        ),
        ("cycle check".to_owned(), format!("{cycle} ({}, {})", check.cycle, check.vehicle)),
        (
            "fitted on".to_owned(),
            format!(
                "{} points of {}: {speeds}, {torques} ({})",
                run.loss_map.points.len(),
                run.map.map.len(),
                fit.quadrants.name()
            ),
        ),
    ];
    // A row per coefficient, a value and interval column pair per region.
    let mut header = vec!["coefficient".to_owned(), "unit".to_owned()];
    for r in &fit.regions {
        let name =
            if fit.regions.len() == 1 { "value".to_owned() } else { r.region.as_str().replace('_', " ") };
        header.extend([name, "± 95 %".to_owned()]);
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut table = Table::new(
        "Coefficients (SI, 4 significant figures; ± the 95 % confidence interval's half-width; \"held at 0\": at its bound)",
        &header,
    );
    for (j, term) in fit.basis.terms.iter().enumerate() {
        let mut row = vec![term.name.clone(), coefficient_unit(term)];
        for r in &fit.regions {
            row.push(sig4(r.coefficients[j]));
            row.push(if r.at_bound[j] {
                "held at 0".to_owned()
            } else {
                r.ci95[j].map_or_else(|| "—".to_owned(), sig4)
            });
        }
        table.row(row);
    }
    // The coefficients whose intervals contain 0 make one caveat, the others one each.
    let uncertain: Vec<&evld_fit::Caveat> =
        searches.fit_caveats.iter().filter(|c| c.kind == CaveatKind::CoefficientUncertain).collect();
    let mut caveats: Vec<Caveat> = Vec::new();
    if let Some(first) = uncertain.first() {
        let text = if uncertain.len() == 1 {
            first.text.clone()
        } else {
            // The names, grouped by region (the region's name only with two regions).
            let mut by_region: Vec<(String, Vec<String>)> = Vec::new();
            for (region, term) in uncertain.iter().filter_map(|c| c.coefficient.as_ref()) {
                let region = if fit.regions.len() == 1 { String::new() } else { region.replace('_', " ") };
                match by_region.iter_mut().find(|(r, _)| *r == region) {
                    Some((_, names)) => names.push(term.clone()),
                    None => by_region.push((region, vec![term.clone()])),
                }
            }
            format!(
                "{} coefficients' 95 % intervals contain 0: {} (values and intervals in the table above)",
                uncertain.len(),
                by_region
                    .iter()
                    .map(|(r, names)| if r.is_empty() {
                        names.join(", ")
                    } else {
                        format!("{r} {}", names.join(", "))
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        };
        caveats.push(Caveat::new(text, first.action(fit, auto)));
    }
    caveats.extend(
        searches
            .fit_caveats
            .iter()
            .filter(|c| c.kind != CaveatKind::CoefficientUncertain)
            .map(|c| Caveat::new(c.text.clone(), c.action(fit, auto))),
    );
    caveats.extend(searches.caveats.iter().map(|c| Caveat::new(c.clone(), "")));
    caveats.extend(run.warning_texts().map(|w| Caveat::new(w.clone(), "")));
    if let Some(why) = &check.skipped {
        caveats.push(Caveat::new(
            format!("the cycle check was skipped: {why}"),
            "give --vehicle with a car and driver that suit this motor, or --cycle with one it can drive",
        ));
    }
    Verdict { headline, facts, table: Some(table), caveats }
}

/// The speed and torque ranges of the points fitted: where the model rests on data.
fn point_ranges(run: &CalibrationRun) -> (String, String) {
    let points = &run.loss_map.points;
    let (w_lo, w_hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.shaft_speed_radps), b.max(p.shaft_speed_radps))
    });
    let (t_lo, t_hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.torque_nm.abs()), b.max(p.torque_nm.abs()))
    });
    (
        format!("{:.0}–{:.0} rpm", radps_to_rpm(w_lo), radps_to_rpm(w_hi)),
        format!("|T| {}–{} N·m", sig4(t_lo), sig4(t_hi)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_figures_and_units() {
        assert_eq!(sig4(300.016_3), "300.0");
        assert_eq!(sig4(0.349_997), "0.3500");
        assert_eq!(sig4(1.499_877), "1.500");
        assert_eq!(sig4(9.6e-11), "9.600e-11");
        assert_eq!(sig4(-1422.29), "-1422");
        assert_eq!(coefficient_unit(&Term::physical("k_t", 2.0, 0.0)), "W/(N·m)²");
        assert_eq!(coefficient_unit(&Term::physical("k_i", 0.0, 1.0)), "W/(rad/s)");
        assert_eq!(coefficient_unit(&Term::physical("p", 0.0, 0.0)), "W");
        assert_eq!(coefficient_unit(&Term::physical("x", 2.0, 2.0)), "W/((N·m)²·(rad/s)²)");
        assert_eq!(coefficient_unit(&Term::physical("k_i", 0.0, 1.5)), "W/(rad/s)^1.5");
    }
}
