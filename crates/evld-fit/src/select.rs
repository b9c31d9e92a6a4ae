//! Model selection: k-fold and leave-one-speed-out cross-validation, AIC and BIC, across
//! loss-model families and region counts.

use crate::basis::LossBasis;
use crate::calibrate::{Calibration, FitSettings, Weighting, calibrate};
use crate::error::FitError;
use crate::sem::{LossMap, efficiency_from_loss};
use rayon::prelude::*;
use serde::Serialize;

/// Candidates whose score is within this fraction of the best are equally good (parsimony).
pub const PARSIMONY_BAND: f64 = 0.01;

/// How candidates are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SelectionSettings {
    /// Folds of the k-fold cross-validation.
    pub folds: usize,
    /// Seed of the fold shuffle.
    pub seed: u64,
}

impl Default for SelectionSettings {
    fn default() -> Self {
        Self { folds: 5, seed: 0x0E71_D5EE_D000_0001 }
    }
}

/// One candidate's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateScore {
    /// Family name.
    pub model: String,
    /// Region count.
    pub regions: usize,
    /// Effective parameters: coefficients minus equality constraints.
    pub parameters: usize,
    /// Every coefficient ≥ 0 by physics (thesis, auckland, polito, thesis+fw); false for
    /// free-signed bases (poly3, custom with `~`).
    pub physically_signed: bool,
    /// RMS loss residual of the fit on all points [W].
    pub rmse_w: Option<f64>,
    /// k-fold cross-validated RMS prediction error [W].
    pub cv_rmse_w: Option<f64>,
    /// k-fold cross-validated RMS efficiency error [percentage points]: the selection's score.
    pub cv_efficiency_rmse_pct_points: Option<f64>,
    /// RMS efficiency error of the fit on all points [percentage points].
    pub efficiency_rmse_pct_points: Option<f64>,
    /// Lowest predicted loss on the shape check grid under the envelope [W].
    pub min_loss_w: Option<f64>,
    /// The fit meets its shape ([`crate::Shape`]) on the check grid: only such a candidate
    /// can be chosen.
    pub valid: bool,
    /// Its CV efficiency RMSE equals the chosen one's within 1e-9 (relative): a tie, resolved
    /// by fewer parameters, then by name.
    pub tied: bool,
    /// Leave-one-speed-out cross-validated RMS prediction error [W].
    pub loso_rmse_w: Option<f64>,
    /// Akaike information criterion n·ln(SSE/n) + 2k.
    pub aic: Option<f64>,
    /// Bayesian information criterion n·ln(SSE/n) + k·ln(n).
    pub bic: Option<f64>,
    /// Why the candidate could not be fitted, if it could not.
    pub error: Option<String>,
}

/// A candidate: a basis and its settings.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The basis.
    pub basis: LossBasis,
    /// Its settings (regions, weights, positivity points).
    pub settings: FitSettings,
}

fn subset(loss_map: &LossMap, settings: &FitSettings, keep: &[bool]) -> (LossMap, FitSettings) {
    let points = loss_map.points.iter().zip(keep).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
    let mut s = settings.clone();
    if let Weighting::Cycle(w) = &settings.weighting {
        s.weighting = Weighting::Cycle(w.iter().zip(keep).filter(|(_, k)| **k).map(|(w, _)| *w).collect());
    }
    (LossMap { points, left_out: loss_map.left_out }, s)
}

/// Cross-validated RMS prediction errors over the held-out points of `groups` (each group is
/// held out once): of the loss [W] and of the efficiency [percentage points]. `None` if any
/// training fit fails. Each training fit starts from `warm`, the whole map's active shape
/// requirements, when the candidate's shape domain is fixed (the folds' is then the map's).
fn cross_validate(
    loss_map: &LossMap,
    candidate: &Candidate,
    groups: &[Vec<usize>],
    warm: &[crate::shape::Requirement],
) -> Option<(f64, f64)> {
    let warm = if candidate.settings.shape_domain.is_some() { warm } else { &[] };
    let n = loss_map.points.len();
    let (mut sse, mut efficiency_sse, mut count) = (0.0, 0.0, 0_usize);
    for group in groups {
        let mut keep = vec![true; n];
        for &i in group {
            keep[i] = false;
        }
        let (train, settings) = subset(loss_map, &candidate.settings, &keep);
        let fit = crate::calibrate::calibrate_from(&train, &candidate.basis, &settings, warm).ok()?;
        for &i in group {
            let p = &loss_map.points[i];
            let fitted = fit.loss_w(p.torque_nm, p.shaft_speed_radps);
            let r = p.loss_w - fitted;
            let e = 100.0 * (efficiency_from_loss(p.mechanical_power_w, fitted) - p.efficiency_frac);
            sse += r * r;
            efficiency_sse += e * e;
            count += 1;
        }
    }
    (count > 0).then(|| ((sse / count as f64).sqrt(), (efficiency_sse / count as f64).sqrt()))
}

/// Seeded shuffle (xorshift64*) into `folds` groups.
fn k_folds(n: usize, folds: usize, seed: u64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    for i in (1..n).rev() {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let j = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let folds = folds.clamp(2, n.max(2));
    (0..folds).map(|f| order.iter().copied().skip(f).step_by(folds).collect()).collect()
}

/// The most groups leave-one-speed-out holds out: a map with more speed lines (a scattered
/// map or log, every point its own speed) holds out bands of neighbouring speed lines, each
/// about as many points, so that the diagnostic costs at most this many fits a candidate.
pub const MAX_SPEED_GROUPS: usize = 24;

/// Points grouped by speed: one group per speed line, or with more than
/// [`MAX_SPEED_GROUPS`] lines that many bands of neighbouring lines (a line never split).
fn speed_groups(loss_map: &LossMap) -> Vec<Vec<usize>> {
    let lines = speed_lines(loss_map);
    if lines.len() <= MAX_SPEED_GROUPS {
        return lines;
    }
    let n = loss_map.points.len();
    let mut bands: Vec<Vec<usize>> = Vec::with_capacity(MAX_SPEED_GROUPS);
    let mut taken = 0;
    for line in lines {
        // Band b (of `open` = b + 1) takes lines until the points before it reach its share,
        // (b + 1)·n / MAX_SPEED_GROUPS.
        let (before, open) = (taken, bands.len());
        taken += line.len();
        match bands.last_mut() {
            Some(band) if before * MAX_SPEED_GROUPS < open * n => band.extend(line),
            _ => bands.push(line),
        }
    }
    bands
}

/// Points grouped by speed line (one group per distinct speed), by increasing speed.
fn speed_lines(loss_map: &LossMap) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..loss_map.points.len()).collect();
    idx.sort_by(|&a, &b| {
        loss_map.points[a].shaft_speed_radps.total_cmp(&loss_map.points[b].shaft_speed_radps)
    });
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in idx {
        let w = loss_map.points[i].shaft_speed_radps;
        match groups.last_mut() {
            Some(g) if evld_sim::same_speed_line(loss_map.points[g[0]].shaft_speed_radps, w) => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    groups
}

/// Score every candidate and pick one: among the candidates whose fit meets its shape on the
/// check grid, the lowest k-fold cross-validated efficiency RMSE, where candidates within 1 %
/// of it count as equally good and the one with fewer parameters wins (then the one listed
/// first); candidates whose score equals the chosen one's to 1e-9 (relative) are ties, said so
/// in [`CandidateScore::tied`], and resolved by fewer parameters, then the name, then fewer
/// regions. Returns the scores, the chosen index and its calibration on all points.
pub fn select(
    loss_map: &LossMap,
    candidates: &[Candidate],
    selection: &SelectionSettings,
) -> Result<(Vec<CandidateScore>, usize, Calibration), FitError> {
    let n = loss_map.points.len();
    let folds = k_folds(n, selection.folds, selection.seed);
    let speeds = speed_groups(loss_map);
    // Candidates are independent: score them in parallel (results keep the input order).
    let scored: Vec<(CandidateScore, Option<Calibration>)> = candidates
        .par_iter()
        .map(|c| {
            let regions = match c.settings.regions {
                crate::Regions::One => 1,
                crate::Regions::Two { .. } => 2,
            };
            match calibrate(loss_map, &c.basis, &c.settings) {
                Ok(fit) => {
                    let k = (c.basis.len() * regions).saturating_sub(fit.diagnostics.continuity_constraints);
                    let sse: f64 = fit.regions.iter().map(|r| r.rmse_w * r.rmse_w * r.points as f64).sum();
                    let nf = n as f64;
                    let ll = nf * (sse.max(f64::MIN_POSITIVE) / nf).ln();
                    let efficiency_sse: f64 = fit
                        .regions
                        .iter()
                        .map(|r| r.efficiency_rmse_pct_points.powi(2) * r.points as f64)
                        .sum();
                    let warm = &fit.diagnostics.active_requirements;
                    let cv = cross_validate(loss_map, c, &folds, warm);
                    let shape = &fit.diagnostics.shape;
                    let score = CandidateScore {
                        model: c.basis.name.clone(),
                        regions,
                        parameters: k,
                        physically_signed: c.basis.terms.iter().all(|t| t.non_negative),
                        rmse_w: Some((sse / nf).sqrt()),
                        cv_rmse_w: cv.map(|v| v.0),
                        cv_efficiency_rmse_pct_points: cv.map(|v| v.1),
                        efficiency_rmse_pct_points: Some((efficiency_sse / nf).sqrt()),
                        min_loss_w: shape.min_loss_w.is_finite().then_some(shape.min_loss_w),
                        valid: shape.holds,
                        tied: false,
                        loso_rmse_w: cross_validate(loss_map, c, &speeds, warm).map(|v| v.0),
                        aic: Some(ll + 2.0 * k as f64),
                        bic: Some(ll + k as f64 * nf.ln()),
                        error: None,
                    };
                    (score, Some(fit))
                }
                Err(e) => {
                    let score = CandidateScore {
                        model: c.basis.name.clone(),
                        regions,
                        parameters: c.basis.len() * regions,
                        physically_signed: c.basis.terms.iter().all(|t| t.non_negative),
                        rmse_w: None,
                        cv_rmse_w: None,
                        cv_efficiency_rmse_pct_points: None,
                        efficiency_rmse_pct_points: None,
                        min_loss_w: None,
                        valid: false,
                        tied: false,
                        loso_rmse_w: None,
                        aic: None,
                        bic: None,
                        error: Some(e.to_string()),
                    };
                    (score, None)
                }
            }
        })
        .collect();
    let (mut scores, mut fits): (Vec<CandidateScore>, Vec<Option<Calibration>>) = scored.into_iter().unzip();
    let score_of = |s: &CandidateScore| s.cv_efficiency_rmse_pct_points.filter(|_| s.valid);
    let best = scores.iter().filter_map(score_of).fold(f64::INFINITY, f64::min);
    if !best.is_finite() {
        let reasons: Vec<String> = scores
            .iter()
            .map(|s| match &s.error {
                Some(e) => format!("{} ({} region(s)): {e}", s.model, s.regions),
                None => format!("{} ({} region(s)): not physical under the envelope", s.model, s.regions),
            })
            .collect();
        return Err(FitError::Unidentifiable {
            region: "all",
            reason: format!(
                "no candidate model is physical and could be cross-validated ({})",
                reasons.join("; ")
            ),
        });
    }
    // Parsimony: candidates within 1 % of the best score are not told apart by the data; the
    // one with fewer parameters wins, then the one listed first (the simpler family).
    let chosen = (0..scores.len())
        .filter(|&i| score_of(&scores[i]).is_some_and(|v| v <= best * (1.0 + PARSIMONY_BAND)))
        .min_by(|&a, &b| scores[a].parameters.cmp(&scores[b].parameters).then(a.cmp(&b)))
        .unwrap_or(0);
    // Ties: scores equal to the chosen one's to 1e-9 (relative) are said to be ties; among
    // them the choice is fewer parameters, then the name, then fewer regions.
    let chosen_score = score_of(&scores[chosen]).unwrap_or(best);
    let tied: Vec<usize> = (0..scores.len())
        .filter(|&i| {
            score_of(&scores[i])
                .is_some_and(|v| (v - chosen_score).abs() <= 1e-9 * chosen_score.abs().max(f64::MIN_POSITIVE))
        })
        .collect();
    let chosen = tied
        .iter()
        .copied()
        .min_by(|&a, &b| {
            let (x, y) = (&scores[a], &scores[b]);
            x.parameters.cmp(&y.parameters).then(x.model.cmp(&y.model)).then(x.regions.cmp(&y.regions))
        })
        .unwrap_or(chosen);
    if tied.len() > 1 {
        for &i in &tied {
            scores[i].tied = true;
        }
    }
    let fit = fits
        .swap_remove(chosen)
        .ok_or_else(|| FitError::LinearAlgebra("the chosen model has no fit".to_owned()))?;
    Ok((scores, chosen, fit))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_partition_the_points() {
        let f = k_folds(23, 5, 42);
        let mut all: Vec<usize> = f.iter().flatten().copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..23).collect::<Vec<_>>());
        assert_eq!(f, k_folds(23, 5, 42));
        assert_ne!(f, k_folds(23, 5, 43));
    }

    fn map_of(speeds: &[f64]) -> LossMap {
        let points = speeds
            .iter()
            .enumerate()
            .map(|(k, &w)| crate::LossPoint {
                map_index: k,
                shaft_speed_radps: w,
                torque_nm: 10.0,
                efficiency_frac: 0.9,
                mechanical_power_w: 10.0 * w,
                loss_w: 100.0,
            })
            .collect();
        LossMap { points, left_out: crate::LeftOut::default() }
    }

    #[test]
    fn speed_lines_are_held_out_whole_and_many_in_at_most_the_cap_of_bands() {
        // 10 speed lines of 3 points each: one group a line.
        let grid: Vec<f64> = (0..30).map(|k| f64::from(k % 10 + 1) * 50.0).collect();
        let groups = speed_groups(&map_of(&grid));
        assert_eq!(groups.len(), 10);
        assert!(
            groups
                .iter()
                .all(|g| g.len() == 3 && g.iter().all(|&i| grid[i].to_bits() == grid[g[0]].to_bits()))
        );
        // 300 points, each its own speed (a scattered map): 24 bands of 12–13 neighbours.
        let scattered: Vec<f64> = (0..300).map(|k| 1.0 + f64::from((k * 7919) % 300)).collect();
        let bands = speed_groups(&map_of(&scattered));
        assert_eq!(bands.len(), MAX_SPEED_GROUPS);
        assert!(
            bands.iter().all(|b| (12..=13).contains(&b.len())),
            "{:?}",
            bands.iter().map(Vec::len).collect::<Vec<_>>()
        );
        let mut all: Vec<usize> = bands.iter().flatten().copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..300).collect::<Vec<_>>());
        for pair in bands.windows(2) {
            let top = pair[0].iter().map(|&i| scattered[i]).fold(f64::MIN, f64::max);
            let bottom = pair[1].iter().map(|&i| scattered[i]).fold(f64::MAX, f64::min);
            assert!(top < bottom, "bands are contiguous in speed");
        }
    }
}
