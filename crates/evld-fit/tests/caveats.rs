//! The fit's caveats (issue 23): each is produced by the situation it names.

use evld_fit::{
    Candidate, CaveatKind, Family, FitSettings, LossMap, Quadrants, Regions, SelectionSettings, ShapeDomain,
    calibrate, caveats, cycle_check_caveat, select,
};
use evld_sim::{EfficiencyMap, MapPoint, MotorEnvelope};

/// `speeds` speed lines × 8 torques, both quadrants, of `loss`.
fn map(speeds: &[f64], loss: impl Fn(f64, f64) -> f64) -> EfficiencyMap {
    let mut points = Vec::new();
    for sign in [1.0, -1.0] {
        for &w in speeds {
            for l in 1..=8 {
                let t = sign * 10.0 * f64::from(l);
                let (p, l) = ((t * w).abs(), loss(t.abs(), w));
                let eta = if sign > 0.0 { p / (p + l) } else { (p - l) / p };
                points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: eta });
            }
        }
    }
    EfficiencyMap::new(points).unwrap()
}

fn domain() -> ShapeDomain {
    ShapeDomain::new(MotorEnvelope::new(vec![0.0, 1000.0], vec![80.0, 80.0]).unwrap(), true)
}

fn kinds(lm: &LossMap, settings: &FitSettings) -> Vec<CaveatKind> {
    let fit = calibrate(lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), settings).unwrap();
    caveats(&fit, lm, Some(&domain())).into_iter().map(|c| c.kind).collect()
}

fn speeds(n: u32) -> Vec<f64> {
    (1..=n).map(|i| 1000.0 * f64::from(i) / f64::from(n)).collect()
}

#[test]
fn an_exact_map_has_no_caveat_but_the_zero_term() {
    let lm = LossMap::from_map(&map(&speeds(10), |t, w| 300.0 + 0.35 * t * t + 1.5 * w), Quadrants::Both);
    let settings = FitSettings { shape_domain: Some(domain()), ..FitSettings::default() };
    let fit = calibrate(&lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), &settings).unwrap();
    let found = caveats(&fit, &lm, Some(&domain()));
    // K_W is 0 in truth: held at its bound or uncertain, nothing else.
    assert!(
        found.iter().all(|c| matches!(c.kind, CaveatKind::BoundActive | CaveatKind::CoefficientUncertain)
            && c.text.contains("k_w")),
        "{found:#?}"
    );
}

/// A big map made from the model: its residuals are rounding noise, whose signs come in runs
/// set by the arithmetic (z ≈ −590 on a million points before this rule): not a pattern.
#[test]
fn rounding_noise_is_not_a_structured_residual() {
    let mut points = Vec::new();
    for i in 1..=1500 {
        let w = 100.0 + 0.6 * f64::from(i);
        for l in 1..=8 {
            let t = 10.0 * f64::from(l);
            let (p, loss) = (t * w, 300.0 + 0.35 * t * t + 1.5 * w + 2e-6 * w * w * w);
            points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: p / (p + loss) });
        }
    }
    let lm = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Motoring);
    let settings = FitSettings { shape_domain: Some(domain()), ..FitSettings::default() };
    let found = kinds(&lm, &settings);
    assert!(!found.contains(&CaveatKind::StructuredResiduals), "{found:?}");
}

#[test]
fn a_negative_pull_gives_an_active_bound() {
    // A loss that falls with speed: K_I is pulled below 0 and held at 0.
    let lm = LossMap::from_map(&map(&speeds(10), |t, w| 500.0 + 0.35 * t * t - 0.3 * w), Quadrants::Both);
    assert!(kinds(&lm, &FitSettings::default()).contains(&CaveatKind::BoundActive));
}

#[test]
fn a_model_that_misses_the_map_is_a_poor_fit_with_structured_residuals() {
    // A sharp resonance in speed the thesis model cannot follow.
    let lm = LossMap::from_map(
        &map(&speeds(12), |t, w| 300.0 + 0.35 * t * t + 3000.0 * (-(w - 500.0).powi(2) / 5000.0).exp()),
        Quadrants::Both,
    );
    let found = kinds(&lm, &FitSettings::default());
    assert!(found.contains(&CaveatKind::PoorFit), "{found:?}");
    assert!(found.contains(&CaveatKind::StructuredResiduals), "{found:?}");
}

#[test]
fn a_region_with_three_speeds_says_so() {
    let mut s = speeds(10);
    s.retain(|&w| !(110.0..=250.0).contains(&w));
    s.extend([150.0, 200.0]);
    s.sort_by(f64::total_cmp);
    let lm = LossMap::from_map(&map(&s, |t, w| 300.0 + 0.35 * t * t + 1.5 * w), Quadrants::Both);
    let settings = FitSettings {
        regions: Regions::Two { base_speed_radps: 250.0, continuity: true },
        ..FitSettings::default()
    };
    assert!(kinds(&lm, &settings).contains(&CaveatKind::FewDistinct));
}

#[test]
fn a_motoring_fit_is_mirrored_and_the_cycle_check_has_a_bound() {
    let lm = LossMap::from_map(&map(&speeds(10), |t, w| 300.0 + 0.35 * t * t + 1.5 * w), Quadrants::Motoring);
    assert!(kinds(&lm, &FitSettings::default()).contains(&CaveatKind::MirroredQuadrant));
    assert!(cycle_check_caveat(1.229, 1.0).is_some_and(|c| c.kind == CaveatKind::CycleCheck));
    assert!(cycle_check_caveat(1.04, 1.0).is_none());
}

#[test]
fn two_identical_candidates_tie_and_the_tie_is_said() {
    let lm = LossMap::from_map(&map(&speeds(10), |t, w| 300.0 + 0.35 * t * t + 1.5 * w), Quadrants::Both);
    let candidate =
        Candidate { basis: Family::Thesis.basis(1.0, 80.0, 1000.0), settings: FitSettings::default() };
    let (scores, chosen, _) =
        select(&lm, &[candidate.clone(), candidate], &SelectionSettings::default()).unwrap();
    assert_eq!(chosen, 0);
    assert!(scores.iter().all(|s| s.tied), "{scores:#?}");
}

/// The extrapolated share is the envelope's area outside the region the points cover, for
/// scattered points (a digitized map's contours, each point its own speed) as for speed lines.
#[test]
fn the_extrapolated_share_is_the_area_outside_the_covered_region() {
    let loss = |t: f64, w: f64| 300.0 + 0.35 * t * t + 1.5 * w;
    // Scattered points filling the rectangle 200–800 rad/s × 20–60 N·m, its corners among
    // them: each its own speed (a pseudo-random walk), no two on a line.
    let mut points = Vec::new();
    let mut push = |w: f64, t: f64| {
        let (p, l) = (t * w, loss(t, w));
        points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: p / (p + l) });
    };
    for (w, t) in [(200.0, 20.0), (800.0, 20.0), (800.0, 60.0), (200.0, 60.0)] {
        push(w, t);
    }
    for k in 0..300 {
        // The golden-ratio sequence: torques spread evenly, no two speeds alike.
        let x = (f64::from(k) * 0.618_033_988_749_895).fract();
        let w = 200.5 + 599.0 * (f64::from(k) + 0.5) / 300.0;
        push(w, 20.0 + 40.0 * x);
    }
    let lm = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Motoring);
    let settings = FitSettings { shape_domain: Some(domain()), ..FitSettings::default() };
    let fit = calibrate(&lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), &settings).unwrap();
    let found = caveats(&fit, &lm, Some(&domain()));
    let share = found
        .iter()
        .find(|c| c.kind == CaveatKind::Extrapolated)
        .map_or_else(|| panic!("no extrapolation caveat: {found:#?}"), |c| c.value);
    // The envelope is 1000 rad/s × 80 N·m; the points' hull 600 × 40 of it: 70 % outside.
    let exact = 1.0 - (600.0 * 40.0) / (1000.0 * 80.0);
    assert!((share - exact).abs() <= 0.01, "{share} against {exact}");
}

/// Issue 37: the standing rests on the efficiency error, pooled over the regions. A map whose
/// loss errors are large only at high power (a low loss R²) but small in efficiency is not a
/// poor fit; the diagnostic says where the loss errors are.
#[test]
fn a_low_loss_r_squared_at_a_small_efficiency_error_is_a_diagnostic_not_a_poor_fit() {
    // Small losses that ripple with speed (±80 W every 200 rad/s) beside a weak copper term:
    // the thesis model misses the ripple, which is most of the losses' variance (a low R²),
    // but 80 W is little efficiency at 5–80 kW.
    let speeds: Vec<f64> = (0..=10).map(|i| 500.0 + 50.0 * f64::from(i)).collect();
    let ripple = |w: f64| 80.0 * (2.0 * std::f64::consts::PI * w / 200.0).cos();
    let lm = LossMap::from_map(&map(&speeds, |t, w| 200.0 + 0.02 * t * t + ripple(w)), Quadrants::Both);
    let settings = FitSettings { shape_domain: Some(domain()), ..FitSettings::default() };
    let fit = calibrate(&lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), &settings).unwrap();
    let (rmse_pp, max_pp) = fit.pooled_efficiency_error_pct_points();
    let r2 = fit.regions[0].r_squared;
    // Below 0.5: a poor fit by the rule before issue 37.
    assert!(r2 < 0.5 && rmse_pp < 1.0 && max_pp < 15.0, "R² {r2}, {rmse_pp} pp, {max_pp} pp at worst");
    let found = caveats(&fit, &lm, Some(&domain()));
    assert!(found.iter().all(|c| c.kind != CaveatKind::PoorFit), "{found:#?}");
    let low = found.iter().find(|c| c.kind == CaveatKind::LowLossRSquared).expect("no R² diagnostic");
    // Where: the speeds and torques of the largest errors, and which way they err.
    assert!(low.text.contains("predicted by up to") && low.text.contains(" rpm, "), "{}", low.text);
    assert!(evld_fit::Standing::of(found.iter().map(|c| c.kind)) != evld_fit::Standing::Poor);
}

#[test]
fn a_poor_fit_says_only_the_tests_that_fired() {
    let lm = LossMap::from_map(
        &map(&speeds(12), |t, w| 300.0 + 0.35 * t * t + 3000.0 * (-(w - 500.0).powi(2) / 5000.0).exp()),
        Quadrants::Both,
    );
    let fit = calibrate(&lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), &FitSettings::default()).unwrap();
    let (rmse_pp, max_pp) = fit.pooled_efficiency_error_pct_points();
    let found = caveats(&fit, &lm, Some(&domain()));
    let poor = found.iter().find(|c| c.kind == CaveatKind::PoorFit).expect("not poor");
    assert_eq!(poor.text.contains("RMSE"), rmse_pp > 3.0, "{}: {rmse_pp} pp", poor.text);
    assert_eq!(poor.text.contains("at worst"), max_pp > 15.0, "{}: {max_pp} pp", poor.text);
    assert!(!poor.text.contains("R²"), "{}", poor.text);
    assert_eq!(evld_fit::Standing::of(found.iter().map(|c| c.kind)), evld_fit::Standing::Poor);
}

#[test]
fn two_points_far_off_make_a_poor_fit_by_the_worst_error_alone() {
    // The thesis model exactly, but for two low-torque points measured 20 pp lower: a small
    // RMSE over the map's points, an error the model cannot explain at those two.
    let exact = map(&speeds(10), |t, w| 300.0 + 0.35 * t * t + 1.5 * w);
    let mut points = exact.points().to_vec();
    for p in
        points.iter_mut().filter(|p| (p.torque_nm - 10.0).abs() < 1e-9 && p.shaft_speed_radps > 900.0).take(2)
    {
        p.efficiency_frac -= 0.2;
    }
    let lm = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both);
    let fit = calibrate(&lm, &Family::Thesis.basis(1.0, 80.0, 1000.0), &FitSettings::default()).unwrap();
    let (rmse_pp, max_pp) = fit.pooled_efficiency_error_pct_points();
    assert!(rmse_pp < 3.0 && max_pp > 15.0, "{rmse_pp} pp, {max_pp} pp at worst");
    let found = caveats(&fit, &lm, Some(&domain()));
    let poor = found.iter().find(|c| c.kind == CaveatKind::PoorFit).expect("not poor");
    assert!(poor.text.contains("at worst") && !poor.text.contains("RMSE"), "{}", poor.text);
}
