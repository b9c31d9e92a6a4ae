//! Property: on any finite input the fit returns an error or finite coefficients that respect
//! their bounds — never NaN, never a negative bounded coefficient.

use evld_fit::{Family, FitSettings, LossBasis, LossMap, Quadrants, Regions, Weighting, calibrate};
use evld_sim::{EfficiencyMap, MapPoint};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = MapPoint> {
    (0.0..2000.0_f64, -200.0..200.0_f64, 1e-6..0.999_999_f64).prop_map(|(w, t, e)| MapPoint {
        shaft_speed_radps: w,
        torque_nm: t,
        efficiency_frac: e,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn fit_is_finite_and_within_bounds_on_any_finite_input(
        points in prop::collection::vec(point(), 1..60),
        base in 1.0..1500.0_f64,
        two in any::<bool>(),
        continuity in any::<bool>(),
        relative in any::<bool>(),
        family in 0..4_usize,
    ) {
        let Ok(map) = EfficiencyMap::new(points) else { return Ok(()) };
        let loss_map = LossMap::from_map(&map, Quadrants::Both);
        let basis: LossBasis = [Family::Thesis, Family::Auckland, Family::ThesisFw, Family::Polito][family].basis(1.0, 1.0, 1.0);
        let settings = FitSettings {
            regions: if two { Regions::Two { base_speed_radps: base, continuity } } else { Regions::One },
            weighting: if relative { Weighting::Relative } else { Weighting::Uniform },
            ..FitSettings::default()
        };
        if let Ok(fit) = calibrate(&loss_map, &basis, &settings) {
            for r in &fit.regions {
                for (c, term) in r.coefficients.iter().zip(&basis.terms) {
                    prop_assert!(c.is_finite(), "{} = {c}", term.name);
                    prop_assert!(!term.non_negative || *c >= 0.0, "{} = {c} < 0", term.name);
                }
                prop_assert!(r.rmse_w.is_finite());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Valid by construction — a motoring grid of at least 6 × 4 distinct speeds and torques (3
    /// speeds a region: K_I·ω and K_W·ω³ vary with speed alone),
    /// efficiencies from a thesis-model loss with positive coefficients: the fit must succeed
    /// and give the coefficients back.
    #[test]
    fn fit_succeeds_and_recovers_the_model_on_valid_maps(
        speeds in 6..11_u32,
        torques in 4..9_u32,
        top_radps in 300.0..1500.0_f64,
        peak_nm in 40.0..400.0_f64,
        p_base_w in 50.0..1000.0_f64,
        k_t in 0.01..1.0_f64,
        k_i in 0.1..5.0_f64,
        two in any::<bool>(),
    ) {
        let mut points = Vec::new();
        for i in 1..=speeds {
            for j in 1..=torques {
                let w = top_radps * f64::from(i) / f64::from(speeds);
                let t = peak_nm * f64::from(j) / f64::from(torques);
                let loss = p_base_w + k_t * t * t + k_i * w;
                points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: t * w / (t * w + loss) });
            }
        }
        let loss_map = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both);
        let regions = if two {
            // A boundary between two speed lines, so both regions hold at least three of them.
            let base = top_radps * (f64::from(speeds / 2) + 0.5) / f64::from(speeds);
            Regions::Two { base_speed_radps: base, continuity: true }
        } else {
            Regions::One
        };
        let settings = FitSettings { regions, ..FitSettings::default() };
        let fit = calibrate(&loss_map, &LossBasis::thesis(1.0), &settings);
        prop_assert!(fit.is_ok(), "{:?}", fit.err());
        let fit = fit.unwrap();
        for r in &fit.regions {
            let c = &r.coefficients;
            prop_assert!((c[0] - p_base_w).abs() <= 1e-6 * p_base_w, "P_base {} vs {p_base_w}", c[0]);
            prop_assert!((c[1] - k_t).abs() <= 1e-6 * k_t, "K_T {} vs {k_t}", c[1]);
            prop_assert!((c[2] - k_i).abs() <= 1e-6 * k_i, "K_I {} vs {k_i}", c[2]);
        }
    }
}
