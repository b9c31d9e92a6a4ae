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
