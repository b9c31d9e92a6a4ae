//! Fit the chosen model: one family, or `--model auto`'s selection, and the searches around
//! the convex fit; the caveats on free-signed models.

use super::inputs::CalibrationRun;
use super::settings::{ModelChoice, RegionCount};
use evld_fit::{
    Calibration, CandidateScore, FitSettings, Regions, SelectionSettings, calibrate, fit_base_speed,
    fit_iron_exponent, select,
};
/// What the searches around the convex fit found.
#[derive(Debug, Default)]
pub struct Searches {
    /// `--model auto`: every candidate's scores and the chosen index.
    pub selection: Option<(Vec<CandidateScore>, usize)>,
    /// `--model auto`: the folds of its cross-validation.
    pub folds: Option<usize>,
    /// Caveats on the chosen model (free signs), one line each.
    pub caveats: Vec<String>,
    /// The fit's own caveats ([`evld_fit::caveats`], and the cycle check's).
    pub fit_caveats: Vec<evld_fit::Caveat>,
    /// `--fit-iron-exponent`: the exponent found.
    pub iron_exponent: Option<f64>,
    /// `--fit-base-speed`: the boundary found [rad/s].
    pub base_speed_radps: Option<f64>,
}

/// Fit the chosen model, running the selection or searches the arguments ask for.
pub(crate) fn fit_model(run: &CalibrationRun) -> Result<(Calibration, Searches), evld_fit::FitError> {
    let args = &run.given;
    let mut searches = Searches::default();
    if run.model == ModelChoice::Auto {
        let two = match run.settings.regions {
            Regions::Two { .. } => run.settings.regions,
            Regions::One => Regions::Two {
                base_speed_radps: run.envelope.base_speed_radps(),
                continuity: args.continuity.unwrap_or(true),
            },
        };
        // --regions, when given, limits the candidates to that many regions.
        let region_counts: Vec<Regions> = match args.regions {
            Some(RegionCount::One) => vec![Regions::One],
            Some(RegionCount::Two) if run.settings.regions == Regions::One => vec![Regions::One],
            Some(RegionCount::Two) => vec![two],
            None => vec![Regions::One, two],
        };
        let candidates =
            evld_fit::auto_candidates(&region_counts, run.iron_exponent, &run.envelope, &run.settings);
        let selection = SelectionSettings { folds: args.folds.unwrap_or(5), ..SelectionSettings::default() };
        let (scores, chosen, fit) = match select(&run.loss_map, &candidates, &selection) {
            Ok(selected) => selected,
            // As for one family below: the envelope's own boundary leaves a region no
            // candidate can fit (a coarse map): the one-region candidates, said so.
            Err(evld_fit::FitError::TooFewPoints { .. } | evld_fit::FitError::Unidentifiable { .. })
                if region_counts == [two] && args.base_speed_rpm.is_none() =>
            {
                let one = evld_fit::auto_candidates(
                    &[Regions::One],
                    run.iron_exponent,
                    &run.envelope,
                    &run.settings,
                );
                let selected = select(&run.loss_map, &one, &selection)?;
                searches.caveats.push(format!(
                    "--regions 2 cannot be fitted on this map by any candidate ({}): chosen among one-region models",
                    split_counts(run, two)
                ));
                selected
            }
            Err(e) => return Err(e),
        };
        searches.caveats.extend(model_caveats(&fit, Some((&scores, chosen))));
        searches.selection = Some((scores, chosen));
        searches.folds = Some(selection.folds);
        return Ok((fit, searches));
    }
    if args.fit_iron_exponent {
        let family = run.model.family();
        let (i, fit) = fit_iron_exponent(&run.loss_map, family, &run.settings, (1.0, 2.0))?;
        searches.iron_exponent = Some(i);
        return Ok((fit, searches));
    }
    if args.fit_base_speed {
        let nominal = match run.settings.regions {
            Regions::Two { base_speed_radps, .. } => base_speed_radps,
            Regions::One => run.envelope.base_speed_radps(),
        };
        let (wb, fit) =
            fit_base_speed(&run.loss_map, &run.basis, &run.settings, (0.5 * nominal, 2.0 * nominal))?;
        searches.base_speed_radps = Some(wb);
        return Ok((fit, searches));
    }
    let fit = match calibrate(&run.loss_map, &run.basis, &run.settings) {
        Ok(fit) => fit,
        // The envelope's own boundary leaves a region the data cannot fit (a coarse map): one
        // region, said so. A boundary the user gave stays as asked.
        Err(e @ (evld_fit::FitError::TooFewPoints { .. } | evld_fit::FitError::Unidentifiable { .. }))
            if matches!(run.settings.regions, Regions::Two { .. }) && args.base_speed_rpm.is_none() =>
        {
            searches
                .caveats
                .push(format!("--regions 2 cannot be fitted on this map ({e}): fitted as one region"));
            calibrate(
                &run.loss_map,
                &run.basis,
                &FitSettings { regions: Regions::One, ..run.settings.clone() },
            )?
        }
        Err(e) => return Err(e),
    };
    searches.caveats.extend(model_caveats(&fit, None));
    Ok((fit, searches))
}

/// How a two-region split divides the points: distinct speeds on each side.
fn split_counts(run: &CalibrationRun, two: Regions) -> String {
    let Regions::Two { base_speed_radps, .. } = two else { return String::new() };
    let speeds = |below: bool| {
        evld_fit::distinct(
            run.loss_map
                .points
                .iter()
                .map(|p| p.shaft_speed_radps)
                .filter(|&w| (w <= base_speed_radps) == below)
                .collect(),
        )
    };
    format!(
        "the base speed {:.0} rpm leaves {} distinct speeds at or below it and {} above",
        evld_io::units::radps_to_rpm(base_speed_radps),
        speeds(true),
        speeds(false)
    )
}

/// Caveats of the model choice: a tie, and for a model with free-signed coefficients (poly3,
/// custom `~` terms) the best physically signed candidate. The fit's own caveats are
/// [`evld_fit::caveats`].
pub(crate) fn model_caveats(fit: &Calibration, selection: Option<(&[CandidateScore], usize)>) -> Vec<String> {
    let mut caveats = Vec::new();
    if let Some((scores, chosen_index)) = selection {
        let chosen = &scores[chosen_index];
        if chosen.tied {
            let others: Vec<String> = scores
                .iter()
                .enumerate()
                .filter(|(i, s)| s.tied && *i != chosen_index)
                .map(|(_, s)| format!("{} ({} region(s))", s.model, s.regions))
                .collect();
            caveats.push(format!(
                "auto: {} ({} region(s)) ties with {} on CV η RMSE {:.6} pp (equal to 1e-9): chosen for fewer parameters, then by name",
                chosen.model,
                chosen.regions,
                others.join(", "),
                chosen.cv_efficiency_rmse_pct_points.unwrap_or(f64::NAN)
            ));
        }
    }
    if fit.basis.terms.iter().all(|t| t.non_negative) {
        return caveats;
    }
    if let Some((scores, chosen)) = selection {
        let by_score = |a: &&CandidateScore, b: &&CandidateScore| {
            let score = |s: &CandidateScore| s.cv_efficiency_rmse_pct_points.unwrap_or(f64::INFINITY);
            score(a).total_cmp(&score(b))
        };
        let best_signed = scores
            .iter()
            .filter(|s| s.physically_signed && s.valid && s.cv_efficiency_rmse_pct_points.is_some())
            .min_by(by_score);
        let chosen_score = &scores[chosen];
        if let Some(best) = best_signed {
            caveats.push(format!(
                "auto chose {} ({} region(s)), whose coefficients have free signs (CV η RMSE {:.4} pp, held physical by the shape constraints); the best physically signed candidate is {} ({} region(s)), CV η RMSE {:.4} pp",
                chosen_score.model,
                chosen_score.regions,
                chosen_score.cv_efficiency_rmse_pct_points.unwrap_or(f64::NAN),
                best.model,
                best.regions,
                best.cv_efficiency_rmse_pct_points.unwrap_or(f64::NAN)
            ));
        }
    }
    caveats
}
