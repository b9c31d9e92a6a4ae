//! Every `validate()` of evld-fit rejects what it says it rejects, with the error naming it.

use evld_fit::{FitError, FitSettings, LossBasis, LossMap, Quadrants, Regions, Term, Weighting};
use evld_sim::{EfficiencyMap, MapPoint};

fn loss_map() -> LossMap {
    let points = (1..=4)
        .flat_map(|n| {
            (1..=4).map(move |l| MapPoint {
                shaft_speed_radps: f64::from(n) * 100.0,
                torque_nm: f64::from(l) * 10.0,
                efficiency_frac: 0.9,
            })
        })
        .collect();
    LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both)
}

fn basis_with(terms: Vec<Term>) -> LossBasis {
    LossBasis { terms, ..LossBasis::thesis(1.0) }
}

#[test]
fn a_basis_needs_terms_with_finite_exponents_positive_scales_and_no_repeats() {
    assert!(LossBasis::thesis(1.0).validate().is_ok());
    let bad = |terms: Vec<Term>, name: &str, reason: &str| {
        let err = basis_with(terms).validate().unwrap_err();
        assert!(
            matches!(&err, FitError::BadTerm { term, reason: r } if term == name && r.contains(reason)),
            "{err:?}"
        );
    };
    bad(Vec::new(), "", "at least one term");
    bad(vec![Term::physical("a", -1.0, 0.0)], "a", "≥ 0");
    bad(vec![Term::physical("b", 0.0, f64::NAN)], "b", "finite");
    bad(vec![Term { torque_scale_nm: 0.0, ..Term::physical("c", 2.0, 0.0) }], "c", "scales finite and > 0");
    bad(vec![Term { speed_scale_radps: f64::INFINITY, ..Term::physical("d", 0.0, 1.0) }], "d", "> 0");
    bad(vec![Term::physical("e", 2.0, 0.0), Term::physical("f", 2.0, 0.0)], "f", "twice");
}

#[test]
fn settings_need_a_positive_boundary_and_one_finite_weight_per_point() {
    let map = loss_map();
    assert!(FitSettings::default().validate(&map).is_ok());
    let bad = |settings: FitSettings, name: &str| {
        let err = settings.validate(&map).unwrap_err();
        assert!(matches!(&err, FitError::BadSetting { name: n, .. } if *n == name), "{err:?}");
    };
    for base_speed_radps in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        let regions = Regions::Two { base_speed_radps, continuity: true };
        bad(FitSettings { regions, ..FitSettings::default() }, "base_speed");
    }
    let n = map.points.len();
    bad(
        FitSettings { weighting: Weighting::Cycle(vec![1.0; n - 1]), ..FitSettings::default() },
        "cycle weights",
    );
    let mut weights = vec![1.0; n];
    weights[3] = -1.0;
    bad(
        FitSettings { weighting: Weighting::Cycle(weights.clone()), ..FitSettings::default() },
        "cycle weight",
    );
    weights[3] = f64::NAN;
    bad(
        FitSettings { weighting: Weighting::Cycle(weights.clone()), ..FitSettings::default() },
        "cycle weight",
    );
    // Point weights are indexed by map point: too few, or one negative or NaN, is refused.
    let map_points = map.points.iter().map(|p| p.map_index + 1).max().unwrap();
    bad(
        FitSettings { point_weights: Some(vec![1.0; map_points - 1]), ..FitSettings::default() },
        "point weights",
    );
    let mut points = vec![1.0; map_points];
    points[0] = f64::NAN;
    bad(FitSettings { point_weights: Some(points.clone()), ..FitSettings::default() }, "point weight");
    points[0] = -0.5;
    bad(FitSettings { point_weights: Some(points.clone()), ..FitSettings::default() }, "point weight");
    points[0] = 1.0;
    FitSettings { point_weights: Some(points), ..FitSettings::default() }.validate(&map).unwrap();
}
