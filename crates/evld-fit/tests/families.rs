//! Loss-model families, model selection and the argmin searches (issue: beyond the thesis).

use approx::assert_relative_eq;
use evld_fit::{
    Candidate, Family, FitSettings, LossMap, Quadrants, Regions, SelectionSettings, Weighting, calibrate,
    fit_iron_exponent, select,
};
use evld_sim::{EfficiencyMap, MapPoint};

fn max_torque_nm(w: f64) -> f64 {
    80.0_f64.min(28_000.0 / w)
}

/// 12 speeds × 10 loads, both quadrants, efficiencies rounded to 0.01 pp like a datasheet.
fn map(loss: impl Fn(f64, f64) -> f64) -> EfficiencyMap {
    let mut points = Vec::new();
    for sign in [1.0, -1.0] {
        for i in 1..=12 {
            let w = 1250.0 * f64::from(i) / 12.0;
            for l in 1..=10 {
                let t = sign * max_torque_nm(w) * f64::from(l) / 10.0;
                let p = (t * w).abs();
                let loss_w = loss(t.abs(), w);
                let eta = if sign > 0.0 { p / (p + loss_w) } else { (p - loss_w) / p };
                let eta = (eta * 10_000.0).round() / 10_000.0;
                if eta > 0.0 && eta < 1.0 {
                    points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: eta });
                }
            }
        }
    }
    EfficiencyMap::new(points).unwrap()
}

const WB: f64 = 350.0;

fn two(continuity: bool) -> FitSettings {
    FitSettings { regions: Regions::Two { base_speed_radps: WB, continuity }, ..FitSettings::default() }
}

#[test]
fn every_family_fits_with_one_and_two_regions_and_every_weighting() {
    let lm = LossMap::from_map(&map(|t, w| 300.0 + 0.35 * t * t + 1.5 * w), Quadrants::Both);
    let n = lm.points.len();
    for family in Family::ALL {
        let basis = family.basis(1.0, 80.0, 1250.0);
        // 450 rad/s leaves 4 speeds in the constant-torque region: poly3 has 4 speed-only terms.
        for regions in [
            Regions::One,
            Regions::Two { base_speed_radps: 450.0, continuity: true },
            Regions::Two { base_speed_radps: 450.0, continuity: false },
        ] {
            for weighting in [
                Weighting::Uniform,
                Weighting::Relative,
                Weighting::Efficiency,
                Weighting::Cycle(vec![1.0 / n as f64; n]),
            ] {
                let settings = FitSettings { regions, weighting, ..FitSettings::default() };
                let fit =
                    calibrate(&lm, &basis, &settings).unwrap_or_else(|e| panic!("{}: {e}", family.name()));
                for r in &fit.regions {
                    assert!(r.rmse_w.is_finite(), "{} {:?}: rmse {}", family.name(), r.region, r.rmse_w);
                    // polito has no term linear in speed, so it cannot follow 1.5·ω.
                    if family != Family::Polito {
                        assert!(r.rmse_w < 5.0, "{} {:?}: rmse {}", family.name(), r.region, r.rmse_w);
                    }
                }
                if let Some(gap) = fit.diagnostics.continuity_max_gap_w {
                    assert!(gap < 1e-6, "{}: continuity gap {gap}", family.name());
                }
            }
        }
    }
}

/// The acceptance check: constant-power losses with a (T·ω)² term; `auto` must pick a family
/// containing it, with a CV RMSE at least 3× lower than the thesis's.
#[test]
fn auto_selection_finds_the_flux_weakening_term() {
    let k_fw = 2e-8;
    let loss = move |t: f64, w: f64| {
        let base = 300.0 + 0.35 * t * t + 1.5 * w;
        if w > WB { base + k_fw * (t * w).powi(2) - k_fw * (t * WB).powi(2) } else { base }
    };
    let lm = LossMap::from_map(&map(loss), Quadrants::Both);
    let mut candidates = Vec::new();
    for family in Family::ALL {
        for settings in [FitSettings::default(), two(true)] {
            candidates.push(Candidate { basis: family.basis(1.0, 80.0, 1250.0), settings });
        }
    }
    let (scores, chosen, fit) = select(&lm, &candidates, &SelectionSettings::default()).unwrap();
    let picked = &scores[chosen];
    assert!(
        fit.basis
            .terms
            .iter()
            .any(|t| (t.torque_exponent - 2.0).abs() < 1e-12 && (t.speed_exponent - 2.0).abs() < 1e-12),
        "picked {} ({} regions) without a (T·ω)² term: {scores:#?}",
        picked.model,
        picked.regions
    );
    let thesis_cv = scores
        .iter()
        .filter(|s| s.model == "thesis")
        .filter_map(|s| s.cv_rmse_w)
        .fold(f64::INFINITY, f64::min);
    let picked_cv = picked.cv_rmse_w.unwrap();
    assert!(thesis_cv >= 3.0 * picked_cv, "thesis CV {thesis_cv} vs {} CV {picked_cv}", picked.model);
    // Every candidate that fits has AIC and BIC; leave-one-speed-out needs each region to
    // stay identifiable without any one speed, which one region always is here.
    assert!(
        scores.iter().filter(|s| s.error.is_none()).all(|s| s.aic.is_some() && s.bic.is_some()),
        "{scores:#?}"
    );
    assert!(
        scores.iter().filter(|s| s.regions == 1 && s.error.is_none()).all(|s| s.loso_rmse_w.is_some()),
        "{scores:#?}"
    );
}

#[test]
fn iron_exponent_search_recovers_one_and_a_half() {
    let lm = LossMap::from_map(&map(|t, w| 300.0 + 0.35 * t * t + 0.05 * w.powf(1.5)), Quadrants::Both);
    let (i, fit) = fit_iron_exponent(&lm, Family::Thesis, &FitSettings::default(), (1.0, 2.0)).unwrap();
    assert!((i - 1.5).abs() <= 0.01, "fitted exponent {i}");
    assert_relative_eq!(fit.regions[0].coefficients[1], 0.35, max_relative = 0.01);
}
