//! Shape constraints (issue 23): a fitted model is physical wherever it is used, not only at
//! the map's points. Generated maps on which an unconstrained cubic goes negative and falls
//! with speed off the points; every family × 1/2 regions certified on a 200 × 100 grid.

use evld_fit::{Family, FitSettings, LossMap, Quadrants, Regions, Shape, ShapeDomain, calibrate};
use evld_sim::{EfficiencyMap, Interpolation, MapPoint, MotorEnvelope};

fn envelope() -> MotorEnvelope {
    // 80 N·m to 350 rad/s, then constant power 28 kW to 1250 rad/s.
    let speeds: Vec<f64> = (0..=50).map(|i| 1250.0 * f64::from(i) / 50.0).collect();
    let torques = speeds.iter().map(|&w| 80.0_f64.min(28_000.0 / w.max(1e-9))).collect();
    MotorEnvelope::new(speeds, torques).unwrap()
}

/// A map measured only in the middle of the envelope (speeds 500–1100 rad/s, 30–90 % of the
/// envelope's torque), motoring only, with a loss that bends there: what a cubic fitted at the
/// points alone extrapolates below 0 and downhill towards standstill and the envelope.
fn middle_map() -> EfficiencyMap {
    let env = envelope();
    let mut points = Vec::new();
    for i in 0..=6 {
        let w = 500.0 + 100.0 * f64::from(i);
        let t_max = env.torque_at(w, Interpolation::Linear);
        for l in 3..=9 {
            let t = t_max * f64::from(l) / 10.0;
            // Copper loss plus an iron loss that rises steeply with speed: curvature a cubic
            // follows at the points and overshoots beyond them.
            let loss = 150.0 + 0.35 * t * t + 2e-6 * w.powi(3) * (1.0 + 0.5 * (t / t_max - 0.6).powi(2));
            let p = t * w;
            let eta = ((p / (p + loss)) * 10_000.0).round() / 10_000.0;
            points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: eta });
        }
    }
    EfficiencyMap::new(points).unwrap()
}

/// Lowest loss, largest fall in |T| and in ω on a `speeds` × `torques` grid under the
/// envelope, both quadrants.
fn audit(loss: impl Fn(f64, f64) -> f64, speeds: usize, torques: usize) -> (f64, f64, f64) {
    let env = envelope();
    let (mut lowest, mut fall_t, mut fall_w) = (f64::INFINITY, 0.0_f64, 0.0_f64);
    let top = env.max_speed_radps();
    let peak = env.peak_torque_nm();
    for sign in [1.0, -1.0] {
        let mut previous: Option<Vec<Option<f64>>> = None;
        for i in 0..speeds {
            let w = top * i as f64 / (speeds - 1) as f64;
            let limit = env.torque_at(w, Interpolation::Linear);
            let column: Vec<Option<f64>> = (0..torques)
                .map(|j| {
                    let t = peak * j as f64 / (torques - 1) as f64;
                    (t <= limit).then(|| loss(sign * t, w))
                })
                .collect();
            let mut last: Option<f64> = None;
            for (j, v) in column.iter().enumerate() {
                let Some(v) = *v else { continue };
                lowest = lowest.min(v);
                if let Some(l) = last {
                    fall_t = fall_t.max(l - v);
                }
                last = Some(v);
                if let Some(Some(before)) = previous.as_ref().map(|p| p[j]) {
                    fall_w = fall_w.max(before - v);
                }
            }
            previous = Some(column);
        }
    }
    (lowest, fall_t, fall_w)
}

fn settings(shape: Shape, regions: Regions) -> FitSettings {
    FitSettings {
        regions,
        shape,
        shape_domain: Some(ShapeDomain::new(envelope(), true)),
        ..FitSettings::default()
    }
}

#[test]
fn an_unconstrained_cubic_goes_negative_off_the_points_and_the_constrained_one_does_not() {
    let lm = LossMap::from_map(&middle_map(), Quadrants::Both);
    let basis = Family::Poly3.basis(1.0, 80.0, 1250.0);
    let free = calibrate(&lm, &basis, &settings(Shape::None, Regions::One)).unwrap();
    let (lowest, _, fall_w) = audit(|t, w| free.loss_w(t, w), 200, 100);
    // The gap this issue closes: a cubic fitted at the points alone.
    assert!(
        lowest < 0.0 || fall_w > 1.0,
        "the unconstrained cubic stays physical: {lowest} W, fall {fall_w} W"
    );
    assert!(!free.diagnostics.shape.holds || free.diagnostics.shape.shape == Shape::None);

    let fit = calibrate(&lm, &basis, &settings(Shape::Monotone, Regions::One)).unwrap();
    let certificate = &fit.diagnostics.shape;
    assert!(certificate.holds, "{certificate:?}");
    assert!(certificate.active_constraints > 0, "{certificate:?}");
    assert!(certificate.min_loss_w > 0.0, "{certificate:?}");
    let (lowest, fall_t, fall_w) = audit(|t, w| fit.loss_w(t, w), 200, 100);
    assert!(lowest >= 0.0, "lowest loss {lowest} W on the 200 × 100 grid");
    // Monotone on the check grid; between its nodes (this grid is not the check grid's) a
    // cubic can dip by a trace: here under 1e-4 of the map's largest loss (about 3 kW).
    assert!(fall_t < 1e-4 * 3000.0 && fall_w < 1e-4 * 3000.0, "falls {fall_t} W in |T|, {fall_w} W in ω");
    // Validity costs accuracy, never the other way round.
    assert!(fit.regions[0].rmse_w >= free.regions[0].rmse_w * (1.0 - 1e-9));

    // Nonnegative only: ≥ 0, monotonicity not required.
    let nonneg = calibrate(&lm, &basis, &settings(Shape::Nonnegative, Regions::One)).unwrap();
    assert!(nonneg.diagnostics.shape.holds);
    let lowest_nonneg = audit(|t, w| nonneg.loss_w(t, w), 200, 100).0;
    assert!(lowest_nonneg >= 0.0, "{lowest_nonneg} W; {:?}", nonneg.diagnostics.shape);
    assert!(nonneg.regions[0].rmse_w <= fit.regions[0].rmse_w * (1.0 + 1e-9));
}

#[test]
fn every_family_with_one_and_two_regions_is_certified_on_a_200_by_100_grid() {
    let lm = LossMap::from_map(&middle_map(), Quadrants::Both);
    for family in Family::ALL {
        let basis = family.basis(1.0, 80.0, 1250.0);
        for regions in [Regions::One, Regions::Two { base_speed_radps: 800.0, continuity: true }] {
            let fit = match calibrate(&lm, &basis, &settings(Shape::Monotone, regions)) {
                Ok(fit) => fit,
                // Too few speeds on a side for poly3's four speed-only terms: refused, as before.
                Err(e) => {
                    assert!(family == Family::Poly3, "{}: {e}", family.name());
                    continue;
                }
            };
            let certificate = &fit.diagnostics.shape;
            assert!(certificate.holds, "{} {regions:?}: {certificate:?}", family.name());
            let (lowest, _, _) = audit(|t, w| fit.loss_w(t, w), 200, 100);
            assert!(lowest >= 0.0, "{} {regions:?}: lowest loss {lowest} W", family.name());
        }
    }
}

#[test]
fn physically_signed_families_are_unchanged_by_the_shape() {
    let lm = LossMap::from_map(&middle_map(), Quadrants::Both);
    for family in [Family::Thesis, Family::Auckland, Family::ThesisFw, Family::Polito] {
        let basis = family.basis(1.0, 80.0, 1250.0);
        let free = calibrate(&lm, &basis, &settings(Shape::None, Regions::One)).unwrap();
        let fit = calibrate(&lm, &basis, &settings(Shape::Monotone, Regions::One)).unwrap();
        assert_eq!(fit.regions[0].coefficients, free.regions[0].coefficients, "{}", family.name());
        assert_eq!(fit.diagnostics.shape.active_constraints, 0);
        assert_eq!(fit.diagnostics.shape.rounds, 1);
    }
}

#[test]
fn motoring_only_domain_leaves_the_generating_quadrant_unconstrained() {
    let lm = LossMap::from_map(&middle_map(), Quadrants::Both);
    let basis = Family::Poly3.basis(1.0, 80.0, 1250.0);
    let s = FitSettings {
        shape_domain: Some(ShapeDomain::new(envelope(), false)),
        ..settings(Shape::Monotone, Regions::One)
    };
    let fit = calibrate(&lm, &basis, &s).unwrap();
    assert_eq!(fit.diagnostics.shape.quadrants, "motoring");
    assert!(fit.diagnostics.shape.holds);
}
