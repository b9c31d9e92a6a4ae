//! The fit's verdict: what a reader must know before trusting it, each with its number.
//!
//! [`caveats`] checks a calibration against its loss map: a poor fit (over every point, the
//! regions pooled, an efficiency RMSE above 3 pp or an efficiency error above 15 pp at worst:
//! the standing rests on the efficiency error and the cycle check), a loss R² below 0.9 (a
//! diagnostic, with where the loss errors are largest), a coefficient whose 95 % interval contains 0, a coefficient
//! held at its bound, a region with fewer than 4 distinct speeds or torques, residuals with a
//! structure (a runs test on their signs in speed-then-torque order, |z| > 3), a fitted peak
//! efficiency more than 1 pp from the measured peak or placed outside the measured points,
//! much of the envelope outside the measured points (over 25 % of its area), a quadrant
//! mirrored from the other, and a shape the constraints could not certify.
//! [`cycle_check_caveat`] adds the cycle check's energy beyond ±5 % of the map's.

use crate::calibrate::{Calibration, distinct, distinct_up_to, within_rounding};
use crate::sem::{LossMap, LossPoint, Quadrants, efficiency_from_loss};
use crate::shape::ShapeDomain;
use evld_sim::units::radps_to_rpm;
use serde::Serialize;

/// A loss R² below this is said, with where the loss errors are largest (a diagnostic: the
/// standing rests on the efficiency error).
pub const MIN_R_SQUARED: f64 = 0.9;
/// An efficiency RMSE over every point above this [percentage points] is a poor fit.
pub const MAX_EFFICIENCY_RMSE_PCT_POINTS: f64 = 3.0;
/// An efficiency error above this at any point [percentage points] is a poor fit.
pub const MAX_EFFICIENCY_ERROR_PCT_POINTS: f64 = 15.0;
/// A region needs at least this many distinct speeds and torques.
pub const MIN_DISTINCT: usize = 4;
/// The runs test's |z| above this says the residuals are structured.
pub const MAX_RUNS_Z: f64 = 3.0;
/// The fitted peak efficiency may differ from the measured by this much [percentage points].
pub const MAX_PEAK_GAP_PCT_POINTS: f64 = 1.0;
/// A share of the envelope's area outside the measured points above this is extrapolated.
pub const MAX_EXTRAPOLATED_SHARE: f64 = 0.25;
/// rpm per rad/s, for the speeds the caveats quote (the reports' axes are in rpm).
/// The cycle check's energy may differ from the map's by this fraction.
pub const MAX_CYCLE_DEVIATION: f64 = 0.05;

/// What a caveat is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaveatKind {
    /// The efficiency error over every point (RMSE or worst) says the model does not follow
    /// the map.
    PoorFit,
    /// The loss R² is below 0.9: large loss errors at a few (high-power) points, where they
    /// are small efficiency errors. A diagnostic, not a limit on the fit's use.
    LowLossRSquared,
    /// The cycle's energy with the model differs from that with the map's own losses.
    CycleCheck,
    /// A coefficient's 95 % interval contains 0: the data cannot tell it from 0.
    CoefficientUncertain,
    /// A coefficient is held at its bound (0).
    BoundActive,
    /// A region has too few distinct speeds or torques to identify its terms well.
    FewDistinct,
    /// The residuals have a pattern the model misses.
    StructuredResiduals,
    /// The fitted peak efficiency is off the measured one, or outside the points.
    PeakEfficiency,
    /// Much of the envelope lies outside the measured points.
    Extrapolated,
    /// One quadrant is the mirror image of the other.
    MirroredQuadrant,
    /// The shape constraints could not certify the model.
    ShapeNotCertified,
}

/// How far a fit's caveats let a reader trust it: one rule, said by calibrate's verdict,
/// recorded in fit.json (`standing`) and quoted wherever the fit is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Standing {
    /// No caveat that limits its use.
    Good,
    /// Usable, with caveats (a bound active, structured residuals, extrapolation, a mirrored
    /// quadrant, a peak efficiency off, few distinct points, a low loss R² at a good
    /// efficiency RMSE).
    Usable,
    /// A poor fit, a shape not certified, or a cycle check off.
    Poor,
}

impl Standing {
    /// The standing of a fit with caveats of `kinds`.
    pub fn of(kinds: impl IntoIterator<Item = CaveatKind>) -> Self {
        use CaveatKind as K;
        kinds.into_iter().fold(Self::Good, |standing, kind| {
            let this = match kind {
                K::PoorFit | K::ShapeNotCertified | K::CycleCheck => Self::Poor,
                K::BoundActive
                | K::FewDistinct
                | K::StructuredResiduals
                | K::PeakEfficiency
                | K::Extrapolated
                | K::MirroredQuadrant => Self::Usable,
                K::CoefficientUncertain | K::LowLossRSquared => Self::Good,
            };
            standing.max(this)
        })
    }

    /// fit.json's word: `good`, `usable`, `poor`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Good => "good",
            Self::Usable => "usable",
            Self::Poor => "poor",
        }
    }

    /// The standing by fit.json's word.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Good, Self::Usable, Self::Poor].into_iter().find(|s| s.name() == name)
    }

    /// The verdict's headline words.
    pub fn headline(self) -> &'static str {
        match self {
            Self::Good => "Good fit",
            Self::Usable => "Usable, with the caveats below",
            Self::Poor => "Poor fit: check the caveats before using it",
        }
    }
}

/// One caveat: its kind, the number behind it and a sentence saying it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Caveat {
    /// What it is about.
    pub kind: CaveatKind,
    /// The number that triggered it (its unit in the text).
    pub value: f64,
    /// The sentence.
    pub text: String,
    /// The coefficient it is about, as (region, term name), for a coefficient's caveat.
    #[serde(skip)]
    pub coefficient: Option<(&'static str, String)>,
}

impl Caveat {
    fn new(kind: CaveatKind, value: f64, text: String) -> Self {
        Self { kind, value, text, coefficient: None }
    }

    fn about(self, region: &'static str, term: &str) -> Self {
        Self { coefficient: Some((region, term.to_owned())), ..self }
    }

    /// What a user can do about it, for `fit` (its region count and family change the advice:
    /// `--regions 2` is not suggested to a two-region fit). `chosen_by_auto`: the family was
    /// chosen by `--model auto`, which then is not suggested either.
    pub fn action(&self, fit: &Calibration, chosen_by_auto: bool) -> String {
        let one_region = fit.regions.len() == 1;
        let richer = match (chosen_by_auto, one_region) {
            (false, true) => "try `--model auto` (every family, cross-validated) or `--regions 2`",
            (false, false) => "try `--model auto` (every family, cross-validated)",
            (true, true) => "try `--regions 2`, or `--model custom --terms` with the missing term",
            (true, false) => "`--model custom --terms` with the missing term, or more measured speeds",
        };
        match self.kind {
            CaveatKind::PoorFit | CaveatKind::StructuredResiduals | CaveatKind::LowLossRSquared => richer.to_owned(),
            CaveatKind::CycleCheck => {
                "`--weights cycle` fits the points the cycle uses hardest; check the residual map where the cycle runs"
                    .to_owned()
            }
            CaveatKind::CoefficientUncertain if chosen_by_auto => {
                "the data cannot tell the term from 0: read it as small, not as measured; more measured speeds and torques pin it"
                    .to_owned()
            }
            CaveatKind::CoefficientUncertain => {
                "the data cannot tell the term from 0: a family without it may fit as well (compare with `--model auto`), or measure more speeds and torques"
                    .to_owned()
            }
            CaveatKind::BoundActive => {
                "the map shows no loss of that form: read the term as absent, or fit a family without it".to_owned()
            }
            CaveatKind::FewDistinct if one_region => {
                "measure more speeds and torques, or fit a family with fewer terms".to_owned()
            }
            CaveatKind::FewDistinct => {
                "fit one region (`--regions 1`), or measure more speeds and torques on that side of the base speed"
                    .to_owned()
            }
            CaveatKind::PeakEfficiency => format!(
                "compare the measured and fitted maps' peaks; {}",
                if one_region { "`--regions 2` lets each region have its own" } else { "a richer family may place it" }
            ),
            CaveatKind::Extrapolated => {
                "trust the model inside the measured points only (paler beyond them in the report's fitted maps), or measure the rest"
                    .to_owned()
            }
            CaveatKind::MirroredQuadrant => {
                "give generating points if the motor regenerates; braking energy is otherwise the motoring map's mirror"
                    .to_owned()
            }
            CaveatKind::ShapeNotCertified => {
                "use a physically signed family (`--model thesis`) or `--shape nonnegative`".to_owned()
            }
        }
    }
}

/// The caveats of `fit` on `loss_map`, under `domain` (the envelope it will be used in).
pub fn caveats(fit: &Calibration, loss_map: &LossMap, domain: Option<&ShapeDomain>) -> Vec<Caveat> {
    let mut out = Vec::new();
    if let Some(poor) = poor_fit(fit) {
        out.push(poor);
    }
    let all = fit.regions.len() == 1;
    for region in &fit.regions {
        let name = region.region.as_str();
        let at = if all { String::new() } else { format!("region '{name}': ") };
        let r2 = region.r_squared;
        if r2 < MIN_R_SQUARED {
            let place =
                largest_loss_errors(fit, region, loss_map).map(|p| format!("; {p}")).unwrap_or_default();
            out.push(Caveat::new(
                CaveatKind::LowLossRSquared,
                r2,
                format!(
                    "{at}loss R² {r2:.3} is below {MIN_R_SQUARED} (a diagnostic: the standing rests on the efficiency error){place}. R² weighs watts, and a watt of loss error costs the least efficiency at high power, where the losses are largest"
                ),
            ));
        }
        for (j, term) in fit.basis.terms.iter().enumerate() {
            let c = region.coefficients[j];
            if region.at_bound[j] {
                out.push(
                    Caveat::new(
                        CaveatKind::BoundActive,
                        c,
                        format!("{at}{} is held at its bound 0: the points pull it below 0", term.name),
                    )
                    .about(name, &term.name),
                );
            } else if let Some(h) = region.ci95[j]
                && c.abs() <= h
            {
                out.push(
                    Caveat::new(
                        CaveatKind::CoefficientUncertain,
                        h,
                        format!("{at}{} = {c:.6e} ± {h:.6e}: its 95 % interval contains 0", term.name),
                    )
                    .about(name, &term.name),
                );
            }
        }
    }
    {
        // The points in speed-then-torque order, for the checks that walk them so (freed
        // before the coverage is built: a million points' order is 8 MB).
        let points = &loss_map.points;
        let order = evld_sim::speed_torque_order(points.len(), |i| {
            (points[i].shaft_speed_radps, points[i].torque_nm)
        });
        few_distinct(fit, loss_map, &order, &mut out);
        runs_test(fit, loss_map, &order, &mut out);
    }
    peak_efficiency(fit, loss_map, domain, &mut out);
    if let Some(d) = domain {
        extrapolated(loss_map, d, &mut out);
    }
    match fit.quadrants {
        Quadrants::Both => {}
        q => out.push(Caveat::new(
            CaveatKind::MirroredQuadrant,
            0.0,
            format!(
                "fitted on {} points only: the other quadrant is the mirror image (loss at −T = loss at T, ADVISOR's convention), not measured",
                q.name()
            ),
        )),
    }
    let shape = &fit.diagnostics.shape;
    if !shape.holds {
        out.push(Caveat::new(
            CaveatKind::ShapeNotCertified,
            shape.min_loss_w,
            format!(
                "the model is not {} under the envelope: lowest loss {:.1} W, largest fall {:.1} W in |T| and {:.1} W in speed on the {} × {} check grid",
                shape.shape.name(),
                shape.min_loss_w,
                shape.max_fall_in_torque_w,
                shape.max_fall_in_speed_w,
                shape.check_grid[0],
                shape.check_grid[1]
            ),
        ));
    }
    out
}

/// A poor fit: over every point, the regions pooled, the efficiency RMSE above
/// [`MAX_EFFICIENCY_RMSE_PCT_POINTS`] or the worst error above
/// [`MAX_EFFICIENCY_ERROR_PCT_POINTS`]; the caveat says only the tests that fired.
fn poor_fit(fit: &Calibration) -> Option<Caveat> {
    let (rmse_pp, max_pp) = fit.pooled_efficiency_error_pct_points();
    let points: usize = fit.regions.iter().map(|r| r.points).sum();
    let mut fired = Vec::new();
    if rmse_pp > MAX_EFFICIENCY_RMSE_PCT_POINTS {
        fired.push(format!(
            "efficiency RMSE {rmse_pp:.2} pp over its {points} points (above {MAX_EFFICIENCY_RMSE_PCT_POINTS} pp is poor)"
        ));
    }
    if max_pp > MAX_EFFICIENCY_ERROR_PCT_POINTS {
        fired.push(format!(
            "an efficiency error of {max_pp:.2} pp at worst (above {MAX_EFFICIENCY_ERROR_PCT_POINTS} pp is poor)"
        ));
    }
    (!fired.is_empty())
        .then(|| Caveat::new(CaveatKind::PoorFit, rmse_pp, format!("a poor fit: {}", fired.join(", and "))))
}

/// A loss in W below 1 kW, else in kW.
fn watts(w: f64) -> String {
    if w.abs() < 1000.0 { format!("{w:.0} W") } else { format!("{:.2} kW", w / 1000.0) }
}

/// Where `region`'s loss errors (fitted − measured) are largest: the speeds and torques of
/// its points whose error is at least half the largest, and which way they err.
fn largest_loss_errors(fit: &Calibration, region: &crate::RegionFit, loss_map: &LossMap) -> Option<String> {
    let errors: Vec<(&LossPoint, f64)> = loss_map
        .points
        .iter()
        .filter(|p| std::ptr::eq(fit.region_at(p.shaft_speed_radps), region))
        .map(|p| (p, fit.loss_w(p.torque_nm, p.shaft_speed_radps) - p.loss_w))
        .collect();
    let largest = errors.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    if largest.is_nan() || largest <= 0.0 {
        return None;
    }
    // Each way of erring among the points that err by half the largest or more, with where.
    let ways: Vec<String> = [("under", -1.0), ("over", 1.0)]
        .iter()
        .filter_map(|&(way, sign)| {
            let large: Vec<&(&LossPoint, f64)> =
                errors.iter().filter(|e| sign * e.1 >= 0.5 * largest).collect();
            let worst = large.iter().map(|e| sign * e.1).fold(f64::NEG_INFINITY, f64::max);
            let range = |f: &dyn Fn(&LossPoint) -> f64, unit: &str| {
                let (lo, hi) = large
                    .iter()
                    .map(|e| f(e.0))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
                if hi - lo < 0.5 { format!("{lo:.0} {unit}") } else { format!("{lo:.0}–{hi:.0} {unit}") }
            };
            (!large.is_empty()).then(|| {
                format!(
                    "{way}-predicted by up to {} at {}, {} ({} point{})",
                    watts(worst),
                    range(&|p| radps_to_rpm(p.shaft_speed_radps), "rpm"),
                    range(&|p| p.torque_nm.abs(), "N·m"),
                    large.len(),
                    if large.len() == 1 { "" } else { "s" }
                )
            })
        })
        .collect();
    Some(format!(
        "losses {} of its {} points, those that err by half the largest or more",
        ways.join(" and "),
        errors.len()
    ))
}

/// The cycle check's caveat: the energy with the model `model_energy_j` differs from that with
/// the map's own losses `map_energy_j` by more than ±5 %.
pub fn cycle_check_caveat(model_energy_j: f64, map_energy_j: f64) -> Option<Caveat> {
    let deviation = (model_energy_j - map_energy_j) / map_energy_j.abs();
    (deviation.is_finite() && deviation.abs() > MAX_CYCLE_DEVIATION).then(|| {
        Caveat::new(
            CaveatKind::CycleCheck,
            deviation,
            format!(
                "cycle check: the battery energy with the model is {:+.1} % of that with the map's own losses (beyond ±{:.0} %)",
                100.0 * deviation,
                100.0 * MAX_CYCLE_DEVIATION
            ),
        )
    })
}

fn few_distinct(fit: &Calibration, loss_map: &LossMap, order: &[usize], out: &mut Vec<Caveat>) {
    for region in &fit.regions {
        let member = |p: &&LossPoint| fit.region_at(p.shaft_speed_radps).region == region.region;
        // Speeds walked in order; torques counted only as far as the check needs, then exactly
        // for the caveat's text (the sort is paid only by a map that earns the caveat).
        let mut speeds = 0;
        let mut last: Option<f64> = None;
        for p in order.iter().map(|&i| &loss_map.points[i]).filter(member) {
            if last.is_none_or(|w| !within_rounding(w, p.shaft_speed_radps)) {
                speeds += 1;
                last = Some(p.shaft_speed_radps);
            }
        }
        let magnitudes = || loss_map.points.iter().filter(member).map(|p| p.torque_nm.abs());
        let mut torques = distinct_up_to(magnitudes(), MIN_DISTINCT);
        if speeds < MIN_DISTINCT || torques < MIN_DISTINCT {
            // The caveat says the exact counts.
            torques = distinct(magnitudes().collect());
        }
        if speeds < MIN_DISTINCT || torques < MIN_DISTINCT {
            out.push(Caveat::new(
                CaveatKind::FewDistinct,
                speeds.min(torques) as f64,
                format!(
                    "region '{}': only {speeds} distinct speeds and {torques} distinct torques (fewer than {MIN_DISTINCT}): its speed or torque terms rest on too few lines",
                    region.region.as_str()
                ),
            ));
        }
    }
}

/// Wald–Wolfowitz runs test on the residuals' signs, points ordered by speed, then torque.
fn runs_test(fit: &Calibration, loss_map: &LossMap, order: &[usize], out: &mut Vec<Caveat>) {
    // One pass in speed-then-torque order: the signs' runs and counts, the largest |residual|
    // and |loss|.
    let (mut runs, mut positive, mut previous) = (0_usize, 0_usize, None);
    let (mut largest_residual_w, mut largest_loss_w) = (0.0_f64, 0.0_f64);
    for p in order.iter().map(|&i| &loss_map.points[i]) {
        let residual_w = p.loss_w - fit.loss_w(p.torque_nm, p.shaft_speed_radps);
        let sign = residual_w > 0.0;
        runs += usize::from(previous != Some(sign));
        positive += usize::from(sign);
        previous = Some(sign);
        largest_residual_w = largest_residual_w.max(residual_w.abs());
        largest_loss_w = largest_loss_w.max(p.loss_w.abs());
    }
    // A fit exact to rounding (a map made from the model) has residuals of rounding noise,
    // whose signs follow the arithmetic, not the map: no pattern to report.
    if largest_residual_w <= 1e-9 * largest_loss_w {
        return;
    }
    let n_pos = positive as f64;
    let n_neg = order.len() as f64 - n_pos;
    if n_pos < 2.0 || n_neg < 2.0 {
        return;
    }
    let n = n_pos + n_neg;
    let mean = 2.0 * n_pos * n_neg / n + 1.0;
    let variance = (mean - 1.0) * (mean - 2.0) / (n - 1.0);
    if variance <= 0.0 {
        return;
    }
    let z = (runs as f64 - mean) / variance.sqrt();
    if z < -MAX_RUNS_Z {
        out.push(Caveat::new(
            CaveatKind::StructuredResiduals,
            z,
            format!(
                "the residuals are structured: {runs} runs of one sign in speed-then-torque order where {mean:.0} are expected (runs test z = {z:.1}): the model misses a pattern of the map"
            ),
        ));
    }
}

/// The fitted and measured peak efficiencies (motoring).
fn peak_efficiency(
    fit: &Calibration,
    loss_map: &LossMap,
    domain: Option<&ShapeDomain>,
    out: &mut Vec<Caveat>,
) {
    let measured = loss_map
        .points
        .iter()
        .filter(|p| p.torque_nm > 0.0)
        .max_by(|a, b| a.efficiency_frac.total_cmp(&b.efficiency_frac));
    let (Some(measured), Some(domain)) = (measured, domain) else { return };
    let envelope = domain.envelope();
    let (top, peak) = (envelope.max_speed_radps(), envelope.peak_torque_nm());
    let speeds: Vec<f64> = (1..=160).map(|i| top * f64::from(i) / 160.0).collect();
    let torques: Vec<f64> = (1..=80).map(|j| peak * f64::from(j) / 80.0).collect();
    let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
    for (w, t) in envelope.grid_under(&speeds, &torques) {
        let eta = efficiency_from_loss(t * w, fit.loss_w(t, w));
        if eta > best.0 {
            best = (eta, t, w);
        }
    }
    let gap_pp = 100.0 * (best.0 - measured.efficiency_frac);
    let motoring = loss_map.points.iter().filter(|p| p.torque_nm > 0.0);
    let (w_lo, w_hi, t_lo, t_hi) = motoring.fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY),
        |(a, b, c, d), p| {
            (a.min(p.shaft_speed_radps), b.max(p.shaft_speed_radps), c.min(p.torque_nm), d.max(p.torque_nm))
        },
    );
    let inside = best.2 >= w_lo && best.2 <= w_hi && best.1 >= t_lo && best.1 <= t_hi;
    if gap_pp.abs() > MAX_PEAK_GAP_PCT_POINTS || !inside {
        out.push(Caveat::new(
            CaveatKind::PeakEfficiency,
            gap_pp,
            format!(
                "the fitted peak efficiency {:.2} % at {:.1} N·m, {:.0} rpm is {gap_pp:+.2} pp from the measured peak {:.2} %{}",
                100.0 * best.0,
                best.1,
                radps_to_rpm(best.2),
                100.0 * measured.efficiency_frac,
                if inside { "" } else { ", and lies outside the measured points" }
            ),
        ));
    }
}

/// The share of the envelope's area (motoring, on a 160 × 80 grid of cell centres) outside the region the
/// measured points cover ([`crate::PointCoverage::of_map`]: between a speed-line map's lines,
/// else the points' hull) — the region the report's maps shade and the simulation counts.
fn extrapolated(loss_map: &LossMap, domain: &ShapeDomain, out: &mut Vec<Caveat>) {
    let motoring: Vec<_> = loss_map.points.iter().filter(|p| p.torque_nm > 0.0).collect();
    if motoring.is_empty() {
        return;
    }
    let w_lo = motoring.iter().map(|p| p.shaft_speed_radps).fold(f64::INFINITY, f64::min);
    let w_hi = motoring.iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max);
    let t_lo = motoring.iter().map(|p| p.torque_nm).fold(f64::INFINITY, f64::min);
    let coverage = crate::PointCoverage::of_map(loss_map);
    let envelope = domain.envelope();
    let (mut inside, mut outside) = (0_u32, 0_u32);
    // The midpoint rule: each cell of the 160 × 80 grid counted at its centre.
    for (w, t) in envelope.cell_centres_under(160, 80) {
        if coverage.covers(t, w) {
            inside += 1;
        } else {
            outside += 1;
        }
    }
    let share = f64::from(outside) / f64::from((inside + outside).max(1));
    if share > MAX_EXTRAPOLATED_SHARE {
        out.push(Caveat::new(
            CaveatKind::Extrapolated,
            share,
            format!(
                "{:.0} % of the envelope's area lies outside the measured points (speeds {:.0}–{:.0} rpm, torques from {t_lo:.1} N·m): the model is extrapolated there (certified physical, not measured)",
                100.0 * share,
                radps_to_rpm(w_lo),
                radps_to_rpm(w_hi),
            ),
        ));
    }
}
